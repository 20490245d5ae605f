r"""The flexible panels of Sec. VI: mode shapes at points, and Eq. (62).

The dual-spin spacecraft carries two panels that move antisymmetrically
(Sec. VII). Each panel has its own frame: x along the panel from its root,
which sits at distance ``R`` from the spin axis, y across its width
(``-W/2 <= y <= W/2``), z along the spin axis. Its displacement is
``u_E = [0, u_y, u_z]`` and Eq. (61) expands it in six shapes:

- ``zeta1, zeta4``: out-of-plane bending, ``u_z = phi_i(x)``;
- ``zeta2, zeta5``: in-plane bending, ``u_y = phi_i(x)``;
- ``zeta3, zeta6``: torsion, ``u_z = y Theta_i(x)``.

Eq. (62) defines, over both panels (``dm_E`` the panels' mass),

.. math:: m_i \delta_{ij} = \int \phi_i \phi_j \, dm_E, \qquad
          a_i = \int (R + x) \phi_i \, dm_E, \qquad
          b_i = \int y \phi_i \, dm_E .

Two sources of shapes are offered, with one interface (`values`,
`integrals`, `outline`):

`CantileverPanel`
    A uniform rectangular cantilever: bending from the clamped-free beam
    functions, torsion from the clamped-free torsion functions. By the
    symmetry of the shapes across the width, ``b_i = 0`` for bending and
    ``a_i = 0`` for torsion: the paper's zero pattern
    ``a3 = a6 = b1 = b2 = b4 = b5 = 0``. Its frequencies follow from its
    rigidities; its shapes are normalized as the paper's ("normalized with
    respect to the stiffness matrix"): each panel's modal stiffness is 1,
    so ``m_i Lambda_i^2 = 2`` over the two panels.
`ShapeTable`
    Mode shapes as data, at the nodes of a model exported from another
    tool: each node's position, lumped mass and shape values. Its
    integrals are sums over the nodes.
"""

import math
from dataclasses import dataclass, field

import numpy as np

from ..checks import as_real_array, positive_number, read_only
from ..errors import ArgumentError, ArgumentTypeError, DimensionError
from ..types import ArrayLike, FloatArray

__all__ = ["MODE_FAMILIES", "CantileverPanel", "PanelIntegrals", "ShapeTable"]

#: The six panel modes of Eq. (61) in the order of Eq. (65): (family, index
#: within the family).
MODE_FAMILIES = (
    ("out_of_plane", 1),
    ("in_plane", 1),
    ("torsion", 1),
    ("out_of_plane", 2),
    ("in_plane", 2),
    ("torsion", 2),
)

#: ``beta_n L`` of the clamped-free beam, the roots of ``cos x cosh x = -1``.
BEAM_ROOTS = (1.8751040687119611, 4.6940911329741746)

#: The two panels moving antisymmetrically: the integrals of Eq. (62) over
#: both are twice those over one.
PANELS = 2


