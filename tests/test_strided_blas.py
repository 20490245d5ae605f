"""BLAS on strided views (workbench.numerics.eigen.strided_blas) and the triangular
kernels of the dense modal analysis built on it, against numpy products."""

import numpy as np
import pytest

from workbench.numerics.eigen.skew_modes import (
    _inverse_blocks,
    _lower_product,
    _merge_near_clusters,
    _skew_blocks,
    _SkewBlocks,
    lower_inverse,
    skew_congruence,
)
from workbench.numerics.eigen.strided_blas import gemm, lower_solve, lower_times, syrk_lower

EPS = np.finfo(float).eps
ONES_32 = np.ones((3, 2), order="F")


def random_f(rows, columns, seed):
    return np.asfortranarray(np.random.default_rng(seed).standard_normal((rows, columns)))


def operand(shape, transposed, seed):
    """A strided block of an F-ordered matrix and its ``op`` (of `shape`)."""
    rows, columns = shape[::-1] if transposed else shape
    block = random_f(rows + 3, columns + 2, seed)[2 : 2 + rows, 1 : 1 + columns]
    return block, (block.T if transposed else block)


@pytest.mark.parametrize("transpose_a", [False, True])
@pytest.mark.parametrize("transpose_b", [False, True])
def test_gemm_updates_only_its_view(transpose_a, transpose_b):
    big = random_f(40, 30, seed=1)
    before = big.copy(order="F")
    a, op_a = operand((9, 7), transpose_a, seed=2)
    b, op_b = operand((7, 6), transpose_b, seed=3)
    target = big[5:14, 4:10]
    expected = 0.5 * target - 2.0 * (op_a @ op_b)
    gemm(-2.0, a, b, 0.5, target, transpose_a=transpose_a, transpose_b=transpose_b)
    np.testing.assert_allclose(target, expected, rtol=0, atol=100 * EPS)
    outside = np.ones(big.shape, dtype=bool)
    outside[5:14, 4:10] = False
    assert np.array_equal(big[outside], before[outside])


def test_gemm_reads_c_ordered_operands_as_transposes():
    a, b = np.random.default_rng(4).standard_normal((2, 6, 6))  # C-ordered
    c = np.zeros((6, 6), order="F")
    gemm(1.0, a, b, 0.0, c)
    np.testing.assert_allclose(c, a @ b, rtol=0, atol=100 * EPS)


def test_syrk_lower_leaves_the_upper_triangle():
    a = random_f(30, 9, seed=5)[3:20]
    c = np.full((17, 17), 7.0, order="F")
    syrk_lower(2.0, a, 1.0, c)
    expected = 7.0 + 2.0 * a @ a.T
    np.testing.assert_allclose(np.tril(c), np.tril(expected), rtol=0, atol=100 * EPS)
    assert np.all(c[np.triu_indices(17, 1)] == 7.0)
    square = np.full((9, 9), np.nan, order="F")  # beta = 0: c is not read
    syrk_lower(1.0, a, 0.0, square, transpose=True)
    np.testing.assert_allclose(np.tril(square), np.tril(a.T @ a), rtol=0, atol=100 * EPS)


def test_lower_times_on_a_block_of_rows():
    lower = np.asfortranarray(np.tril(random_f(8, 8, seed=6)) + 4 * np.eye(8))
    big = random_f(20, 5, seed=7)
    rows = big[6:14]
    expected = lower.T @ rows
    lower_times(lower, rows, transpose=True)
    np.testing.assert_allclose(big[6:14], expected, rtol=0, atol=100 * EPS)


@pytest.mark.parametrize("transpose", [False, True])
def test_lower_solve_on_a_block_of_rows(transpose):
    lower = np.asfortranarray(np.tril(random_f(8, 8, seed=6)) + 4 * np.eye(8))
    big = random_f(20, 5, seed=7)
    before = big.copy(order="F")
    rows = big[6:14]
    expected = np.linalg.solve(lower.T if transpose else lower, 3.0 * rows)
    lower_solve(lower, rows, transpose=transpose, alpha=3.0)
    np.testing.assert_allclose(big[6:14], expected, rtol=0, atol=100 * EPS)
    assert np.array_equal(big[:6], before[:6]) and np.array_equal(big[14:], before[14:])


@pytest.mark.parametrize(
    "call, message",
    [
        (
            lambda: gemm(1.0, np.ones((3, 2)), np.ones((3, 2)), 0.0, np.ones((3, 2), order="F")),
            "shapes",
        ),
        (lambda: gemm(1.0, np.eye(2), np.eye(2), 0.0, np.eye(2)[::-1]), "stride"),
        (
            lambda: gemm(1.0, np.eye(2), np.eye(2), 0.0, np.ones((2, 2), dtype=np.float32)),
            "float64",
        ),
        (lambda: lower_times(np.eye(3), np.ones((2, 2), order="F")), "shapes"),
        (lambda: lower_solve(np.eye(3), np.ones((2, 2), order="F")), "trsm shapes"),
        (
            lambda: syrk_lower(1.0, np.ones((2, 3), order="F"), 0.0, np.ones((3, 3), order="F")),
            "shapes",
        ),
    ],
)
def test_bad_layouts_are_refused_before_the_call(call, message):
    with pytest.raises((ValueError, TypeError), match=message):
        call()


