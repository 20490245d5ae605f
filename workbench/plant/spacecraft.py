"""The dual-spin spacecraft with flexible despun panels, Sec. VI."""

import math
from dataclasses import dataclass, field, fields
from typing import Any, ClassVar, Self

import numpy as np

from ..checks import as_vector, positive_number, read_only
from ..display import listed
from ..errors import ArgumentError, ArgumentTypeError
from ..types import FloatArray
from . import paper_1979
from .gyroscopic import GyroscopicSystem, PlantModel
from .panel import CantileverPanel, ShapeTable

__all__ = ["DualSpinSpacecraft", "COORDINATES"]

#: Relative agreement required between a `CantileverPanel`'s integrals and
#: the plant's coefficients (they are computed from it: only rounding).
SHAPE_TOLERANCE = 1e-9

#: Configuration vector of Eq. (65).
COORDINATES = ("theta1", "theta2", "zeta1", "zeta2", "zeta3", "zeta4", "zeta5", "zeta6")

#: Units of the coordinates: the nutation angles in radians, the panel
#: coordinates modal amplitudes of stiffness-normalized shapes (no unit).
UNITS = ("rad", "rad", "-", "-", "-", "-", "-", "-")

#: Coefficients of Eq. (62) that vanish for the panel modes of Eq. (61):
#: ``a3 = a6 = b1 = b2 = b4 = b5 = 0`` (0-based indices).
_ZERO_A, _ZERO_B = (2, 5), (0, 1, 3, 4)

#: Modes of Eq. (61) with in-plane displacement ``u_y`` (zeta2, zeta5).
_IN_PLANE = (1, 4)


