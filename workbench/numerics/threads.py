"""BLAS threads for the small dense problems the workbench mostly solves.

A closed loop of a few dozen states is advanced, integrated and measured
by many products of small matrices. On them OpenBLAS's threads cost more in
waking and joining than they give (measured in docs/performance.md), and in
a study's worker processes they contend with the other workers for the same
cores. `blas_threads_for` runs a block with
one BLAS thread when the problem is small, through threadpoolctl, and
leaves large problems (dense eigenproblems of thousands of states) their
threads.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from functools import cache

from threadpoolctl import ThreadpoolController

from ..checks import integer_in_range

__all__ = ["SMALL_PROBLEM", "blas_threads_for"]

#: Largest matrix order solved with one BLAS thread.
SMALL_PROBLEM = 256


@cache
def _controller() -> ThreadpoolController:
    """The process's BLAS libraries (numpy's and scipy's), found once."""
    import scipy.linalg  # noqa: F401  (loaded first, so that its BLAS is found too)

    return ThreadpoolController()


@contextmanager
def blas_threads_for(size: int) -> Iterator[None]:
    """One BLAS thread inside the block if `size` is at most `SMALL_PROBLEM`.

    Parameters
    ----------
    size : int
        The order of the largest matrix the block works on.

    Yields
    ------
    None
    """
    if integer_in_range(size, "size", 0, 1 << 62) > SMALL_PROBLEM:
        yield
        return
    with _controller().limit(limits=1, user_api="blas"):
        yield
