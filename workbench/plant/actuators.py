r"""Physical actuators: generalized forces ``Q = B_q F`` from p actuator forces.

With actuators the plant of Eq. (2) reads

.. math:: x' = -M^{-1} G x + M^{-1} \begin{bmatrix} B_q \\ 0 \end{bmatrix} F,

and in modal coordinates (Eq. 12) ``w' = A w + B_w F`` with the modal
influence ``B_w = P^T [B_q; 0]``. Since the forces enter through the
``q''`` rows only, ``d/dt q = q'`` holds whatever ``F`` does: forces made
by actuators are realizable by construction.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Self

import numpy as np

from ..checks import as_real_array, check_flag, check_names, described, read_only
from ..display import listed, quoted
from ..errors import ArgumentError, ArgumentTypeError, DimensionError, NonFiniteError
from ..types import ArrayLike, FloatArray
from .coordinates import Coordinates
from .gyroscopic import GyroscopicSystem
from .modal import ModalBasis

if TYPE_CHECKING:  # python-control is imported where a system is built
    import control

__all__ = ["Actuators"]

_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


def _units(
    units: Iterable[str | None] | None, names: Sequence[str]
) -> tuple[str | None, ...] | None:
    """`units` checked: None, or one unit (a string, or None for unknown) per actuator."""
    if units is None:
        return None
    if isinstance(units, str):
        raise ArgumentTypeError(
            "units must be a sequence of one unit per actuator (or None); "
            f"got the string {quoted(units)}"
        )
    try:
        units = tuple(units)
    except TypeError:
        raise ArgumentTypeError(
            f"units must be a sequence of one unit per actuator (or None); "
            f"got {type(units).__name__}"
        ) from None
    if len(units) != len(names):
        raise DimensionError(f"units has {len(units)} entries; expected {len(names)}")
    for name, unit in zip(names, units, strict=True):
        if unit is None:
            continue
        if not isinstance(unit, str):
            raise ArgumentTypeError(
                f"units: the unit of {quoted(name)} must be a string or None; "
                f"got {type(unit).__name__}"
            )
        if not unit.strip() or not unit.isprintable():
            raise ArgumentError(
                f"units: the unit of {quoted(name)} must be a non-blank string of printable "
                f"characters; got {quoted(unit, 40)}"
            )
    return units


@dataclass(frozen=True, eq=False)
class Actuators:
    r"""p named actuators and their generalized-force influence ``B_q``.

    Parameters
    ----------
    names : sequence of str
        Actuator names (identifiers); they name the plant's inputs.
    influence : array_like, shape (n, p)
        ``B_q``: column j is the generalized force ``Q`` of a unit force
        (or torque) of actuator j.
    limits : array_like, shape (p,), optional
        Force limits ``|F_j| <= limit_j`` [force units]; ``inf`` for none.
        They are reported against, not enforced.
    units : sequence of str or None, shape (p,), optional
        The unit of each actuator's force (``"N"``, ``"N·m"``), for the
        figures' labels; an entry None (or `units` None) for unknown.

    Examples
    --------
    >>> from workbench import Actuators
    >>> actuators = Actuators(["torque1", "torque2"], [[1.0, 0.0], [0.0, 1.0], [0.0, 0.5]])
    >>> actuators.p, actuators.n
    (2, 3)
    >>> Actuators(["torque"], [[1.0]], units=["N·m"]).unit_of("torque")
    'N·m'
    """

    names: tuple[str, ...]
    influence: FloatArray
    # Given None (no limits), __post_init__ stores inf for each: the field holds the limits,
    # the constructor takes what it converts.
    limits: FloatArray = field(default=None)  # type: ignore[arg-type]
    units: tuple[str | None, ...] | None = field(default=None)

    if TYPE_CHECKING:

        def __init__(
            self,
            names: Iterable[str],
            influence: ArrayLike,
            limits: ArrayLike | None = None,
            units: Iterable[str | None] | None = None,
        ) -> None: ...

    def __post_init__(self) -> None:
        if isinstance(self.names, str):
            raise ArgumentTypeError(
                f"names must be a sequence of actuator names; got the string {quoted(self.names)}"
            )
        names = tuple(self.names)
        for name in names:
            if not isinstance(name, str) or not _NAME.match(name):
                raise ArgumentError(f"actuator names must be identifiers; got {described(name)}")
        repeated = sorted({name for name in names if names.count(name) > 1})
        if repeated:
            raise ArgumentError(f"actuator names must be unique; repeated: {listed(repeated)}")
        influence = as_real_array(self.influence, "influence", ndim=2)
        if influence.shape[1] != len(names) or not names:
            raise DimensionError(
                f"influence has shape {influence.shape}; expected (n, {len(names)}), "
                "one column per actuator"
            )
        limits = (
            np.full(len(names), np.inf)
            if self.limits is None
            else np.array(self.limits, dtype=float).reshape(-1)
        )
        if limits.size != len(names):
            raise DimensionError(f"limits has {limits.size} entries; expected {len(names)}")
        if np.isnan(limits).any() or (limits <= 0).any():
            raise ArgumentError(f"limits must be positive (inf for none); got {limits.tolist()}")
        object.__setattr__(self, "names", names)
        object.__setattr__(self, "influence", read_only(influence))
        object.__setattr__(self, "limits", read_only(limits))
        object.__setattr__(self, "units", _units(self.units, names))

    @classmethod
    def from_columns(
        cls,
        system: GyroscopicSystem | Coordinates,
        columns: Mapping[str, Mapping[str, float]],
        limits: Mapping[str, float] | None = None,
        units: Mapping[str, str | None] | None = None,
    ) -> Self:
        """Actuators from ``{name: {coordinate: influence}}`` (zeros omitted).

        Parameters
        ----------
        system : GyroscopicSystem or Coordinates
            Gives the coordinate names.
        columns : mapping
            For each actuator, its generalized force by coordinate name.
        limits : mapping, optional
            ``{name: limit}`` for the limited actuators.
        units : mapping, optional
            ``{name: unit}`` for the actuators whose unit is known.

        Returns
        -------
        Actuators
            One per entry of `columns`, in its order.
        """
        coordinates = system.coordinates
        influence = np.zeros((system.n, len(columns)))
        for j, (name, column) in enumerate(columns.items()):
            for coordinate, value in column.items():
                if coordinate not in coordinates:
                    raise ArgumentError(
                        f"actuator {quoted(name)} acts on unknown coordinate {quoted(coordinate)} "
                        f"(known: {listed(coordinates, 12)})"
                    )
                influence[coordinates.index(coordinate), j] = value
        limits, units = limits or {}, units or {}
        for what, given in (("limits", limits), ("units", units)):
            unknown = sorted(set(given) - set(columns))
            if unknown:
                raise ArgumentError(f"{what} name unknown actuator(s): {listed(unknown)}")
        return cls(
            tuple(columns),
            influence,
            np.array([limits.get(name, np.inf) for name in columns], dtype=float),
            tuple(units.get(name) for name in columns) if units else None,
        )

    @property
    def p(self) -> int:
        """Number of actuators."""
        return len(self.names)

    @property
    def n(self) -> int:
        """Number of generalized coordinates acted on."""
        return self.influence.shape[0]

    def unit_of(self, name: str) -> str | None:
        """The unit of actuator `name`'s force (``"N·m"``), or None if unknown.

        Parameters
        ----------
        name : str
            One of the actuators.

        Returns
        -------
        str or None
        """
        if name not in self.names:
            raise ArgumentError(
                f"name must be one of the actuators ({listed(self.names, 12)}); "
                f"got {described(name)}"
            )
        return None if self.units is None else self.units[self.names.index(name)]

    def _check(self, system: object) -> None:
        if not isinstance(system, GyroscopicSystem):
            raise ArgumentTypeError(f"system must be a GyroscopicSystem; got {described(system)}")
        if system.n != self.n:
            raise DimensionError(
                f"the actuators act on {self.n} coordinates; the system has {system.n}"
            )

    def input_matrix(self, system: GyroscopicSystem) -> FloatArray:
        """``B = M^{-1} [B_q; 0]`` (2n x p) of the physical state ``x``.

        Parameters
        ----------
        system : GyroscopicSystem
            The plant the actuators act on (n coordinates).

        Returns
        -------
        ndarray, shape (2n, p)
        """
        self._check(system)
        _, b_q = system.state_matrices("Q")
        return b_q @ self.influence

    def modal_influence(self, modes: ModalBasis) -> FloatArray:
        """``B_w = P^T [B_q; 0]`` (2n x p): the modal forces ``[Y; Z] = B_w F``
        (`ModalBasis.force_influence`: ``W^T [m^{-1} B_q; 0]`` for a general basis).

        Parameters
        ----------
        modes : ModalBasis
            The plant's modes (2r rows for a truncated basis).

        Returns
        -------
        ndarray, shape (2n, p)
        """
        if not isinstance(modes, ModalBasis):
            raise ArgumentTypeError(f"modes must be a ModalBasis; got {type(modes).__name__}")
        self._check(modes.system)
        return modes.force_influence(self.influence)

    def to_statespace(
        self,
        system: GyroscopicSystem,
        name: str = "plant",
        disturbances: Sequence[str] = (),
        input_disturbances: bool = False,
    ) -> control.StateSpace:
        """The actuated plant ``x' = -M^{-1} G x + M^{-1} [B_q; 0] F``.

        Parameters
        ----------
        system : GyroscopicSystem
            The plant the actuators act on.
        name : str
            System name for `control.interconnect`.
        disturbances : sequence of str
            Coordinates that also receive a disturbance generalized force,
            an extra input ``Q_<q>`` each.
        input_disturbances : bool
            Also an input ``d_<actuator>`` per actuator, added to its force
            (a disturbance at the actuator; in a closed loop the controller
            does not see it).

        Returns
        -------
        control.StateSpace
            Inputs: the actuator names (then the disturbances); states and
            outputs ``x``, named ``<q>_dot`` and ``<q>``.
        """
        input_disturbances = check_flag(input_disturbances, "input_disturbances")
        a, b_q = system.state_matrices("Q")
        b = self.input_matrix(system)
        disturbances = check_names(disturbances, "disturbances", "coordinate names")
        unknown = [q for q in disturbances if q not in system.coordinates]
        if unknown:
            raise ArgumentError(
                f"disturbances must name coordinates of the plant "
                f"({listed(system.coordinates)}); got {listed(unknown)}"
            )
        columns = [system.coordinates.index(q) for q in disturbances]
        inputs = [*self.names, *(f"Q_{q}" for q in disturbances)]
        b = np.hstack([b, b_q[:, columns]])
        if input_disturbances:
            b = np.hstack([b, self.input_matrix(system)])
            inputs += [f"d_{name}" for name in self.names]
        states = list(system.state_names)
        import control

        return control.ss(
            a,
            b,
            np.eye(2 * system.n),
            np.zeros((2 * system.n, b.shape[1])),
            states=states,
            inputs=inputs,
            outputs=states,
            name=name,
        )

    def check_forces(self, forces: ArrayLike) -> FloatArray:
        """Peak ``|F_j|`` over a history (p, N) divided by the limits.

        Parameters
        ----------
        forces : array_like, shape (p, N)
            The actuator forces at N time points.

        Returns
        -------
        ndarray, shape (p,)
            Above 1 where an actuator exceeds its limit.
        """
        forces = np.asarray(forces, dtype=float)
        if forces.ndim != 2 or forces.shape[0] != self.p:
            raise DimensionError(f"forces has shape {forces.shape}; expected ({self.p}, N)")
        if not np.isfinite(forces).all():
            raise NonFiniteError("forces has NaN or infinite entries")
        return np.abs(forces).max(axis=1) / self.limits

    def __repr__(self) -> str:
        return f"Actuators({', '.join(self.names)}; n={self.n})"
