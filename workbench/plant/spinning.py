"""Matrices that depend on the spin rate: ``g`` and ``h`` per unit spin rate.

A rotor's gyroscopic matrix is proportional to its spin rate, and so is the
circulatory force of internal (rotating) damping, ``h = Omega c_i J``:

.. math:: m \\ddot q + (g_0 + \\Omega g_1 + c) \\dot q + (k + h_0 + \\Omega h_1) q = Q.

`SpinningMatrices` is that plant model (``model = "matrices"`` with a
``spin_rate``): it gives the `GyroscopicSystem` at its own spin rate or at
any other, so that the Campbell diagram, the onset of instability and the
spin-rate robustness can vary it.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from ..checks import as_real_array, as_square_matrix, read_only
from ..errors import ArgumentError, ArgumentTypeError
from ..types import ArrayLike, FloatArray
from .gyroscopic import GyroscopicSystem, PlantModel

__all__ = ["SpinningMatrices"]

_FIELDS = ("m", "g", "k", "c", "h", "g_per_rate", "h_per_rate", "spin_rate", "coordinates", "units")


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
        return GyroscopicSystem(
            self.m, g, self.k, c=self.c, h=h, coordinates=self.coordinates, units=self.units
        )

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
        return f"SpinningMatrices(n={self.m.shape[0]}, spin_rate={self.spin_rate:g})"