def _root_radius(value: object) -> float:
    """``R`` checked: a real number, finite, >= 0."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ArgumentTypeError(f"root_radius must be a real number; got {type(value).__name__}")
    if not math.isfinite(value) or value < 0:
        raise ArgumentError(f"root_radius must be >= 0 and finite; got {value!r}")
    return float(value)


@dataclass(frozen=True)
class PanelIntegrals:
    """The coefficients of Eq. (62) over both panels.

    Attributes
    ----------
    modal_masses : ndarray, shape (6,)
        ``m_i`` [mass].
    a, b : ndarray, shape (6,)
        ``a_i = int (R + x) phi_i dm_E``, ``b_i = int y phi_i dm_E``
        [mass x length].
    """

    modal_masses: FloatArray = field(repr=False)
    a: FloatArray = field(repr=False)
    b: FloatArray = field(repr=False)

    def __repr__(self) -> str:
        def short(values: FloatArray) -> str:
            return "[" + ", ".join(f"{v:.4g}" for v in values) + "]"

        return (
            f"PanelIntegrals(m_i={short(self.modal_masses)}, a={short(self.a)}, b={short(self.b)})"
        )


def beam_function(beta_l: float, xi: ArrayLike) -> FloatArray:
    r"""The clamped-free beam function at ``xi = x / L`` (array).

    ``phi(xi) = cosh(beta xi) - cos(beta xi) - s (sinh(beta xi) - sin(beta xi))``,
    ``s = (cosh beta + cos beta) / (sinh beta + sin beta)``, with mean square 1
    over the length, signed so that the tip value is positive (+2).

    Parameters
    ----------
    beta_l : float
        ``beta_n L``, a root of ``cos x cosh x = -1`` (`BEAM_ROOTS`).
    xi : array_like
        Positions along the beam, ``x / L``.

    Returns
    -------
    ndarray, shape of `xi`
    """
    s = (math.cosh(beta_l) + math.cos(beta_l)) / (math.sinh(beta_l) + math.sin(beta_l))
    z = beta_l * np.asarray(xi, dtype=float)
    value = np.cosh(z) - np.cos(z) - s * (np.sinh(z) - np.sin(z))
    tip = math.cosh(beta_l) - math.cos(beta_l) - s * (math.sinh(beta_l) - math.sin(beta_l))
    return value * math.copysign(1.0, tip)


def _beam_moments(beta_l: float) -> tuple[float, float]:
    """``int_0^1 phi dxi`` and ``int_0^1 xi phi dxi`` of `beam_function`, closed form."""
    s = (math.cosh(beta_l) + math.cos(beta_l)) / (math.sinh(beta_l) + math.sin(beta_l))
    b = beta_l
    tip = math.cosh(b) - math.cos(b) - s * (math.sinh(b) - math.sin(b))
    sign = math.copysign(1.0, tip)

    def first(z: float) -> float:  # an antiderivative of phi(z / b) in xi, times b
        return math.sinh(z) - math.sin(z) - s * (math.cosh(z) + math.cos(z))

    def second(z: float) -> float:  # an antiderivative of `first`, in z
        return math.cosh(z) + math.cos(z) - s * (math.sinh(z) + math.sin(z))

    mean = (first(b) - first(0.0)) / b
    moment = first(b) / b - (second(b) - second(0.0)) / b**2
    return sign * mean, sign * moment


@dataclass(frozen=True)
class CantileverPanel:
    r"""A uniform rectangular cantilever panel (both panels alike).

    Parameters
    ----------
    length, width : float
        ``L`` along x from the root, ``W`` across [length].
    mass : float
        One panel's mass [mass].
    root_radius : float
        ``R``, the distance of the root from the spin axis [length], >= 0.
    out_of_plane_rigidity, in_plane_rigidity : float
        Bending rigidities ``EI`` for ``u_z`` and ``u_y`` [mass length^3 / s^2].
    torsional_rigidity : float
        ``GJ`` [mass length^3 / s^2].

    Notes
    -----
    Euler-Bernoulli bending and Saint-Venant torsion of a thin plate: mass
    per length ``mu = mass / L``, polar mass moment per length
    ``mu W^2 / 12``. Frequencies: bending ``(beta_n L)^2 sqrt(EI / (mu
    L^4))``; torsion ``(2n - 1) pi / (2 L) sqrt(GJ / (mu W^2 / 12))``.

    Examples
    --------
    >>> panel = CantileverPanel(60.0, 20.0, 1.0, 20.0, 7.0e4, 1.9e5, 4.3e4)
    >>> float(panel.integrals().a[2]), float(panel.integrals().b[0])  # torsion, bending
    (0.0, 0.0)
    """

    length: float
    width: float
    mass: float
    root_radius: float
    out_of_plane_rigidity: float
    in_plane_rigidity: float
    torsional_rigidity: float

    def __post_init__(self) -> None:
        for name in (
            "length",
            "width",
            "mass",
            "out_of_plane_rigidity",
            "in_plane_rigidity",
            "torsional_rigidity",
        ):
            object.__setattr__(self, name, positive_number(getattr(self, name), name))
        object.__setattr__(self, "root_radius", _root_radius(self.root_radius))

    @property
    def _mu(self) -> float:
        return self.mass / self.length

    @property
    def _polar(self) -> float:
        """Polar mass moment per length about the panel's x axis."""
        return self._mu * self.width**2 / 12.0

    def _bending_rigidity(self, family: str) -> float:
        """``EI`` of the bending family (``u_z`` out of plane, ``u_y`` in plane)."""
        return self.out_of_plane_rigidity if family == "out_of_plane" else self.in_plane_rigidity

    def _wavenumber(self, index: int) -> float:
        """``gamma_n = (2n - 1) pi / (2 L)`` of the n-th torsion function."""
        return (2 * index - 1) * math.pi / (2.0 * self.length)

    def frequencies(self) -> FloatArray:
        """``Lambda_1..6`` [rad/s] in the order of Eq. (61).

        Returns
        -------
        ndarray, shape (6,)
        """
        values = []
        for family, index in MODE_FAMILIES:
            if family == "torsion":
                gamma = self._wavenumber(index)
                values.append(gamma * math.sqrt(self.torsional_rigidity / self._polar))
            else:
                rigidity = self._bending_rigidity(family)
                beta_l = BEAM_ROOTS[index - 1]
                values.append(beta_l**2 * math.sqrt(rigidity / (self._mu * self.length**4)))
        return read_only(np.array(values))

    def _amplitudes(self) -> list[float]:
        """The scale of each shape for unit modal stiffness on one panel."""
        scales = []
        for family, index in MODE_FAMILIES:
            if family == "torsion":
                gamma = self._wavenumber(index)
                # GJ int (c gamma cos)^2 dx = c^2 GJ gamma^2 L / 2 = 1
                scales.append(math.sqrt(2.0 / (self.torsional_rigidity * gamma**2 * self.length)))
            else:
                rigidity = self._bending_rigidity(family)
                beta = BEAM_ROOTS[index - 1] / self.length
                # EI int (c phi'')^2 dx = c^2 EI beta^4 L = 1 (mean square of phi 1)
                scales.append(1.0 / math.sqrt(rigidity * beta**4 * self.length))
        return scales

    def values(self, points: ArrayLike) -> tuple[FloatArray, FloatArray]:
        r"""The shapes at points of a panel: ``(u_y, u_z)``, each (6, p).

        Parameters
        ----------
        points : array_like, shape (p, 2)
            ``(x, y)`` in the panel's frame, ``0 <= x <= L``, ``|y| <= W/2``.

        Returns
        -------
        u_y, u_z : ndarray, shape (6, p)
            The in-plane and out-of-plane displacement of each shape.
        """
        points = check_points(points, self.length, self.width)
        x, y = points[:, 0], points[:, 1]
        u_y = np.zeros((6, len(points)))
        u_z = np.zeros((6, len(points)))
        for i, ((family, index), scale) in enumerate(
            zip(MODE_FAMILIES, self._amplitudes(), strict=True)
        ):
            if family == "torsion":
                u_z[i] = scale * y * np.sin(self._wavenumber(index) * x)
            else:
                shape = scale * beam_function(BEAM_ROOTS[index - 1], x / self.length)
                (u_z if family == "out_of_plane" else u_y)[i] = shape
        return u_y, u_z

    def integrals(self) -> PanelIntegrals:
        """The coefficients of Eq. (62) over both panels, closed form (`PanelIntegrals`).

        Returns
        -------
        PanelIntegrals
        """
        radius, length = self.root_radius, self.length
        masses, a, b = np.zeros(6), np.zeros(6), np.zeros(6)
        for i, ((family, index), scale) in enumerate(
            zip(MODE_FAMILIES, self._amplitudes(), strict=True)
        ):
            if family == "torsion":
                gamma = self._wavenumber(index)
                # int y^2 Theta^2 dm = c^2 (mu W^2 / 12) L / 2,
                # int y (y Theta) dm = c (mu W^2 / 12) (1 - cos gamma L) / gamma
                masses[i] = scale**2 * self._polar * length / 2.0
                b[i] = scale * self._polar * (1.0 - math.cos(gamma * length)) / gamma
            else:
                mean, moment = _beam_moments(BEAM_ROOTS[index - 1])
                masses[i] = scale**2 * self.mass
                a[i] = scale * self._mu * (radius * length * mean + length**2 * moment)
        return PanelIntegrals(
            read_only(PANELS * masses), read_only(PANELS * a), read_only(PANELS * b)
        )

    def outline(self) -> FloatArray:
        """The panel's corners ``(x, y)`` in its frame, closed (5, 2).

        Returns
        -------
        ndarray, shape (5, 2)
        """
        half = self.width / 2.0
        return np.array(
            [[0.0, -half], [self.length, -half], [self.length, half], [0.0, half], [0.0, -half]]
        )

    def grid(self, along: int, across: int) -> FloatArray:
        """``along x across`` candidate points (p, 2): x at ``L i / along``
        (i = 1..along, the last row at the tip; the root, where every shape
        vanishes, left out), y at the centres of `across` strips of the width.

        Parameters
        ----------
        along, across : int
            Points along the length and across the width, at least 1.

        Returns
        -------
        ndarray, shape (along * across, 2)
        """
        for name, count in (("along", along), ("across", across)):
            if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 1:
                raise ArgumentError(f"{name} must be a positive integer; got {count!r}")
        xs = (np.arange(along) + 1.0) / along * self.length
        ys = ((np.arange(across) + 0.5) / across - 0.5) * self.width
        return np.array([[x, y] for x in xs for y in ys])