def test_a_read_only_target_is_refused():
    c = np.zeros((2, 2), order="F")
    c.flags.writeable = False
    with pytest.raises(ValueError, match="read-only"):
        gemm(1.0, np.eye(2, order="F"), np.eye(2, order="F"), 0.0, c)


def triangular_pair(n, seed):
    x = np.random.default_rng(seed).standard_normal((n, n))
    factor = np.asfortranarray(np.linalg.cholesky(x @ x.T + n * np.eye(n)))
    return (
        lower_inverse(factor),
        np.asfortranarray(np.linalg.cholesky(x.T @ x + np.eye(n))),
        x - x.T,
    )


@pytest.mark.parametrize("n", [1, 2, 63, 64, 65, 200])
@pytest.mark.parametrize("block", [16, 64])
def test_skew_congruence_and_lower_product(n, block):
    t, other, g = triangular_pair(n, seed=n)
    expected = t @ g @ t.T
    for ordered in (g, np.asfortranarray(g)):  # C-ordered g is read as -g^T
        result = skew_congruence(t, ordered)
        assert np.array_equal(result, -result.T)  # exactly skew
        scale = np.abs(t).max() ** 2 * np.abs(g).max() * n
        np.testing.assert_allclose(result, expected, rtol=0, atol=10 * EPS * scale)
    product = _lower_product(t, other, block=block)
    assert np.all(np.triu(product, 1) == 0.0)
    scale = np.abs(t).max() * np.abs(other).max() * n
    np.testing.assert_allclose(product, t @ other, rtol=0, atol=10 * EPS * scale)


@pytest.mark.parametrize(
    "ranges, merged",
    [
        # cluster, pair, cluster -> one; a cluster right after another -> one
        ([(0, 4), (4, 6), (6, 10), (10, 12)], [(0, 10), (10, 12)]),
        ([(0, 2), (2, 6), (6, 12), (12, 14)], [(0, 2), (2, 12), (12, 14)]),
        # two pairs apart, or beyond the size limit: kept apart
        ([(0, 4), (4, 6), (6, 8), (8, 12)], [(0, 4), (4, 6), (6, 8), (8, 12)]),
        ([(0, 40), (40, 42), (42, 70)], [(0, 40), (40, 42), (42, 70)]),
    ],
)
def test_near_clusters_merge(ranges, merged):
    assert _merge_near_clusters(ranges, limit=64) == merged


def test_column_strides_are_checked():
    base = np.zeros((6, 6), order="F")
    too_small = np.lib.stride_tricks.as_strided(base, shape=(4, 2), strides=(8, 16))
    with pytest.raises(ValueError, match="column stride"):
        gemm(1.0, np.eye(4, order="F"), np.ones((4, 2), order="F"), 0.0, too_small)
    with pytest.raises(ValueError, match="column stride"):  # negative: columns reversed
        gemm(1.0, np.eye(4, order="F"), np.ones((4, 2), order="F"), 0.0, base[:4, 5:1:-2])


def test_sizes_beyond_32_bits_are_refused_before_the_call():
    # a view whose column stride does not fit a C int (never touched: refused first)
    base = np.zeros((1, 2), order="F")
    huge = np.lib.stride_tricks.as_strided(base, shape=(1, 2), strides=(8, 8 * (2**32 + 2)))
    with pytest.raises(ValueError, match="up to"):
        gemm(1.0, np.ones((1, 1)), np.ones((1, 2), order="F"), 0.0, huge)


def test_overlapping_operands_are_refused():
    x = random_f(5, 5, seed=8)
    with pytest.raises(ValueError, match="overlaps"):
        gemm(1.0, x, x, 0.0, x)
    with pytest.raises(ValueError, match="overlaps"):
        syrk_lower(1.0, x, 0.0, x)
    with pytest.raises(ValueError, match="overlaps"):
        lower_times(x, x)
    with pytest.raises(ValueError, match="overlaps"):
        lower_solve(x, x)


@pytest.mark.parametrize(
    "call",
    [
        lambda c: syrk_lower(1.0, np.ones((2, 2), order="F"), 0.0, c),
        lambda c: lower_times(np.eye(2, order="F"), c),
        lambda c: lower_solve(np.eye(2, order="F"), c),
    ],
)
def test_read_only_targets_are_refused_by_every_routine(call):
    c = np.zeros((2, 2), order="F")
    c.flags.writeable = False
    with pytest.raises(ValueError, match="read-only"):
        call(c)


