"""The dense modal analysis's symmetric eigensolver against LAPACK ``syevd``.

For random symmetric matrices of order N and for ``K^T K`` of a random skew
``K`` (each eigenvalue twice, as in the modal analysis), times in
interleaved rounds (best of them):

- ``numpy eigh``: ``numpy.linalg.eigh`` (the modal-analysis floor);
- ``scipy evd``: ``scipy.linalg.eigh(driver="evd")``, LAPACK ``syevd``;
- ``eigh_lower``: `workbench.numerics.eigen.symmetric_eigen.eigh_lower` (``sytrd``,
  ``stevd``, the reflectors applied 128 at a time);

and its stages: ``sytrd``, ``stevd`` (divide and conquer on the
tridiagonal form) and ``apply`` (``V = Q Z``); ``ormtr`` is
``scipy evd - sytrd - stevd``, what ``syevd`` spends applying the reflectors
32 at a time. ``residual`` is ``||H V - V diag(w)||_2 / ||H||_2`` and
``orth`` ``||V^T V - I||_2`` of `eigh_lower`, with syevd's beside them.

Run:  python benchmarks/symmetric_eigen.py [--sizes 1200 2000] [--repeats 5]
"""

import argparse
import time

import numpy as np
import scipy.linalg
from scipy.linalg import lapack

from workbench.numerics.eigen.symmetric_eigen import _apply_reflectors, eigh_lower


def matrices(size, seed):
    x = np.random.default_rng(seed).standard_normal((size, size))
    skew = x - x.T
    return {"random": x + x.T, "doubled": skew.T @ skew}


def quality(matrix, eigenvalues, vectors):
    scale = np.linalg.norm(matrix, 2)
    residual = np.linalg.norm(matrix @ vectors - vectors * eigenvalues, 2) / scale
    return residual, np.linalg.norm(vectors.T @ vectors - np.eye(matrix.shape[0]), 2)


def stages(matrix):
    """Times of sytrd, stevd and the blocked application, one call each."""
    size = matrix.shape[0]
    h = np.asfortranarray(matrix)
    lwork = int(lapack.dsytrd_lwork(size, lower=1)[0])
    start = time.perf_counter()
    reduced, diagonal, off_diagonal, tau, _ = lapack.dsytrd(h, lower=1, lwork=lwork)
    middle = time.perf_counter()
    _, z, _ = lapack.dstevd(diagonal, off_diagonal, compute_v=1)
    after = time.perf_counter()
    _apply_reflectors(reduced, tau, z)
    end = time.perf_counter()
    return {"sytrd": middle - start, "stevd": after - middle, "apply": end - after}


def measure(matrix, repeats, pause):
    calls = {
        "numpy eigh": lambda: np.linalg.eigh(matrix),
        "scipy evd": lambda: scipy.linalg.eigh(matrix, driver="evd", check_finite=False),
        "eigh_lower": lambda: eigh_lower(np.asfortranarray(matrix)),
    }
    times = {name: np.inf for name in (*calls, "sytrd", "stevd", "apply")}
    for _ in range(repeats):
        for name, call in calls.items():
            time.sleep(pause)
            start = time.perf_counter()
            call()
            times[name] = min(times[name], time.perf_counter() - start)
        time.sleep(pause)
        for name, value in stages(matrix).items():
            times[name] = min(times[name], value)
    times["ormtr"] = times["scipy evd"] - times["sytrd"] - times["stevd"]
    return times


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", nargs="+", type=int, default=[1200, 2000])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--pause", type=float, default=0.2)
    args = parser.parse_args(argv)
    print("times [ms], best of the rounds; ormtr = scipy evd - sytrd - stevd (inferred)")
    columns = ("numpy eigh", "scipy evd", "eigh_lower", "sytrd", "stevd", "apply", "ormtr")
    print(
        f"{'matrix':>8} {'N':>5} "
        + " ".join(f"{name:>10}" for name in columns)
        + f" {'residual':>9} {'(syevd)':>9} {'orth':>9} {'(syevd)':>9}"
    )
    for size in args.sizes:
        for label, matrix in matrices(size, seed=size).items():
            times = measure(matrix, args.repeats, args.pause)
            ours = quality(matrix, *eigh_lower(np.asfortranarray(matrix)))
            theirs = quality(matrix, *scipy.linalg.eigh(matrix, driver="evd"))
            print(
                f"{label:>8} {size:5d} "
                + " ".join(f"{1e3 * times[name]:10.0f}" for name in columns)
                + f" {ours[0]:9.1e} {theirs[0]:9.1e} {ours[1]:9.1e} {theirs[1]:9.1e}"
            )


if __name__ == "__main__":
    main()