def check_points(
    points: ArrayLike, length: float | None = None, width: float | None = None, name: str = "points"
) -> FloatArray:
    """`points` as a (p, 2) float array, inside the panel if its size is given.

    Parameters
    ----------
    points : array_like, shape (p, 2)
        ``(x, y)`` per point.
    length, width : float, optional
        The panel's ``L`` and ``W`` (both, or neither: no bounds check).
    name : str
        Argument name used in error messages.

    Returns
    -------
    ndarray, shape (p, 2)
    """
    points = as_real_array(points, name, ndim=2)
    if points.shape[1] != 2:
        raise DimensionError(f"{name} has shape {points.shape}; expected (p, 2): x, y per point")
    if length is not None:
        assert width is not None  # the panel's size comes as both length and width
        outside = (points[:, 0] < 0) | (points[:, 0] > length * (1 + 1e-12))
        outside |= np.abs(points[:, 1]) > width / 2.0 * (1 + 1e-12)
        if outside.any():
            x, y = points[np.flatnonzero(outside)[0]]
            raise ArgumentError(
                f"the point ({x:g}, {y:g}) is off the panel "
                f"(0 <= x <= {length:g}, |y| <= {width / 2.0:g})"
            )
    return points


@dataclass(frozen=True, eq=False)
class ShapeTable:
    r"""Panel mode shapes as data: nodes, their masses and shape values.

    What a finite-element model of one panel exports: each node's position
    ``(x, y)`` in the panel frame, its lumped mass, and the six shapes'
    displacements ``u_y``, ``u_z`` there (Eq. 61's order; the in-plane modes
    ``zeta2, zeta5`` have ``u_y`` only, the others ``u_z`` only). The
    integrals of Eq. (62) are sums over the nodes, doubled for the two
    antisymmetric panels. Shapes are known at the nodes only: `values`
    refuses other points.

    Parameters
    ----------
    points : array_like, shape (p, 2)
    masses : array_like, shape (p,)
        Lumped mass of each node [mass], positive.
    u_y, u_z : array_like, shape (6, p)
    root_radius : float
        ``R`` [length], >= 0.
    tolerance : float
        Relative agreement required of the integrals with a plant's
        coefficients and of the shapes' mass orthogonality (exported data
        carry a finite number of digits); default 1e-6.
    """

    points: FloatArray = field(repr=False)
    masses: FloatArray = field(repr=False)
    u_y: FloatArray = field(repr=False)
    u_z: FloatArray = field(repr=False)
    root_radius: float = 0.0
    tolerance: float = 1e-6

    def __post_init__(self) -> None:
        points = check_points(self.points)
        p = len(points)
        masses = as_real_array(self.masses, "masses", ndim=1)
        if masses.size != p:
            raise DimensionError(f"masses has {masses.size} entries; expected {p}, one per point")
        if (masses <= 0).any():
            raise ArgumentError(f"masses must be positive; got {masses[masses <= 0][0]!r}")
        shapes: dict[str, FloatArray] = {}
        for name in ("u_y", "u_z"):
            shapes[name] = as_real_array(getattr(self, name), name, ndim=2)
            if shapes[name].shape != (6, p):
                raise DimensionError(
                    f"{name} has shape {shapes[name].shape}; expected (6, {p}): "
                    "one row per panel mode of Eq. (61), one column per point"
                )
        scale = max(np.abs(shapes["u_y"]).max(), np.abs(shapes["u_z"]).max(), 1e-300)
        for i, (family, index) in enumerate(MODE_FAMILIES):
            wrong = "u_z" if family == "in_plane" else "u_y"
            if np.abs(shapes[wrong][i]).max() > 1e-9 * scale:
                raise ArgumentError(
                    f"{wrong}: mode zeta{i + 1} ({family.replace('_', '-')} {index}) must have "
                    f"{'u_y' if wrong == 'u_z' else 'u_z'} only (Eq. 61); its {wrong} reaches "
                    f"{np.abs(shapes[wrong][i]).max():.3g}"
                )
        object.__setattr__(self, "points", read_only(points))
        object.__setattr__(self, "masses", read_only(masses))
        object.__setattr__(self, "u_y", read_only(shapes["u_y"]))
        object.__setattr__(self, "u_z", read_only(shapes["u_z"]))
        object.__setattr__(self, "root_radius", _root_radius(self.root_radius))
        tolerance = self.tolerance
        if isinstance(tolerance, bool) or not isinstance(tolerance, (int, float)):
            raise ArgumentTypeError(
                f"tolerance must be a real number; got {type(tolerance).__name__}"
            )
        if not 0 < tolerance < 1:
            raise ArgumentError(f"tolerance must be in (0, 1); got {tolerance!r}")
        object.__setattr__(self, "tolerance", float(tolerance))

    def __repr__(self) -> str:
        return f"ShapeTable({len(self.points)} nodes, 6 modes, R={self.root_radius:g})"

    def values(self, points: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """The shapes at nodes of the table: ``(u_y, u_z)``, each (6, p).

        Parameters
        ----------
        points : array_like, shape (p, 2)
            Nodes of the table, ``(x, y)`` each.

        Returns
        -------
        u_y, u_z : ndarray, shape (6, p)
        """
        points = check_points(points)
        scale = max(np.abs(self.points).max(), 1e-300)
        index: list[int] = []
        for x, y in points:
            distance = np.hypot(self.points[:, 0] - x, self.points[:, 1] - y)
            nearest = int(distance.argmin())
            if distance[nearest] > 1e-9 * scale:
                raise ArgumentError(
                    f"the point ({x:g}, {y:g}) is not a node of the shape table (the nearest is "
                    f"({self.points[nearest, 0]:g}, {self.points[nearest, 1]:g})); with shapes "
                    "as data, actuators sit at nodes"
                )
            index.append(nearest)
        return self.u_y[:, index], self.u_z[:, index]

    def integrals(self) -> PanelIntegrals:
        """The coefficients of Eq. (62) over both panels, as node sums.

        Returns
        -------
        PanelIntegrals
        """
        x, y = self.points[:, 0], self.points[:, 1]
        shapes = self.u_y + self.u_z  # each mode has one of the two only
        masses = PANELS * (shapes**2 * self.masses).sum(axis=1)
        a = PANELS * (shapes * (self.root_radius + x) * self.masses).sum(axis=1)
        b = PANELS * (shapes * y * self.masses).sum(axis=1)
        return PanelIntegrals(read_only(masses), read_only(a), read_only(b))

    def cross_masses(self) -> FloatArray:
        """``int phi_i . phi_j dm_E`` (6 x 6) over both panels: diagonal for orthogonal shapes.

        Returns
        -------
        ndarray, shape (6, 6)
        """
        weighted = self.masses
        return PANELS * (
            self.u_y @ (weighted[:, None] * self.u_y.T)
            + self.u_z @ (weighted[:, None] * self.u_z.T)
        )

    def outline(self) -> FloatArray:
        """The bounding rectangle of the nodes, closed (5, 2).

        Returns
        -------
        ndarray, shape (5, 2)
        """
        (x0, y0), (x1, y1) = self.points.min(axis=0), self.points.max(axis=0)
        return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]])

    def grid(self, along: int | None = None, across: int | None = None) -> FloatArray:
        """The nodes themselves (the candidate points of a shape table).

        Parameters
        ----------
        along, across : int, optional
            Not used: the interface of `CantileverPanel.grid`.

        Returns
        -------
        ndarray, shape (p, 2)
            A copy of `points`.
        """
        return np.array(self.points)
