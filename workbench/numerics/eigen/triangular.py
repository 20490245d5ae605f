r"""Triangular kernels of the dense modal analysis.

`workbench.numerics.eigen.skew_modes` forms the Gram matrices ``B B^T``, ``B^T B``,
``B^{-T} B^{-1}`` and ``B^{-1} B^{-T}`` of the lower triangular
``B = L_m^{-1} L_k`` and its inverse. They come from LAPACK ``lauum``
(``L^T L`` in a third of the work of ``syrk``, which treats the triangle as
dense); ``T T^T`` is ``lauum`` of the
flipped matrix ``J T J`` (upper triangular, with ``J`` the exchange matrix),
whose ``U U^T`` is ``J T T^T J``.
"""

import scipy.linalg

from ...errors import NumericalError
from ...types import FloatArray

_LAPACK = scipy.linalg.lapack


def lower_gram(t: FloatArray, transpose: bool = False, alpha: float = 1.0) -> FloatArray:
    """``alpha T T^T`` (or ``alpha T^T T`` with `transpose`) of a lower triangular `T`.

    Only the lower triangle of the result is meaningful; `T` is read in its
    lower triangle only. ``T T^T`` is a reversed (negative-stride) view.

    Parameters
    ----------
    t : ndarray, shape (n, n)
        Lower triangular (its upper triangle is not read).
    transpose : bool
        ``T^T T`` instead of ``T T^T``.
    alpha : float
        Scale of the product.

    Returns
    -------
    ndarray, shape (n, n)
        A new array (``T^T T``) or a reversed view of one (``T T^T``).
    """
    if transpose:
        gram, info = _LAPACK.dlauum(t, lower=1)
    else:
        # J T J is upper triangular (U); lauum gives U U^T = J T T^T J in the upper triangle,
        # which flipped back is T T^T in the lower triangle. The flip in is a reversed copy of
        # contiguous memory (a transposed flip would be a strided, cache-hostile copy)
        flipped, info = _LAPACK.dlauum(t[::-1, ::-1], lower=0)
        gram = flipped[::-1, ::-1]  # a reversed view, copied by the caller into place
    if info != 0:  # only an illegal argument: cannot happen here
        raise NumericalError(f"lauum failed (info={info})")
    if alpha != 1.0:
        gram *= alpha
    return gram
