"""The per-sample loops the block-advanced routes replaced, kept as references.

`sampled_response` is `ModalRealization.sampled_response` as it was, one
sample at a time in physical coordinates, the observer stepped apart from
the plant; tests/test_held_recursion.py checks the block route against it.
"""

import numpy as np
import scipy.linalg


def _zoh(a, b, dt):
    size, inputs = a.shape[0], b.shape[1]
    block = np.zeros((size + inputs, size + inputs))
    block[:size, :size], block[:size, size:] = a * dt, b * dt
    exponential = scipy.linalg.expm(block)
    return exponential[:size, :size], exponential[:size, size:]


def sampled_response(design, x0, dt, steps, plant=None):
    """``(x, forces, seen)`` of a realized modal law's sampled loop, sample by sample."""
    modes, system, n = design.modes, design.modes.system, design.modes.n
    true = system if plant is None else plant
    a, _ = true.state_matrices("Q")
    transition, held = _zoh(a, design.actuators.input_matrix(true), dt)
    to_modal = modes.to_modal_matrix
    x = np.empty((2 * n, steps + 1))
    seen = np.empty((2 * n, steps + 1))
    forces = np.empty((design.actuators.p, steps + 1))
    x[:, 0] = x0
    law = design.law.force_function(modes.frequencies, blocks=modes.blocks)
    allocation = design.allocation

    def force_of(w):
        return allocation @ law(w)

    observer = design.observer
    if observer is not None:
        rows = [system.coordinates.index(name) for name in observer.sensors]
        inputs = np.hstack([observer.B0, observer.N0 @ design.influence])
        estimate_step, estimate_held = _zoh(observer.A0, inputs, dt)
        estimate = np.zeros(2 * n)
    for k in range(steps + 1):
        seen[:, k] = estimate if observer is not None else to_modal @ x[:, k]
        forces[:, k] = force_of(seen[:, k])
        if k == steps:
            break
        x[:, k + 1] = transition @ x[:, k] + held @ forces[:, k]
        if observer is not None:
            measured = np.concatenate([x[rows, k], forces[:, k]])
            estimate = estimate_step @ estimate + estimate_held @ measured
    return x, forces, seen
