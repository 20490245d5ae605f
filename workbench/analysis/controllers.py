r"""The linear designs' controllers as matrices with their signal names, for export.

Every linear design of a comparison has a controller, a `control.StateSpace`
from plant signals to actuator forces (`ActuatedDesign.controller`):
a static gain ``F = D x`` for state feedback, an observer-based controller
with states for the designs that act through an observer. This module reads
each one's ``A, B, C, D`` and names into a `ControllerMatrices`, lays them
out as a tidy table (``data/controllers.csv``) and as MATLAB variables
(``controllers.mat``, a struct per controller with the fields of MATLAB's
``ss``: ``A``, ``B``, ``C``, ``D``, ``InputName``, ``OutputName``,
``StateName``), beside the plant they close the loop around (``plant``:
``x' = A x + B F``, its states and the actuators named).

The closed loop is rebuilt from them by names:
``[[A + B D S, B C], [B_c S, A_c]]``, ``S`` selecting the controller's
inputs among the plant's states (tests/test_controllers.py rebuilds every
design's poles from the ``.mat`` file).
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..types import FloatArray

if TYPE_CHECKING:
    import pandas as pd

    from ..laws import ActuatedDesign

__all__ = [
    "ControllerMatrices",
    "controller_matrices",
    "controllers_table",
    "matlab_name",
    "matlab_variables",
]


@dataclass(frozen=True)
class ControllerMatrices:
    """One controller's state-space matrices and signal names.

    Attributes
    ----------
    name : str
        The design's name.
    A, B, C, D : ndarray
        ``x_c' = A x_c + B u``, ``F = C x_c + D u`` (``A`` is 0 x 0 for a
        static gain).
    inputs, outputs, states : tuple of str
        The plant signals read, the actuator forces, the controller's states.
    """

    name: str
    A: FloatArray
    B: FloatArray
    C: FloatArray
    D: FloatArray
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    states: tuple[str, ...]


def controller_matrices(designs: Mapping[str, ActuatedDesign]) -> dict[str, ControllerMatrices]:
    """The controllers of the linear designs among `designs`.

    Parameters
    ----------
    designs : mapping
        Name to `ActuatedDesign` (a `Comparison`'s ``designs``).

    Returns
    -------
    dict
        Name to `ControllerMatrices`, in the order of `designs`; the
        nonlinear designs (relays) are left out.
    """
    found = {}
    for name, item in designs.items():
        if not item.is_linear:
            continue
        controller = item.controller
        states, inputs, outputs = controller.nstates, controller.ninputs, controller.noutputs
        found[name] = ControllerMatrices(
            name=name,
            A=np.asarray(controller.A, dtype=float).reshape(states, states),
            B=np.asarray(controller.B, dtype=float).reshape(states, inputs),
            C=np.asarray(controller.C, dtype=float).reshape(outputs, states),
            D=np.asarray(controller.D, dtype=float).reshape(outputs, inputs),
            inputs=tuple(controller.input_labels),
            outputs=tuple(controller.output_labels),
            states=tuple(controller.state_labels) if controller.nstates else (),
        )
    return found


def controllers_table(controllers: Mapping[str, ControllerMatrices]) -> pd.DataFrame:
    """Every nonzero entry of every controller matrix, one row each.

    Parameters
    ----------
    controllers : mapping
        From `controller_matrices`.

    Returns
    -------
    pandas.DataFrame
        Indexed by ``design``, ``matrix`` (``A``, ``B``, ``C``, ``D``),
        ``row`` and ``column`` (the signal names); one column, ``value``.
    """
    import pandas as pd

    rows: list[tuple[str, str, str, str, float]] = []
    for name, item in controllers.items():
        layout = {
            "A": (item.states, item.states),
            "B": (item.states, item.inputs),
            "C": (item.outputs, item.states),
            "D": (item.outputs, item.inputs),
        }
        for matrix, (row_names, column_names) in layout.items():
            values = getattr(item, matrix)
            for i, j in zip(*np.nonzero(values), strict=True):
                rows.append((name, matrix, row_names[i], column_names[j], float(values[i, j])))
    table = pd.DataFrame(rows, columns=["design", "matrix", "row", "column", "value"])
    return table.set_index(["design", "matrix", "row", "column"])


def _names(names: tuple[str, ...]) -> np.ndarray:
    """A MATLAB cell array (column) of strings."""
    cell = np.empty((len(names), 1), dtype=object)
    for index, name in enumerate(names):
        cell[index, 0] = name
    return cell


def matlab_name(name: str, taken: set[str]) -> str:
    """A MATLAB variable name for `name` (letters, digits, ``_``; a letter
    first; at most 63 characters), not in `taken` (which it joins).

    Parameters
    ----------
    name : str
        A design's name.
    taken : set of str
        The names already given.

    Returns
    -------
    str
    """
    base = re.sub(r"[^A-Za-z0-9_]", "_", name)
    if not base or not base[0].isalpha():
        base = "c_" + base
    base = base[:60]
    candidate, number = base, 2
    while candidate in taken:
        candidate, number = f"{base}_{number}", number + 1
    taken.add(candidate)
    return candidate


def matlab_variables(
    controllers: Mapping[str, ControllerMatrices],
    plant: tuple[FloatArray, FloatArray, tuple[str, ...], tuple[str, ...]],
) -> dict[str, Any]:
    """The variables of ``controllers.mat`` (`scipy.io.savemat`).

    Parameters
    ----------
    controllers : mapping
        From `controller_matrices`.
    plant : tuple
        ``(A, B, states, actuators)``: the plant ``x' = A x + B F`` the
        controllers close the loop around.

    Returns
    -------
    dict
        ``plant`` and one struct per controller (its design's name, made a
        MATLAB name by `matlab_name`), each with the fields ``A``, ``B``,
        ``C``, ``D``, ``InputName``, ``OutputName``, ``StateName``.
    """
    a, b, states, actuators = plant
    variables: dict[str, Any] = {
        "plant": {
            "A": a,
            "B": b,
            "C": np.eye(a.shape[0]),
            "D": np.zeros((a.shape[0], b.shape[1])),
            "InputName": _names(actuators),
            "OutputName": _names(states),
            "StateName": _names(states),
        }
    }
    taken = {"plant"}
    for name, item in controllers.items():
        variables[matlab_name(name, taken)] = {
            "A": item.A,
            "B": item.B,
            "C": item.C,
            "D": item.D,
            "InputName": _names(item.inputs),
            "OutputName": _names(item.outputs),
            "StateName": _names(item.states),
        }
    return variables
