"""Modal analysis cost against the LAPACK floor and the alternatives.

For seeded random gyroscopic systems of order n (state dimension 2n),
times in one run:

- ``workbench``: ``modal_analysis(GyroscopicSystem(m, g, k))``,
  construction and validation included;
- ``floor``: ``numpy.linalg.eigh`` of a random symmetric 2n x 2n matrix
  (eigenvalues and eigenvectors), the LAPACK floor for this problem;
- ``textbook``: Meirovitch's generalized symmetric problem
  ``scipy.linalg.eigh(G^T M^-1 G, M)``, the formation of ``G^T M^-1 G``
  included;
- ``scipy eig``: ``scipy.linalg.eig`` of the 2n state matrix ``-M^-1 G``;
- ``modal_form``: ``control.modal_form`` of the plant's StateSpace;

and prints the times, the ratios to the floor, and the residuals of
``P^T M P = I`` and ``P^T G P = -A`` with the largest relative frequency
difference to ``scipy.linalg.eig``. Each time is the best of a few
repeats taken in interleaved rounds, so that a slow spell of the machine
touches all columns alike; ``paired`` is the median over the rounds of
the workbench's time over the floor's in the same round.

Run:  python benchmarks/modal_analysis.py [--sizes 100 250 500 1000]
"""

import argparse
import time

import control
import numpy as np
import scipy.linalg

from workbench import GyroscopicSystem, modal_analysis


def random_gyroscopic(n, seed):
    """Seeded random system: Wishart-like m, k (plus I), skew g ~ ||m||."""
    rng = np.random.default_rng(seed)
    a, b, c = (rng.standard_normal((n, n)) for _ in range(3))
    m = a @ a.T / n + np.eye(n)
    k = b @ b.T / n + np.eye(n)
    g = (c - c.T) / np.sqrt(n)
    return m, g, k


def best_time(function, repeats):
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        best = min(best, time.perf_counter() - start)
    return best


def measure(n, repeats, slow_repeats):
    m, g, k = random_gyroscopic(n, seed=n)
    rng = np.random.default_rng(n + 1)
    x = rng.standard_normal((2 * n, 2 * n))
    symmetric = x + x.T
    system = GyroscopicSystem(m, g, k)
    big_m, big_g = system.M, system.G
    state_matrix = system.state_matrices()[0]
    plant = system.to_statespace()

    def textbook():
        k_star = big_g.T @ scipy.linalg.solve(big_m, big_g, assume_a="pos")
        return scipy.linalg.eigh(0.5 * (k_star + k_star.T), big_m)

    fast = {
        "workbench": lambda: modal_analysis(GyroscopicSystem(m, g, k)),
        "floor": lambda: np.linalg.eigh(symmetric),
        "textbook": textbook,
        "scipy eig": lambda: scipy.linalg.eig(state_matrix, right=True),
    }
    rounds = {name: [] for name in fast}
    for _ in range(repeats):
        for name, function in fast.items():
            rounds[name].append(best_time(function, 1))
    times = {name: min(values) for name, values in rounds.items()}
    # the same round's floor is the fairest baseline on a machine whose speed drifts
    times["paired ratio"] = float(
        np.median(np.array(rounds["workbench"]) / np.array(rounds["floor"]))
    )
    times["modal_form"] = best_time(lambda: control.modal_form(plant), slow_repeats)

    modes = modal_analysis(system)
    residuals = modes.residuals()
    eigenvalues = scipy.linalg.eigvals(state_matrix)
    reference = np.sort(np.abs(eigenvalues.imag))[::2]
    frequency_error = np.max(np.abs(modes.frequencies - reference) / reference)
    return times, residuals, frequency_error


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[100, 250, 500, 1000])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args(argv)
    header = (
        f"{'n':>5} {'workbench':>10} {'floor':>8} {'ratio':>6} {'paired':>7} {'textbook':>9} "
        f"{'ratio':>6} {'scipy eig':>10} {'ratio':>6} {'modal_form':>11} "
        f"{'speedup':>8} {'P^T M P - I':>12} {'P^T G P + A':>12} {'freq diff':>10}"
    )
    print(
        "times [s] best of repeats; ratio = time / floor; paired = median over rounds of "
        "workbench / floor of the same round; speedup = modal_form / workbench"
    )
    print(header)
    for n in args.sizes:
        slow_repeats = args.repeats if n <= 250 else 1
        times, residuals, frequency_error = measure(n, args.repeats, slow_repeats)
        floor = times["floor"]
        print(
            f"{n:>5} {times['workbench']:>10.3f} {floor:>8.3f} "
            f"{times['workbench'] / floor:>6.2f} {times['paired ratio']:>7.2f} "
            f"{times['textbook']:>9.3f} "
            f"{times['textbook'] / floor:>6.2f} {times['scipy eig']:>10.3f} "
            f"{times['scipy eig'] / floor:>6.2f} {times['modal_form']:>11.3f} "
            f"{times['modal_form'] / times['workbench']:>8.1f} "
            f"{residuals.orthonormality:>12.1e} {residuals.decoupling:>12.1e} "
            f"{frequency_error:>10.1e}",
            flush=True,
        )


if __name__ == "__main__":
    main()
