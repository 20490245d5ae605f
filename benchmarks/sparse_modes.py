"""Lowest modes of sparse gyroscopic models against ARPACK on the 2n pencil.

For FE-like sparse models of n = 10^3, 10^4, 10^5 coordinates, times in
one run, side by side:

- ``workbench``: ``modal_analysis(system, count=r)`` (the default sparse
  route, a Krylov iteration on ``T = G^{-1} M`` on n-size vectors, one
  solve with the sparse factor of ``k`` per step), and separately the
  system's construction (checks and sparse Cholesky factorizations of
  ``m`` and ``k``);
- ``arnoldi``: `workbench.numerics.eigen.sparse_modes.lowest_pairs`, the second
  route (ARPACK's Arnoldi on the same ``T``, 2n-vectors);
- ``eigs``: `scipy.sparse.linalg.eigs` shift-invert about 0 on the first-
  order linearization ``-G x = lambda M x`` (2n x 2n, sparse; its LU of
  ``G`` included), for the same 2r eigenvalues ``+-i w``;

and prints both routes' largest relative residual (the same measure,
`workbench.numerics.eigen.sparse_modes.pair_residuals`) and the largest relative
difference of their frequencies. Each time is the best of `--repeats`
(one run at n = 10^5).

Models (``--model``): ``lattice`` (default), `spinning_lattice`, a spinning
lattice of point masses (second-order FE scaling); ``rotor``, `fe_rotor`,
a finely meshed Timoshenko shaft with disks (badly scaled: rotations and
translations, a stiffness condition number growing as the fourth power of
the mesh).

Run:  python benchmarks/sparse_modes.py [--sizes 1000 10000 100000] [--count 20]
"""

import argparse
import time

import numpy as np
import scipy.sparse.linalg

from workbench import modal_analysis
from workbench.numerics.eigen.sparse_modes import lowest_pairs, pair_residuals
from workbench.plant.fe_rotor import fe_rotor
from workbench.plant.synthetic import spinning_lattice


def build(model, n):
    """The model with about n coordinates."""
    if model == "rotor":
        return fe_rotor(elements=max(2, round(n / 4) - 1)).system(spin_rate=500.0)
    rows = max(2, round(np.sqrt(n / 2 * 0.8)))
    return spinning_lattice(rows, max(2, round(n / 2 / rows)))


def arpack_reference(system, count):
    """``eigs`` shift-invert on the 2n pencil: frequencies and pairs ``[Re v, Im v]``."""
    values, vectors = scipy.sparse.linalg.eigs(-system.G, k=2 * count, M=system.M, sigma=0.0)
    positive = np.flatnonzero(values.imag > 0)
    order = positive[np.argsort(values.imag[positive])]
    p = np.empty((2 * system.n, 2 * order.size))
    p[:, 0::2], p[:, 1::2] = vectors[:, order].real, vectors[:, order].imag
    return values.imag[order], p


def best(function, repeats):
    times, result = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        result = function()
        times.append(time.perf_counter() - start)
    return min(times), result


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[1000, 10_000, 100_000])
    parser.add_argument("--count", type=int, default=20, help="pairs wanted (default 20)")
    parser.add_argument("--model", choices=("lattice", "rotor"), default="lattice")
    parser.add_argument("--repeats", type=int, default=3)
    arguments = parser.parse_args()
    header = (
        f"{'n':>7} {'build [s]':>9} {'workbench [s]':>13} {'arnoldi [s]':>11} {'eigs [s]':>9} "
        f"{'ratio':>6} {'residual wb':>11} {'res. arnoldi':>12} {'residual eigs':>13} "
        f"{'freq diff':>9}"
    )
    print(f"model {arguments.model}, lowest {arguments.count} pairs")
    print(header)
    for size in arguments.sizes:
        repeats = 1 if size >= 50_000 else arguments.repeats
        build_time, system = best(lambda size=size: build(arguments.model, size), 1)
        ours, modes = best(lambda s=system: modal_analysis(s, count=arguments.count), repeats)
        second, (arnoldi, p_arnoldi) = best(
            lambda s=system: lowest_pairs(s, arguments.count), repeats
        )
        theirs, (frequencies, p) = best(
            lambda s=system: arpack_reference(s, arguments.count), repeats
        )
        difference = max(
            np.abs(frequencies / modes.frequencies - 1.0).max(),
            np.abs(arnoldi / modes.frequencies - 1.0).max(),
        )
        print(
            f"{system.n:>7} {build_time:>9.2f} {ours:>13.2f} {second:>11.2f} {theirs:>9.2f} "
            f"{theirs / ours:>6.2f} {modes.pair_residuals().max():>11.1e} "
            f"{pair_residuals(system, arnoldi, p_arnoldi).max():>12.1e} "
            f"{pair_residuals(system, frequencies, p).max():>13.1e} {difference:>9.1e}",
            flush=True,
        )
    print(
        "ratio: eigs time over workbench time in the same run; residuals: "
        "w ||T v - (i/w) v||_M / ||v||_M, the largest over the pairs; freq diff: the "
        "largest relative difference of the other two routes' frequencies from the workbench's"
    )


if __name__ == "__main__":
    main()
