r"""Sampled loops with held forces, advanced a block of samples at a time.

A digital law computed every ``dt`` and held closes the recursion

.. math:: s_{k+1} = \Phi s_k + \Gamma F_k, \qquad F_k = f(\ell_k), \quad
          \ell_k = \ell(R s_k),

where ``s`` stacks everything that advances exactly between samples (the
plant's state and the observer's estimate), ``R s`` is what the law reads
and ``\ell`` its discrete levels (a relay's ``-k, 0, +k`` per mode). While
the levels hold, the force is constant and the recursion is affine:

.. math:: s_{k+j} = \Phi^j s_k + \Big(\sum_{i<j} \Phi^i\Big) \Gamma F_k .

So a block of ``J`` samples is one matrix product with the stacked powers
``[\Phi; \dots; \Phi^J]`` and their partial sums, the levels of the whole
block one vectorized evaluation, and the block is cut at the first sample
whose levels differ, where the force changes and the next block starts.
Nothing is approximated: each state is the exact ``Phi``-recursion, in a
different order of the same floating-point products (agreement with the
sample-by-sample loop is rounding, measured in tests/test_held_recursion.py).
The block length adapts: it doubles while no level changes and restarts
short after a change, so a relay that chatters costs short blocks and a
coasting run long ones.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..checks import as_real_array, as_square_matrix, as_vector, instance_of, integer_in_range
from ..errors import DimensionError, NumericalError
from ..types import FloatArray

__all__ = ["HeldRecursion", "held_recursion"]

#: The longest block (stacked powers of the one-sample transition).
MAX_BLOCK = 128

#: The first block and the one after a level change.
_FIRST_BLOCK = 8


@dataclass(frozen=True, eq=False)
class HeldRecursion:
    r"""The stacked powers of a held-force recursion (`held_recursion`).

    Attributes
    ----------
    powers : ndarray, shape (J, N, N)
        ``Phi^1 ... Phi^J``.
    sums : ndarray, shape (J, N, p)
        ``sum_{i<j} Phi^i Gamma`` for ``j = 1 ... J``.
    """

    powers: FloatArray
    sums: FloatArray

    @classmethod
    def of(cls, phi: FloatArray, gamma: FloatArray, block: int = MAX_BLOCK) -> HeldRecursion:
        """The powers up to `block`, by doubling (``log2 block`` stacked products).

        Parameters
        ----------
        phi : ndarray, shape (N, N)
            The one-sample transition.
        gamma : ndarray, shape (N, p)
            The one-sample response to a held force.
        block : int
            The longest block.

        Returns
        -------
        HeldRecursion

        Raises
        ------
        DimensionError
            If `phi` is not square or `gamma` has another number of rows.
        NonFiniteError
            For a non-finite entry.
        ArgumentError
            If `block` is not a positive integer.
        """
        phi = as_square_matrix(phi, "phi")
        gamma = as_real_array(gamma, "gamma", ndim=2)
        size = phi.shape[0]
        if gamma.shape[0] != size:
            raise DimensionError(f"gamma has {gamma.shape[0]} rows; phi has {size}")
        block = integer_in_range(block, "block", 1, 1 << 16)
        powers = np.empty((block, size, size))
        sums = np.empty((block, size, gamma.shape[1]))
        powers[0], sums[0] = phi, gamma
        done = 1
        while done < block:  # [Phi^(done+1) .. Phi^(2 done)] = [Phi .. Phi^done] Phi^done
            more = min(done, block - done)
            top = powers[done - 1]
            powers[done : done + more] = powers[:more] @ top
            # sum_{i < done+j} Phi^i G = S_done + Phi^done S_j
            sums[done : done + more] = sums[done - 1] + top @ sums[:more]
            done += more
        return cls(powers, sums)


def held_recursion(
    steps: HeldRecursion,
    read: FloatArray,
    levels: Callable[[FloatArray], FloatArray],
    forces: Callable[[FloatArray], FloatArray],
    s0: FloatArray,
    count: int,
) -> tuple[FloatArray, FloatArray]:
    """Run ``s_{k+1} = Phi s_k + Gamma f(levels(R s_k))`` for `count` samples.

    Parameters
    ----------
    steps : HeldRecursion
        The stacked powers of ``Phi`` and ``Gamma``.
    read : ndarray, shape (m, N)
        ``R``: what the law reads.
    levels : callable
        ``(m, K) -> (L, K)``: the law's discrete levels, column by column.
    forces : callable
        ``(L,) -> (p,)``: the held force of a column of levels.
    s0 : ndarray, shape (N,)
        The initial state.
    count : int
        Number of samples after the initial one.

    Returns
    -------
    states : ndarray, shape (N, count + 1)
        At the samples.
    held : ndarray, shape (p, count + 1)
        The force held from each sample (at the last: the law's there).

    Raises
    ------
    DimensionError
        If `read` or `s0` do not fit the state size of `steps`.
    NonFiniteError
        For a non-finite entry of `read` or `s0`.
    NumericalError
        If the states overflow (an unstable loop).
    """
    instance_of(steps, "steps", HeldRecursion)
    size = steps.powers.shape[1]
    read = as_real_array(read, "read", ndim=2)
    if read.shape[1] != size:
        raise DimensionError(f"read has {read.shape[1]} columns; the state has {size} entries")
    s0 = as_vector(s0, "s0", size)
    count = integer_in_range(count, "count", 0, 1 << 40)
    powers, sums = steps.powers, steps.sums
    longest, size, inputs = powers.shape[0], powers.shape[1], sums.shape[2]
    # [Phi^j, S_j] side by side: a block is one product with [s_k; F_k]
    stacked = np.concatenate([powers, sums], axis=2).reshape(longest * size, size + inputs)
    start = np.empty(size + inputs)
    states = np.empty((size, count + 1))
    held = np.empty((inputs, count + 1))
    states[:, 0] = s0
    level = levels((read @ s0)[:, None])[:, 0]
    force = forces(level)
    k, block = 0, _FIRST_BLOCK
    with np.errstate(over="raise", invalid="raise"):
        try:
            while k < count:
                length = min(block, count - k, longest)
                rows = length * size
                start[:size], start[size:] = states[:, k], force
                ahead = (stacked[:rows] @ start).reshape(length, size)
                found = levels(read @ ahead.T)
                changed = np.flatnonzero((found != level[:, None]).any(axis=0))
                taken = length if changed.size == 0 else int(changed[0]) + 1
                states[:, k + 1 : k + taken + 1] = ahead[:taken].T
                held[:, k : k + taken] = force[:, None]
                k += taken
                if changed.size:
                    level = found[:, taken - 1]
                    force = forces(level)
                    block = _FIRST_BLOCK
                else:
                    block = min(2 * block, longest)
        except FloatingPointError:
            raise NumericalError(
                "the sampled loop overflows within the horizon (an unstable design)"
            ) from None
    held[:, count] = force
    return states, held
