r"""Actuators at physical locations: the generalized forces of Sec. V.

A torque ``M = [M_x, M_y, 0]`` on the rigid platform and a force
``F = [0, F_y, F_z]`` at a point ``P = (x, y)`` of a panel do the virtual
work of Eq. (44); with the discretization ``u_y = phi_y^T zeta``,
``u_z = phi_z^T zeta`` (Eq. 45) and the ignorable spin-axis rotation
eliminated by ``delta theta_3 = a_y^T delta zeta`` (Eqs. 47-48), it is
``Q_theta1 delta theta1 + Q_theta2 delta theta2 + Q_zeta^T delta zeta``
(Eq. 49) with

.. math::

    Q_{\theta 1} = M_x + y_P F_z, \qquad
    Q_{\theta 2} = M_y - (R + x_P) F_z, \qquad (50a\text{-}b)

    Q_\zeta = (R + x_P) F_y \, a_y + F_y \phi_y(P) + F_z \phi_z(P), \qquad
    a_y = -\frac{1}{C} \int (R + x) \phi_y \, dm_E . \qquad (50c)

Each actuator is one unit-force column of ``B_q`` over ``q`` of Eq. (65).
"""

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..checks import described
from ..errors import ArgumentError, ArgumentTypeError
from ..types import FloatArray
from .panel import MODE_FAMILIES, check_points

if TYPE_CHECKING:
    from .spacecraft import DualSpinSpacecraft

__all__ = ["ForceAt", "TorqueOn", "influence_column", "spin_axis_influence"]

#: Positions in ``q = [theta1, theta2, zeta1..zeta6]`` (Eq. 65).
_THETA1, _THETA2, _ZETA = 0, 1, slice(2, 8)


@dataclass(frozen=True)
class TorqueOn:
    """A torque on the rigid platform about its `axis` (``"x"`` or ``"y"``; Eq. 50a-b).

    Parameters
    ----------
    axis : {'x', 'y'}
        The platform axis.
    """

    axis: str

    kind = "torque"

    def __post_init__(self) -> None:
        if self.axis not in ("x", "y"):
            raise ArgumentError(
                f'axis must be "x" or "y" (the torques have no z component, Eq. 42); '
                f"got {described(self.axis)}"
            )


#: Named force directions: unit vectors ``(c_y, c_z)`` in the panel's y-z plane.
DIRECTIONS = {"y": (1.0, 0.0), "z": (0.0, 1.0), "yz": (2**-0.5, 2**-0.5)}


@dataclass(frozen=True)
class ForceAt:
    """A force at `point` ``(x, y)`` of a panel along `direction` (Eq. 50).

    `direction` is ``"y"`` (in plane), ``"z"`` (out of plane), ``"yz"``
    (both, 45 degrees) or a pair ``(c_y, c_z)``, normalized to unit length:
    the force has no x component (Eq. 42).

    Parameters
    ----------
    point : (float, float)
        ``(x, y)`` in the panel's frame.
    direction : {'y', 'z', 'yz'} or (float, float)
        A named direction or ``(c_y, c_z)``.
    """

    point: tuple[float, float]
    direction: str | tuple[float, float]

    kind = "force"

    def __post_init__(self) -> None:
        direction = self.direction
        if isinstance(direction, str):
            if direction not in DIRECTIONS:
                raise ArgumentError(
                    'direction must be "y", "z", "yz" or a pair (c_y, c_z) (the forces have no '
                    f"x component, Eq. 42); got {described(direction)}"
                )
        else:
            pair = check_points([direction], name="direction")[0]
            norm = float(np.hypot(*pair))
            if norm == 0:
                raise ArgumentError("direction (c_y, c_z) must not be (0, 0)")
            direction = (float(pair[0]) / norm, float(pair[1]) / norm)
        point = check_points([self.point], name="point")[0]
        object.__setattr__(self, "point", (float(point[0]), float(point[1])))
        object.__setattr__(self, "direction", direction)

    @property
    def components(self) -> tuple[float, float]:
        """``(c_y, c_z)``: the unit force's components."""
        return DIRECTIONS[self.direction] if isinstance(self.direction, str) else self.direction


def spin_axis_influence(craft: "DualSpinSpacecraft") -> FloatArray:
    r"""``a_y`` of Eq. (48): ``delta theta_3 = a_y^T delta zeta`` (6,).

    ``a_y,i = -a_i / C`` for the in-plane modes (``u_y``), 0 for the others,
    with the spacecraft's own ``a_i`` and ``C`` (those of its mass matrix).

    Parameters
    ----------
    craft : DualSpinSpacecraft
        Gives ``a`` and ``C``.

    Returns
    -------
    ndarray, shape (6,)
    """
    in_plane = np.array([family == "in_plane" for family, _ in MODE_FAMILIES])
    return np.where(in_plane, -np.asarray(craft.a) / craft.inertia[2], 0.0)


def influence_column(actuator: TorqueOn | ForceAt, craft: "DualSpinSpacecraft") -> FloatArray:
    """The generalized force ``Q`` (8,) of a unit torque or force, Eqs. (50).

    Parameters
    ----------
    actuator : TorqueOn or ForceAt
        Where and how the unit torque or force acts.
    craft : DualSpinSpacecraft
        For forces, with the panels' mode shapes (``craft.shapes``).

    Returns
    -------
    ndarray, shape (8,)
        A column of ``B_q`` over ``q`` of Eq. (65).
    """
    column = np.zeros(8)
    if isinstance(actuator, TorqueOn):
        column[_THETA1 if actuator.axis == "x" else _THETA2] = 1.0
        return column
    if not isinstance(actuator, ForceAt):
        raise ArgumentTypeError(
            f"actuator must be a TorqueOn or a ForceAt; got {type(actuator).__name__}"
        )
    shapes = craft.shapes
    if shapes is None:
        raise ArgumentError(
            "a force at a panel point needs the panels' mode shapes (a panel model or a "
            "shape table); the plant has none"
        )
    u_y, u_z = shapes.values([actuator.point])
    x, y = actuator.point
    arm = shapes.root_radius + x
    c_y, c_z = actuator.components
    column[_THETA1] = c_z * y
    column[_THETA2] = -c_z * arm
    column[_ZETA] = c_y * (arm * spin_axis_influence(craft) + u_y[:, 0]) + c_z * u_z[:, 0]
    return column