def test_syrk_into_a_block_of_a_larger_matrix():
    big = np.full((12, 12), 3.0, order="F")
    a = random_f(5, 4, seed=9)
    syrk_lower(1.0, a, 1.0, big[6:11, 2:7])  # leading dimension 12
    expected = np.full((12, 12), 3.0)
    block = expected[6:11, 2:7]
    lower = np.tril_indices(5)
    block[lower] += (a @ a.T)[lower]
    np.testing.assert_allclose(big, expected, rtol=0, atol=100 * EPS)


def test_gemm_with_no_inner_dimension_scales_c():
    c = np.full((3, 2), 2.0, order="F")
    gemm(1.0, np.ones((3, 0), order="F"), np.ones((0, 2), order="F"), 0.5, c)
    assert np.all(c == 1.0)


@pytest.mark.parametrize("case", ["S", "inverse"])
def test_squared_blocks_against_the_dense_square(case):
    """The blocks written into the 2n x 2n matrix are those of K^T K."""
    n = 7
    rng = np.random.default_rng(10)
    x = rng.standard_normal((n, n))
    skew = x - x.T
    t = np.asfortranarray(np.tril(rng.standard_normal((n, n))) + 3 * np.eye(n))
    if case == "S":  # K = [[X, T], [-T^T, 0]]
        operator = _SkewBlocks(np.asfortranarray(skew), t, None)
        dense = np.block([[skew, t], [-t.T, np.zeros((n, n))]])
    else:  # K = [[0, -T^T], [T, Z]]
        operator = _SkewBlocks(None, t, np.asfortranarray(skew), transposed=True, sign=-1.0)
        dense = np.block([[np.zeros((n, n)), -t.T], [t, skew]])
    h = np.full((2 * n, 2 * n), np.nan, order="F")
    blocks = [h[:n, :n], h[n:, :n], h[n:, n:]]
    written = operator.squared_blocks(2.0, blocks)
    assert written == (True, True, True)
    expected = 2.0 * dense.T @ dense
    lower = np.tril_indices(2 * n)
    np.testing.assert_allclose(h[lower], expected[lower], rtol=0, atol=1e-12)
    operator.squared_blocks(-1.0, blocks, written)  # accumulated: 2 - 1 = 1 times K^T K
    np.testing.assert_allclose(h[lower], 0.5 * expected[lower], rtol=0, atol=1e-12)


def test_a_cluster_after_a_cluster_merges_within_the_limit_only():
    assert _merge_near_clusters([(0, 30), (30, 70)], limit=64) == [(0, 30), (30, 70)]
    assert _merge_near_clusters([(0, 30), (30, 60)], limit=64) == [(0, 60)]


@pytest.mark.parametrize("ordered", ["F", "C"])
def test_skew_blocks_apply_and_invert_the_computed_s(ordered):
    """``K @ v`` for both operators against their dense matrices (the input
    in any layout), and the inverse's blocks (``B^{-1}``, ``L_k^{-1} g
    L_k^{-T}``) the inverse of ``S``."""
    n = 9
    m_inverse, k_factor, g = triangular_pair(n, seed=11)
    s_g, b = _skew_blocks(m_inverse, k_factor, g)
    skew = _SkewBlocks(s_g, b, None)
    inverse = _inverse_blocks(b, k_factor, g)
    dense = np.block([[s_g, b], [-b.T, np.zeros((n, n))]])
    dense_inverse = np.block([[np.zeros((n, n)), -inverse.t.T], [inverse.t, inverse.z]])
    np.testing.assert_allclose(dense_inverse @ dense, np.eye(2 * n), rtol=0, atol=1e-12)
    assert np.array_equal(inverse.z, -inverse.z.T)  # exactly skew
    wide = np.asarray(np.random.default_rng(12).standard_normal((2 * n, 6)), order=ordered)
    for vectors in (wide, wide[:, ::2], wide[:, :1], wide[:, :0]):  # strided in both: copied
        for operator, matrix in ((skew, dense), (inverse, dense_inverse)):
            product = operator @ vectors
            assert product.flags.f_contiguous and product.shape == vectors.shape
            scale = np.abs(matrix).max() * max(np.abs(vectors).max(initial=0.0), 1.0) * 2 * n
            np.testing.assert_allclose(product, matrix @ vectors, rtol=0, atol=10 * EPS * scale)


@pytest.mark.parametrize("n", [1, 2, 64, 130])
def test_skew_congruence_by_solves(n):
    _, factor, g = triangular_pair(n, seed=n + 20)
    inverse = np.linalg.inv(factor)
    expected = inverse @ g @ inverse.T
    for ordered in (g, np.asfortranarray(g)):  # C-ordered g is read as -g^T
        result = skew_congruence(factor, ordered, solve=True)
        assert np.array_equal(result, -result.T)  # exactly skew
        scale = np.abs(inverse).max() ** 2 * np.abs(g).max() * n
        np.testing.assert_allclose(result, expected, rtol=0, atol=10 * EPS * scale)