@dataclass(frozen=True, eq=False)
class DualSpinSpacecraft(PlantModel):
    r"""Dual-spin spacecraft: rigid rotor, rigid platform, flexible panels.

    The rotor spins at `spin_rate` about the platform's z axis; the
    platform nutates by ``theta1, theta2`` about x and y, and the panels
    deform in six modes ``zeta1..zeta6`` (Eq. 61: out-of-plane bending
    1 and 4, in-plane bending 2 and 5, torsion 3 and 6). The ignorable
    spin-axis rotation ``theta3`` is eliminated by Eq. (59). Eqs. (62)-(67)
    give ``m q'' + g q' + k q = 0`` with ``q`` of Eq. (65).

    Parameters
    ----------
    rotor_transverse_inertia, rotor_axial_inertia : float
        ``A_R`` and ``C_R`` [kg cm^2]; ``C_R > A_R`` so that the
        centrifugal stiffness ``Omega^2 (C_R - A_R)`` is positive.
    inertia : sequence of 3 float
        ``A, B, C`` [kg cm^2], the whole spacecraft's principal inertias.
    spin_rate : float
        Rotor spin rate ``Omega`` [rad/s], nonzero.
    appendage_frequencies : sequence of 6 float
        Panel natural frequencies ``Lambda_i`` [rad/s].
    modal_masses : sequence of 6 float
        ``m_i = int phi_i^2 dm_E`` of Eq. (62) [kg].
    a, b : sequence of 6 float
        ``a_i = int (R + x) phi_i dm_E`` and ``b_i = int y phi_i dm_E`` of
        Eq. (62) [kg cm]; ``a3 = a6 = b1 = b2 = b4 = b5 = 0``.
    shapes : CantileverPanel or ShapeTable, optional
        The panels' mode shapes, for actuators at panel points (Sec. V,
        `workbench.plant.locations`). Their integrals must give `a`, `b`
        and `modal_masses` (relative tolerance `shapes.tolerance`, or 1e-9
        for a `CantileverPanel`; see `from_panel`).

    Examples
    --------
    >>> from workbench import DualSpinSpacecraft
    >>> craft = DualSpinSpacecraft.paper_1979()
    >>> craft.system().coordinates[:3]
    ('theta1', 'theta2', 'zeta1')
    """

    rotor_transverse_inertia: float
    rotor_axial_inertia: float
    inertia: tuple[float, ...]
    spin_rate: float
    appendage_frequencies: FloatArray = field(repr=False)
    modal_masses: FloatArray = field(repr=False)
    a: FloatArray = field(repr=False)
    b: FloatArray = field(repr=False)
    shapes: CantileverPanel | ShapeTable | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        a_r = positive_number(self.rotor_transverse_inertia, "rotor_transverse_inertia")
        c_r = positive_number(self.rotor_axial_inertia, "rotor_axial_inertia")
        if c_r <= a_r:
            raise ArgumentError(
                f"rotor_axial_inertia (C_R = {c_r:g}) must exceed "
                f"rotor_transverse_inertia (A_R = {a_r:g}): the centrifugal "
                "stiffness Omega^2 (C_R - A_R) of Eq. (67c) must be positive"
            )
        inertia = as_vector(self.inertia, "inertia", length=3)
        for label, value in zip("ABC", inertia, strict=False):
            positive_number(float(value), f"inertia ({label})")
        spin_rate = self.spin_rate
        if not isinstance(spin_rate, (int, float)) or isinstance(spin_rate, bool):
            raise ArgumentTypeError(
                f"spin_rate must be a real number; got {type(spin_rate).__name__}"
            )
        if not math.isfinite(spin_rate) or spin_rate == 0:
            raise ArgumentError(
                f"spin_rate must be nonzero and finite; got {spin_rate!r} (without "
                "spin the nutation angles have no stiffness)"
            )
        vectors: dict[str, FloatArray] = {}
        for name in ("appendage_frequencies", "modal_masses", "a", "b"):
            vectors[name] = as_vector(getattr(self, name), name, length=6)
        for name in ("appendage_frequencies", "modal_masses"):
            bad = np.flatnonzero(vectors[name] <= 0)
            if bad.size:
                raise ArgumentError(
                    f"{name} must be positive; entry {bad[0] + 1} is {vectors[name][bad[0]]!r}"
                )
        for name, zeros in (("a", _ZERO_A), ("b", _ZERO_B)):
            for index in zeros:
                if vectors[name][index] != 0:
                    raise ArgumentError(
                        f"{name}{index + 1} must be 0 for the panel modes of Eq. (61) "
                        f"(Eq. 62: a3 = a6 = b1 = b2 = b4 = b5 = 0); got "
                        f"{vectors[name][index]!r}"
                    )
        object.__setattr__(self, "rotor_transverse_inertia", a_r)
        object.__setattr__(self, "rotor_axial_inertia", c_r)
        object.__setattr__(self, "inertia", tuple(float(v) for v in inertia))
        object.__setattr__(self, "spin_rate", float(spin_rate))
        for name, value in vectors.items():
            object.__setattr__(self, name, read_only(value))
        if self.shapes is not None:
            self._check_shapes()

    def _check_shapes(self) -> None:
        """The shapes' integrals of Eq. (62) against `a`, `b` and `modal_masses`."""
        shapes = self.shapes
        if not isinstance(shapes, (CantileverPanel, ShapeTable)):
            raise ArgumentTypeError(
                f"shapes must be a CantileverPanel or a ShapeTable; got {type(shapes).__name__}"
            )
        tolerance = getattr(shapes, "tolerance", SHAPE_TOLERANCE)
        integrals = shapes.integrals()
        for name, given, computed in (
            ("modal_masses", self.modal_masses, integrals.modal_masses),
            ("a", self.a, integrals.a),
            ("b", self.b, integrals.b),
        ):
            scale = max(np.abs(given).max(), np.abs(computed).max(), 1e-300)
            error = np.abs(given - computed) / scale
            worst = int(error.argmax())
            if error[worst] > tolerance:
                symbol = "m" if name == "modal_masses" else name
                raise ArgumentError(
                    f"shapes: their integrals of Eq. (62) disagree with the plant's {name}: "
                    f"{symbol}{worst + 1} is {given[worst]:.6g} in the plant and "
                    f"{computed[worst]:.6g} from the shapes (relative difference "
                    f"{error[worst]:.2g}, tolerance {tolerance:g})"
                )
        if isinstance(shapes, ShapeTable):
            cross = shapes.cross_masses()
            off = np.abs(cross - np.diag(np.diag(cross))).max() / np.abs(np.diag(cross)).max()
            if off > tolerance:
                i, j = np.unravel_index(
                    np.abs(cross - np.diag(np.diag(cross))).argmax(), cross.shape
                )
                raise ArgumentError(
                    f"shapes: modes zeta{i + 1} and zeta{j + 1} are not orthogonal in mass "
                    f"(int phi_i phi_j dm = {cross[i, j]:.3g}, {off:.2g} of the largest m_i; "
                    f"tolerance {tolerance:g}); Eq. (62) takes int phi_i phi_j dm = m_i delta_ij"
                )

    def mass_matrix(self) -> FloatArray:
        """The mass matrix m of Eqs. (66)-(67a).

        Returns
        -------
        ndarray, shape (8, 8)
        """
        big_a, big_b, big_c = self.inertia
        a, b, masses = self.a, self.b, self.modal_masses
        m = np.zeros((8, 8))
        m[0, 0], m[1, 1] = big_a, big_b
        m[0, 2:] = b  # theta1 - zeta: b3, b6
        m[1, 2:] = np.where(np.isin(np.arange(6), _IN_PLANE), 0.0, -a)  # -a1, -a4
        m[2:, :2] = m[:2, 2:].T
        elastic = np.diag(masses)
        in_plane = np.array(_IN_PLANE)
        elastic[np.ix_(in_plane, in_plane)] -= np.outer(a[in_plane], a[in_plane]) / big_c
        m[2:, 2:] = elastic
        return m

    def gyroscopic_matrix(self) -> FloatArray:
        """The gyroscopic matrix g of Eq. (67b).

        Returns
        -------
        ndarray, shape (8, 8)
        """
        g = np.zeros((8, 8))
        coefficient = self.spin_rate * (
            self.rotor_axial_inertia - 2.0 * self.rotor_transverse_inertia
        )
        g[0, 1], g[1, 0] = coefficient, -coefficient
        return g

    def stiffness_matrix(self) -> FloatArray:
        """The stiffness matrix k of Eq. (67c).

        Returns
        -------
        ndarray, shape (8, 8)
        """
        k = np.zeros((8, 8))
        centrifugal = self.spin_rate**2 * (self.rotor_axial_inertia - self.rotor_transverse_inertia)
        k[0, 0] = k[1, 1] = centrifugal
        k[2:, 2:] = np.diag(self.modal_masses * self.appendage_frequencies**2)
        return k

    model: ClassVar[str] = "dual_spin"

    @property
    def coordinates(self) -> tuple[str, ...]:
        """`COORDINATES`: ``theta1, theta2, zeta1 .. zeta6`` (Eq. 65)."""
        return COORDINATES

    @property
    def units(self) -> tuple[str, ...]:
        """`UNITS`: radians and the panels' dimensionless modal coordinates."""
        return UNITS

    def system(self, spin_rate: float | None = None) -> GyroscopicSystem:
        """The plant as a `GyroscopicSystem`, Eqs. (62)-(67).

        Parameters
        ----------
        spin_rate : float, optional
            Another rotor spin rate [rad/s] (default: `spin_rate`).

        Returns
        -------
        GyroscopicSystem
            Coordinates `COORDINATES`, units `UNITS`.
        """
        if spin_rate is not None:
            return self.replace(spin_rate=spin_rate).system()
        return GyroscopicSystem(
            self.mass_matrix(),
            self.gyroscopic_matrix(),
            self.stiffness_matrix(),
            coordinates=COORDINATES,
            units=UNITS,
        )

    def replace(self, **changes: Any) -> Self:
        """A copy with some parameters changed (``dataclasses.replace``).

        Parameters
        ----------
        **changes
            New values of parameters (``spin_rate=3.0``).

        Returns
        -------
        DualSpinSpacecraft
        """
        values = {f.name: getattr(self, f.name) for f in fields(self)}
        unknown = sorted(set(changes) - set(values))
        if unknown:
            raise ArgumentTypeError(f"unknown parameter(s): {listed(unknown)}")
        values.update(changes)
        return type(self)(**values)

    @classmethod
    def from_panel(
        cls,
        panel: CantileverPanel,
        *,
        rotor_transverse_inertia: float,
        rotor_axial_inertia: float,
        inertia: tuple[float, ...],
        spin_rate: float,
    ) -> Self:
        """The spacecraft whose panels are `panel` (a `CantileverPanel`).

        The frequencies ``Lambda_i`` come from the panel's rigidities, the
        coefficients ``m_i``, ``a_i``, ``b_i`` of Eq. (62) from its shapes
        (`CantileverPanel.integrals`); the inertias and the spin rate are
        given. ``J`` of Eq. (54) is taken as given, as in the paper (it is
        not recomputed from the panel's mass).

        Parameters
        ----------
        panel : CantileverPanel
            Both panels.
        rotor_transverse_inertia, rotor_axial_inertia : float
            ``A_R`` and ``C_R`` [kg cm^2].
        inertia : tuple of 3 float
            ``A, B, C`` [kg cm^2].
        spin_rate : float
            ``Omega`` [rad/s].

        Returns
        -------
        DualSpinSpacecraft
            With `panel` as its `shapes`.
        """
        if not isinstance(panel, CantileverPanel):
            raise ArgumentTypeError(f"panel must be a CantileverPanel; got {type(panel).__name__}")
        integrals = panel.integrals()
        return cls(
            rotor_transverse_inertia=rotor_transverse_inertia,
            rotor_axial_inertia=rotor_axial_inertia,
            inertia=inertia,
            spin_rate=spin_rate,
            appendage_frequencies=panel.frequencies(),
            modal_masses=integrals.modal_masses,
            a=integrals.a,
            b=integrals.b,
            shapes=panel,
        )

    @classmethod
    def paper_1979(cls) -> Self:
        """The paper's spacecraft (Sec. VII), spin rate as calibrated.

        Built from the printed data by `workbench.plant.paper_1979`, which
        documents each derivation: modal masses from the stiffness
        normalization ``m_i Lambda_i^2 = 2``, ``a2`` and ``a5`` from
        Table 1, and the spin rate fitted to the printed frequencies.

        Returns
        -------
        DualSpinSpacecraft
        """
        return cls(**paper_1979.parameters())
