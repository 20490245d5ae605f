"""Controllability and observability of the modes (PBH tests).

The plant's eigenvalues are the ``+-i w_r`` of its modal pairs, so the
Popov-Belevitch-Hautus test reduces to a rank test pair by pair (pairs of
equal frequency together) on the modal influence of the actuators or the
modal image of the sensors.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..display import listed
from ..errors import UncontrollableError, UnobservableError
from ..plant import Actuators, ModalBasis
from ..types import FloatArray

__all__ = [
    "REPEATED_RTOL",
    "check_controllable",
    "check_observable",
    "listed_modes",
    "uncontrollable_modes",
    "unobservable_modes",
]

#: Frequencies closer than this (relative) are one eigenvalue for the tests.
REPEATED_RTOL = 1e-9


def _groups(modes: ModalBasis) -> list[list[int]]:
    """Indices of the modes of equal eigenvalue (frequency), tested together."""
    if modes.block_eigenvalues is None:
        values = modes.frequencies.astype(complex)
    else:
        values = modes.block_eigenvalues[:, 0]
    groups: list[list[int]] = []
    start = 0
    for r in range(1, modes.n + 1):
        scale = max(abs(values[r - 1]), abs(values[r]) if r < modes.n else 0.0)
        if r == modes.n or abs(values[r] - values[r - 1]) > REPEATED_RTOL * scale:
            groups.append(list(range(start, r)))
            start = r
    return groups


def _eigenvector_columns(modes: ModalBasis, h: FloatArray, group: list[int], left: bool) -> list:
    """``h v`` for the (right, or with `left` the left) eigenvectors ``v`` of
    each block of `group`: ``e_2r + i e_2r+1`` for a pair, ``e_2r`` (right)
    or ``e_2r+1`` (left) for a rigid-body Jordan block, both unit vectors
    for two real eigenvalues."""
    kinds = modes.kinds
    columns = []
    for r in group:
        kind = "oscillatory" if kinds is None else kinds[r]
        if kind == "oscillatory":
            columns.append(h[:, 2 * r] + 1j * h[:, 2 * r + 1])
        elif kind == "rigid":
            columns.append(h[:, 2 * r + 1] if left else h[:, 2 * r] + 0j)
        else:
            columns += [h[:, 2 * r] + 0j, h[:, 2 * r + 1] + 0j]
    return columns


def _blind_groups(modes: ModalBasis, h: FloatArray, left: bool) -> list[list[int]]:
    blind: list[list[int]] = []
    scale = max(np.abs(h).max(), np.finfo(float).tiny)
    for group in _groups(modes):
        columns = np.column_stack(_eigenvector_columns(modes, h, group, left))
        singular = np.linalg.svd(columns, compute_uv=False)
        rank = int(np.sum(singular > 1e-10 * scale * np.sqrt(h.shape[0])))
        if rank < columns.shape[1]:
            blind.append([r + 1 for r in group])
    return blind


def unobservable_modes(modes: ModalBasis, c: FloatArray) -> list[list[int]]:
    """Groups of mode numbers (from 1) that the sensors ``C`` cannot see.

    PBH test at each ``i w`` (modes of equal frequency tested together):
    the pair eigenvectors ``e_2r + i e_2r+1`` of A must have linearly
    independent images under ``C A``, i.e. the columns
    ``C[:, 2r] + i C[:, 2r+1]`` of the group must have full rank. On a
    general basis the images under ``C A`` itself (the sensors measure
    rates, Eq. 23): a rigid-body mode's displacement ``e_2r`` has
    ``A e_2r = 0`` and is never observable from rates.

    Parameters
    ----------
    modes : ModalBasis
        The plant's modal analysis.
    c : ndarray, shape (m, 2n)
        The sensors' modal matrix ``C`` (Eq. 23).

    Returns
    -------
    list of list of int
        One list of mode numbers per unobservable group (empty: all
        observable).
    """
    h = c if modes.is_conservative else np.asarray(c @ modes.A)
    return _blind_groups(modes, h, left=False)


def uncontrollable_modes(modes: ModalBasis, actuators: Actuators) -> list[list[int]]:
    """Groups of mode numbers (from 1) the actuators cannot control.

    PBH test on the modal influence ``B_w = P^T [B_q; 0]``: pair r is
    controllable iff its rows ``B_w[2r] + i B_w[2r+1]`` (with the others of
    equal frequency) have full rank -- the dual of the observability test
    (for a rigid-body Jordan block, its rate row ``B_w[2r+1]``).

    Parameters
    ----------
    modes : ModalBasis
        The plant's modal analysis.
    actuators : Actuators
        The actuators whose modal influence is tested.

    Returns
    -------
    list of list of int
        One list of mode numbers per uncontrollable group (empty: all
        controllable).
    """
    return _blind_groups(modes, actuators.modal_influence(modes).T, left=True)


def listed_modes(modes: ModalBasis, groups: Sequence[Sequence[int]]) -> str:
    """``"mode 2 (3.31 rad/s); mode 5 (...), mode 6 (...)"`` for PBH groups.

    Parameters
    ----------
    modes : ModalBasis
        The plant's modal analysis (for the frequencies).
    groups : sequence of sequence of int
        Mode numbers (from 1), as `unobservable_modes` returns them.

    Returns
    -------
    str
    """
    return "; ".join(
        ", ".join(f"mode {r} ({modes.frequencies[r - 1]:.6g} rad/s)" for r in group)
        for group in groups
    )


def check_observable(modes: ModalBasis, c: FloatArray, sensors: Sequence[str]) -> None:
    """Raise `UnobservableError` naming the modes the sensors cannot see.

    Parameters
    ----------
    modes : ModalBasis
        The plant's modal analysis.
    c : ndarray, shape (m, 2n)
        The sensors' modal matrix ``C`` (Eq. 23).
    sensors : sequence of str
        The sensed coordinates, for the message.

    Raises
    ------
    UnobservableError
        If some modes are unobservable (they are named).
    """
    blind = unobservable_modes(modes, c)
    if blind:
        raise UnobservableError(
            f"the sensors {listed(sensors, 8)} leave unobservable: {listed_modes(modes, blind)}"
        )


def check_controllable(modes: ModalBasis, actuators: Actuators) -> None:
    """Raise `UncontrollableError` naming the modes the actuators cannot move.

    Parameters
    ----------
    modes : ModalBasis
        The plant's modal analysis.
    actuators : Actuators
        The actuators tested.

    Raises
    ------
    UncontrollableError
        If some modes are uncontrollable (they are named).
    """
    blind = uncontrollable_modes(modes, actuators)
    if blind:
        raise UncontrollableError(
            f"the actuators {listed(actuators.names, 8)} leave "
            f"uncontrollable: {listed_modes(modes, blind)}"
        )
