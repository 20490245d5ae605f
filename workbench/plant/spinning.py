"""Matrices that depend on the spin rate: ``g`` and ``h`` per unit spin rate.

A rotor's gyroscopic matrix is proportional to its spin rate, and so is the
circulatory force of internal (rotating) damping, ``h = Omega c_i J``:

.. math:: m \\ddot q + (g_0 + \\Omega g_1 + c) \\dot q + (k + h_0 + \\Omega h_1) q = Q.

`SpinningMatrices` is that plant model (``model = "matrices"`` with a
``spin_rate``): it gives the `GyroscopicSystem` at its own spin rate or at
any other, so that the Campbell diagram, the onset of instability and the
spin-rate robustness can vary it. Its `bearings`
(`workbench.plant.bearings.BearingCoefficients`) add stiffness and damping
tabulated against the spin rate, interpolated at each rate asked for: with
them the plant is no longer affine in the spin rate
(`SpinningMatrices.is_affine_in_spin_rate`).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from ..checks import as_real_array, as_square_matrix, read_only
from ..errors import ArgumentError, ArgumentTypeError, WorkbenchError
from ..types import ArrayLike, FloatArray
from .bearings import BearingCoefficients, added, bearing_range, bearing_terms, checked_bearings
from .gyroscopic import GyroscopicSystem, PlantModel

__all__ = ["SpinningMatrices"]

_FIELDS = (
    "m",
    "g",
    "k",
    "c",
    "h",
    "g_per_rate",
    "h_per_rate",
    "spin_rate",
    "bearings",
    "coordinates",
    "units",
)


@dataclass(frozen=True, eq=False)
class SpinningMatrices(PlantModel):
    """A plant whose ``g`` and ``h`` grow with the spin rate.

    Parameters
    ----------
    m, g, k : array_like, shape (n, n)
        Mass, gyroscopic (at zero spin rate) and stiffness matrices.
    spin_rate : float
        The spin rate ``Omega`` [rad/s] the plant is at.
    g_per_rate : array_like, shape (n, n), optional
        Skew-symmetric gyroscopic matrix per unit spin rate [per rad/s].
    h_per_rate : array_like, shape (n, n), optional
        Skew-symmetric circulatory matrix per unit spin rate (internal
        damping ``c_i J``).
    c, h : array_like, shape (n, n), optional
        Damping and circulatory matrices that do not depend on the spin rate.
    bearings : sequence of BearingCoefficients, optional
        Bearings whose coefficients may be tabulated against the spin rate:
        at each spin rate their stiffness and damping are interpolated and
        added (`workbench.plant.bearings.bearing_terms`: symmetric parts to
        ``k`` and ``c``, skew parts to ``h`` and ``g``). `spin_rate` must lie
        within every table.
    coordinates : sequence of str, optional
        Names of the coordinates.
    units : str or sequence of str, optional
        Their units.

    Examples
    --------
    A Jeffcott rotor with internal damping, unstable above
    ``w_n (1 + c_e / c_i)``:

    >>> import numpy as np
    >>> from workbench.plant.spinning import SpinningMatrices
    >>> J = np.array([[0.0, 1.0], [-1.0, 0.0]])
    >>> rotor = SpinningMatrices(np.eye(2), np.zeros((2, 2)), 400 * np.eye(2), spin_rate=10.0,
    ...                          c=0.3 * np.eye(2), h_per_rate=0.1 * J)
    >>> rotor.system().h
    array([[ 0.,  1.],
           [-1.,  0.]])
    """

    m: FloatArray
    g: FloatArray
    k: FloatArray
    spin_rate: float = field(kw_only=True)
    g_per_rate: FloatArray | None = field(default=None, kw_only=True)
    h_per_rate: FloatArray | None = field(default=None, kw_only=True)
    c: FloatArray | None = field(default=None, kw_only=True)
    h: FloatArray | None = field(default=None, kw_only=True)
    bearings: tuple[BearingCoefficients, ...] = field(default=(), kw_only=True)
    coordinates: tuple[str, ...] | None = field(default=None, kw_only=True)
    units: str | tuple[str, ...] | None = field(default=None, kw_only=True)

    model: ClassVar[str] = "matrices"

    if TYPE_CHECKING:

        def __init__(
            self,
            m: ArrayLike,
            g: ArrayLike,
            k: ArrayLike,
            *,
            spin_rate: float,
            g_per_rate: ArrayLike | None = None,
            h_per_rate: ArrayLike | None = None,
            c: ArrayLike | None = None,
            h: ArrayLike | None = None,
            bearings: Iterable[BearingCoefficients] = (),
            coordinates: Iterable[str] | None = None,
            units: str | Iterable[str] | None = None,
        ) -> None: ...

    def __post_init__(self) -> None:
        m = as_square_matrix(self.m, "m")
        n = m.shape[0]
        values: dict[str, Any] = {"m": m}
        for name in ("g", "k", "c", "h", "g_per_rate", "h_per_rate"):
            value = getattr(self, name)
            if value is not None:
                values[name] = read_only(as_square_matrix(value, name, size=n, size_from="m"))
        rate = as_real_array(self.spin_rate, "spin_rate", ndim=0)
        if not np.isfinite(rate):
            raise ArgumentError(f"spin_rate must be finite; got {float(rate)!r}")
        values["spin_rate"] = float(rate)
        values["bearings"] = checked_bearings(
            tuple(self.bearings) if isinstance(self.bearings, Iterable) else self.bearings
        )
        if self.coordinates is not None:
            values["coordinates"] = tuple(self.coordinates)
        if self.units is not None and not isinstance(self.units, str):
            values["units"] = tuple(self.units)
        for name, value in values.items():
            object.__setattr__(self, name, value)
        self.system()  # the checks of GyroscopicSystem, at the design's own spin rate

    def system(self, spin_rate: float | None = None) -> GyroscopicSystem:
        """The plant at its own spin rate or at `spin_rate`.

        Parameters
        ----------
        spin_rate : float, optional
            Another spin rate [rad/s].

        Returns
        -------
        GyroscopicSystem
        """
        rate = self.spin_rate if spin_rate is None else float(spin_rate)
        g = self.g if self.g_per_rate is None else self.g + rate * self.g_per_rate
        h = self.h
        if self.h_per_rate is not None:
            h = rate * self.h_per_rate if h is None else h + rate * self.h_per_rate
        k, c = self.k, self.c
        if self.bearings:
            # added before GyroscopicSystem checks k: the shaft alone may be free (k singular)
            n = self.m.shape[0]
            names = self.coordinates or tuple(f"q{i + 1}" for i in range(n))
            terms = bearing_terms(self.bearings, rate, n, names)
            g, k = g + terms["g"], k + terms["k"]
            c, h = added(c, terms["c"]), added(h, terms["h"])
            try:
                return GyroscopicSystem(
                    self.m, g, k, c=c, h=h, coordinates=self.coordinates, units=self.units
                )
            except WorkbenchError as error:  # say where: the sums hold the bearings at this rate
                raise type(error)(
                    f"{error} (at spin_rate {rate:g} rad/s, the bearings' coefficients added)"
                ) from None
        return GyroscopicSystem(
            self.m, g, k, c=c, h=h, coordinates=self.coordinates, units=self.units
        )

    @property
    def is_affine_in_spin_rate(self) -> bool:
        """True if the plant's matrices are affine in the spin rate.

        ``g = g_0 + Omega g_1``, ``h = h_0 + Omega h_1``, the rest fixed: the
        plant at any spin rate follows from two (a batched Campbell diagram
        may use that). False once a bearing is tabulated against the spin
        rate: its coefficients are interpolated at each rate.
        """
        return not any(bearing.is_tabulated for bearing in self.bearings)

    @property
    def spin_rate_range(self) -> tuple[float, float] | None:
        """The spin rates [rad/s] every tabulated bearing covers; None: any.

        A sweep over the spin rate (Campbell diagram, onset) must stay
        within it: outside, `system` refuses the rate, naming the bearing.
        """
        return bearing_range(self.bearings)

    def replace(self, **changes: Any) -> SpinningMatrices:
        """A copy with some values changed (``spin_rate``, any matrix, names, units).

        Parameters
        ----------
        **changes
            New values by name.

        Returns
        -------
        SpinningMatrices
        """
        unknown = sorted(set(changes) - set(_FIELDS))
        if unknown:
            raise ArgumentTypeError(
                f"unknown value(s): {', '.join(unknown)}; expected some of {', '.join(_FIELDS)}"
            )
        values = {name: changes.get(name, getattr(self, name)) for name in _FIELDS}
        return SpinningMatrices(values.pop("m"), values.pop("g"), values.pop("k"), **values)

    def __repr__(self) -> str:
        count = len(self.bearings)
        bearings = f", {count} bearing{'s' if count > 1 else ''}" if count else ""
        return f"SpinningMatrices(n={self.m.shape[0]}, spin_rate={self.spin_rate:g}{bearings})"
