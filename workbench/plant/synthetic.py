"""Synthetic gyroscopic plants for scaling studies and benchmarks."""

import numpy as np

from .gyroscopic import GyroscopicSystem

__all__ = ["random_system"]


def _spd(rng, n, condition):
    q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    return (q * np.geomspace(1.0, condition, n)) @ q.T


def random_system(n, seed=0, *, mass_condition=10.0, stiffness_condition=100.0):
    """A random undamped gyroscopic system of order n (reproducible by `seed`).

    ``m`` and ``k`` symmetric positive definite with eigenvalues spread
    geometrically over the given condition numbers, ``g`` skew-symmetric
    with entries of order ``1/sqrt(2n)``.

    Examples
    --------
    >>> from workbench.plant.synthetic import random_system
    >>> random_system(5).is_gyroscopic
    True
    """
    rng = np.random.default_rng(seed)
    m = _spd(rng, n, mass_condition)
    c = rng.standard_normal((n, n))
    k = _spd(rng, n, stiffness_condition)
    return GyroscopicSystem(m, (c - c.T) / np.sqrt(2 * n), k)
