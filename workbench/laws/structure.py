"""Controllability and observability of the modes (PBH tests).

The plant's eigenvalues are the ``+-i w_r`` of its modal pairs, so the
Popov-Belevitch-Hautus test reduces to a rank test pair by pair (pairs of
equal frequency together) on the modal influence of the actuators or the
modal image of the sensors.
"""

import numpy as np

from ..errors import UncontrollableError, UnobservableError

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


def unobservable_modes(modes, c):
    """Groups of mode numbers (from 1) that the sensors ``C`` cannot see.

    PBH test at each ``i w`` (modes of equal frequency tested together):
    the pair eigenvectors ``e_2r + i e_2r+1`` of A must have linearly
    independent images under ``C A``, i.e. the columns
    ``C[:, 2r] + i C[:, 2r+1]`` of the group must have full rank.
    """
    frequencies = modes.frequencies
    groups, start = [], 0
    for r in range(1, modes.n + 1):
        if r == modes.n or frequencies[r] - frequencies[r - 1] > REPEATED_RTOL * frequencies[r]:
            groups.append(list(range(start, r)))
            start = r
    blind = []
    scale = max(np.abs(c).max(), np.finfo(float).tiny)
    for group in groups:
        columns = np.column_stack([c[:, 2 * r] + 1j * c[:, 2 * r + 1] for r in group])
        singular = np.linalg.svd(columns, compute_uv=False)
        rank = int(np.sum(singular > 1e-10 * scale * np.sqrt(c.shape[0])))
        if rank < len(group):
            blind.append([r + 1 for r in group])
    return blind


def uncontrollable_modes(modes, actuators):
    """Groups of mode numbers (from 1) the actuators cannot control.

    PBH test on the modal influence ``B_w = P^T [B_q; 0]``: pair r is
    controllable iff its rows ``B_w[2r] + i B_w[2r+1]`` (with the others of
    equal frequency) have full rank -- the dual of the observability test.
    """
    return unobservable_modes(modes, actuators.modal_influence(modes).T)


def listed_modes(modes, groups):
    """``"mode 2 (3.31 rad/s); mode 5 (...), mode 6 (...)"`` for PBH groups."""
    return "; ".join(
        ", ".join(f"mode {r} ({modes.frequencies[r - 1]:.6g} rad/s)" for r in group)
        for group in groups
    )


def check_observable(modes, c, sensors):
    """Raise `UnobservableError` naming the modes the sensors cannot see."""
    blind = unobservable_modes(modes, c)
    if blind:
        raise UnobservableError(
            f"the sensors {', '.join(sensors)} leave unobservable: {listed_modes(modes, blind)}"
        )


def check_controllable(modes, actuators):
    """Raise `UncontrollableError` naming the modes the actuators cannot move."""
    blind = uncontrollable_modes(modes, actuators)
    if blind:
        raise UncontrollableError(
            f"the actuators {', '.join(actuators.names)} leave "
            f"uncontrollable: {listed_modes(modes, blind)}"
        )
