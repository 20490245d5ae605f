"""The general modal analysis against one ``scipy.linalg.eig`` of the state matrix.

For seeded damped, circulatory plants ``m q'' + (g + c) q' + (k + h) q = Q`` of
order n (state dimension 2n), times in one run, interleaved, best of
``--repeats``:

- ``workbench``: ``modal_analysis(system)`` (the general route: eigenvalues,
  right and left modal matrices, the real block form);
- ``eig``: ``scipy.linalg.eig`` of the 2n state matrix, right vectors only;

and prints the ratio with the residuals of the block form
(``max |W^T A V - J| / rho``) and of the biorthogonality (``max |W^T V - I|``).

    python benchmarks/general_modes.py [--sizes 100 500] [--repeats 3]
"""

import argparse
import time

import numpy as np
import scipy.linalg

from workbench import GyroscopicSystem, modal_analysis


def plant(n, seed=0):
    rng = np.random.default_rng(seed)
    x = rng.normal(size=(n, n))
    m = x @ x.T / n + np.eye(n)
    y = rng.normal(size=(n, n))
    k = y @ y.T / n + np.eye(n)
    g = rng.normal(size=(n, n)) / np.sqrt(n)
    h = 0.01 * rng.normal(size=(n, n)) / np.sqrt(n)
    return GyroscopicSystem(m, g - g.T, k, c=0.01 * k + 0.005 * m, h=h - h.T)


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


if __name__ == "__main__":
    main()
