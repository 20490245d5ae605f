"""The general modal analysis against one ``scipy.linalg.eig`` of the state matrix.

For seeded damped, circulatory plants ``m q'' + (g + c) q' + (k + h) q = Q`` of
order n (state dimension 2n), times in one run, interleaved, best of
``--repeats``:

- ``workbench``: ``modal_analysis(system)`` (the general route: eigenvalues,
  right and left modal matrices, the real block form);
- ``eig``: ``scipy.linalg.eig`` of the 2n state matrix, right vectors only;

and prints the ratio with the residuals of the block form
(``max |W^T A V - J| / rho``) and of the biorthogonality (``max |W^T V - I|``).
With ``--sparse ROWS``, the sparse route too: the lowest ``--count`` blocks of
a damped, circulatory spinning lattice of ROWS x ROWS masses (n = 2 ROWS^2;
224 gives n = 100,352), one run, with the largest pair residual, beside
``scipy.sparse.linalg.eigs`` shift-invert about 0 on the same first-order
pencil ``[[-(g + c), -(k + h)], [I, 0]] x = lambda blockdiag(m, I) x`` (its
LU included) for the same count, and its residuals by the same measure
(``max(|A y|, |A z|)`` error over the pair's norm and the spectral radius of
the wanted eigenvalues, as `ModalBasis.pair_residuals`).

    python benchmarks/general_modes.py [--sizes 100 500] [--repeats 3] [--sparse 224 --count 20]
"""

import argparse
import time

import numpy as np
import scipy.linalg
import scipy.sparse
import scipy.sparse.linalg

from workbench import GyroscopicSystem, modal_analysis
from workbench.plant.modal import state_times
from workbench.plant.synthetic import spinning_lattice


def plant(n, seed=0):
    rng = np.random.default_rng(seed)
    x = rng.normal(size=(n, n))
    m = x @ x.T / n + np.eye(n)
    y = rng.normal(size=(n, n))
    k = y @ y.T / n + np.eye(n)
    g = rng.normal(size=(n, n)) / np.sqrt(n)
    h = 0.01 * rng.normal(size=(n, n)) / np.sqrt(n)
    return GyroscopicSystem(m, g - g.T, k, c=0.01 * k + 0.005 * m, h=h - h.T)


def sparse_plant(rows):
    lattice = spinning_lattice(rows, rows)
    n = lattice.n
    turn = scipy.sparse.csr_array(np.array([[0.0, 1.0], [-1.0, 0.0]]))
    h = scipy.sparse.kron(scipy.sparse.eye(n // 2), turn, format="csr")
    return GyroscopicSystem(
        lattice.m, lattice.g, lattice.k, c=0.001 * lattice.k + 0.02 * lattice.m, h=0.5 * h
    )


def arpack_pairs(system, count):
    """``eigs`` shift-invert about 0 on the first-order pencil: the upper eigenvalue
    of each of the `count` lowest pairs and its complex eigenvector."""
    n = system.n
    identity = scipy.sparse.eye(n, format="csc")
    pencil = scipy.sparse.block_array(
        [[-system.velocity_matrix, -system.stiffness_matrix], [identity, None]], format="csc"
    )
    mass = scipy.sparse.block_diag([system.m, identity], format="csc")
    values, vectors = scipy.sparse.linalg.eigs(pencil, k=2 * count, M=mass, sigma=0.0)
    upper = np.flatnonzero(values.imag > 0)
    order = upper[np.argsort(values.imag[upper])][:count]
    return values[order], vectors[:, order]


def arpack_residuals(system, values, vectors, radius):
    """`ModalBasis.pair_residuals`' measure for complex eigenpairs: the larger of
    the real and imaginary columns' ``|A p - p J|`` over ``|p|``, over `radius`."""
    error = state_times(system, vectors.real) + 1j * state_times(system, vectors.imag)
    error -= vectors * values
    # the pair's block form [[s, w], [-w, s]] on (y, z) = (Re x, Im x)
    real = np.linalg.norm(error.real, axis=0) / np.linalg.norm(vectors.real, axis=0)
    imaginary = np.linalg.norm(error.imag, axis=0) / np.linalg.norm(vectors.imag, axis=0)
    return np.maximum(real, imaginary) / radius


def best(call, repeats):
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        call()
        times.append(time.perf_counter() - start)
    return min(times)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[100, 500])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--sparse", type=int, metavar="ROWS", help="also the sparse route")
    parser.add_argument("--count", type=int, default=20, help="blocks of the sparse route")
    args = parser.parse_args()
    header = ("n", "workbench [s]", "eig [s]", "ratio", "decoupling", "biorth")
    widths = (6, 14, 10, 7, 11, 9)
    print(" ".join(f"{name:>{width}}" for name, width in zip(header, widths, strict=True)))
    for n in args.sizes:
        system = plant(n)
        a = system.state_matrices("Q")[0]
        ours = best(lambda system=system: modal_analysis(system), args.repeats)
        floor = best(lambda a=a: scipy.linalg.eig(a), args.repeats)
        residuals = modal_analysis(system).residuals()
        print(
            f"{n:>6} {ours:>14.3f} {floor:>10.3f} {ours / floor:>7.2f} "
            f"{residuals.decoupling:>11.1e} {residuals.orthonormality:>9.1e}"
        )
    if args.sparse:
        system = sparse_plant(args.sparse)
        start = time.perf_counter()
        basis = modal_analysis(system, count=args.count)
        seconds = time.perf_counter() - start
        print(
            f"sparse route, n = {system.n}, lowest {args.count} blocks: {seconds:.1f} s; "
            f"largest pair residual {basis.pair_residuals().max():.1e}, "
            f"|W^T V - I| {basis.residuals().orthonormality:.1e}"
        )
        start = time.perf_counter()
        values, vectors = arpack_pairs(system, args.count)
        theirs = time.perf_counter() - start
        radius = float(np.abs(basis.eigenvalues).max())
        ours = basis.block_eigenvalues[:, 0]
        ours = np.where(ours.imag < 0, ours.conj(), ours)
        ours = ours[np.argsort(ours.imag)]
        print(
            f"eigs (shift-invert on the pencil), same count: {theirs:.1f} s; largest pair "
            f"residual {arpack_residuals(system, values, vectors, radius).max():.1e}; "
            f"largest eigenvalue difference / rho {np.abs(ours - values).max() / radius:.1e}"
        )


if __name__ == "__main__":
    main()
