"""Modal analysis cost against the LAPACK floor and the alternatives.

For seeded gyroscopic systems of order n (state dimension 2n), times in
one run:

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
difference to ``scipy.linalg.eig`` of the state matrix (``freq diff``)
and, for the lowest tenth of the frequencies, to ``1 / |lambda|`` of the
eigenvalues of the inverse state matrix ``-G^-1 M`` (``low diff``), which
``eig`` resolves relative to the low frequencies themselves. Each time is
the best of a few repeats taken in interleaved rounds (``textbook`` and
``scipy eig`` in the first two only), so that a slow spell of the machine
touches all columns alike; ``paired`` is the median
over the rounds of the workbench's time over the floor's in the same
round, with its quartiles over the rounds (how far one round's ratio
can be trusted on this machine); the order of the two calls alternates
from round to round. Each timed call starts after a pause (``--pause``, 0.2 s): numpy
and scipy link two OpenBLAS libraries whose threads keep spinning for a
while after a call, so that a call made right after one of the other
library's competes with them for the cores (on this 2-core machine a
product of milliseconds then takes tens of them).

The cases (``--cases``, each at its default sizes unless ``--sizes``):

- ``weak``: Wishart-like m, k (plus I) and a dense skew g of comparable
  size (n = 1000, 600);
- ``g10``, ``g1000``: the same m, k with g scaled to ten and a thousand
  times the larger of ``||m||_2, ||k||_2`` (slow precession modes far
  below the nutation modes; n = 600, 1000);
- ``cluster``: n/2 identical undamped oscillators (``m = 1``, ``g = 0``,
  ``k = 1``) and a ``weak`` plant of order n/2, coupled by a random
  orthogonal congruence: the frequency 1 rad/s is n/2-fold (250-fold at
  the default n = 500), inside the plant's spectrum;
- ``rotors``: n/2 identical isotropic spinning rotors, coupled likewise:
  each of the two rotor frequencies is n/2-fold (not in the default run).

Then the damped cases (``--damped-sizes``, n = 500 by default; none with
an empty list): the seeded damped, circulatory plants of
``benchmarks/general_modes.py``, the general route (eigenvalues, right and
left modal matrices, the real block form) against one
``scipy.linalg.eig`` of the 2n state matrix (right vectors only), in
interleaved rounds, with the decoupling and biorthogonality residuals.

On a virtual machine whose host takes the cores away for a while (steal
time: on this one, once, about a quarter of the busy time), wall-clock ratios
move by 0.2-0.3 from run to run. ``--cpu-time`` times the process's CPU
time instead, which leaves the stolen time out; it is refused unless
``OPENBLAS_NUM_THREADS=1`` is set for the run (with two BLAS threads the
CPU time would count their spinning), so it measures the arithmetic of one
core, not the two-core wall time the targets are set in.

Run:  python benchmarks/modal_analysis.py [--cases weak g10 g1000 cluster rotors]
      [--sizes 600 1000] [--repeats 5] [--pause 0.2] [--no-alternatives]
      [--damped-sizes 500]
      OPENBLAS_NUM_THREADS=1 python benchmarks/modal_analysis.py --cpu-time ...
"""

import argparse
import os
import time

import control
import numpy as np
import scipy.linalg
from general_modes import plant as damped_plant

from workbench import GyroscopicSystem, modal_analysis

#: Default sizes of each case.
CASES = {
    "weak": (1000, 600),
    "g10": (600, 1000),
    "g1000": (600, 1000),
    "cluster": (500,),
    "rotors": (500,),
}

#: Cases of the default run.
DEFAULT_CASES = ("weak", "g10", "g1000", "cluster")

#: Rounds (of the repeats) that also time ``textbook`` and ``scipy eig``.
ALTERNATIVE_ROUNDS = 2

#: ``||g||_2 / max(||m||_2, ||k||_2)`` of the strongly gyroscopic cases.
GYROSCOPIC_RATIO = {"g10": 10.0, "g1000": 1000.0}


def random_gyroscopic(n, seed, ratio=None):
    """Seeded random system: Wishart-like m, k (plus I), skew g ~ ||m||.

    With `ratio`, g is scaled to ``ratio * max(||m||_2, ||k||_2)``.
    """
    rng = np.random.default_rng(seed)
    a, b, c = (rng.standard_normal((n, n)) for _ in range(3))
    m = a @ a.T / n + np.eye(n)
    k = b @ b.T / n + np.eye(n)
    g = (c - c.T) / np.sqrt(n)
    if ratio is not None:
        largest = max(np.linalg.eigvalsh(m)[-1], np.linalg.eigvalsh(k)[-1])
        g *= ratio * largest / np.sqrt(np.linalg.eigvalsh(g @ g.T)[-1])
    return m, g, k


def congruence(blocks, seed):
    """``(Q^T m Q, Q^T g Q, Q^T k Q)`` of the block-diagonal ``blocks``, Q random orthogonal.

    Made exactly (skew-)symmetric, like the random cases, so that the time
    is that of the modal analysis, not of the symmetrization of the input.
    """
    m, g, k = (scipy.linalg.block_diag(*parts) for parts in zip(*blocks, strict=True))
    q, _ = np.linalg.qr(np.random.default_rng(seed).standard_normal(m.shape))
    m, g, k = (q.T @ a @ q for a in (m, g, k))
    return 0.5 * (m + m.T), 0.5 * (g - g.T), 0.5 * (k + k.T)


def repeated_frequency(n, seed):
    """n/2 identical oscillators (w = 1, n/2-fold) coupled with a random plant."""
    count = n // 2
    oscillators = (np.eye(count), np.zeros((count, count)), np.eye(count))
    return congruence([random_gyroscopic(n - count, seed), oscillators], seed)


def repeated_rotors(n, seed, inertia=2.0, momentum=1.0, stiffness=3.0):
    """n/2 identical isotropic rotors: each rotor frequency n/2-fold."""
    rotor = (
        inertia * np.eye(2),
        np.array([[0.0, momentum], [-momentum, 0.0]]),
        stiffness * np.eye(2),
    )
    return congruence([rotor] * (n // 2), seed)


def case_system(case, n):
    if case == "cluster":
        return repeated_frequency(n, seed=n)
    if case == "rotors":
        return repeated_rotors(n, seed=n)
    return random_gyroscopic(n, seed=n, ratio=GYROSCOPIC_RATIO.get(case))


def best_time(function, repeats, pause=0.0, clock=time.perf_counter):
    best = np.inf
    for _ in range(repeats):
        time.sleep(pause)  # let the other BLAS library's threads go idle
        start = clock()
        function()
        best = min(best, clock() - start)
    return best


def reference_differences(system, frequencies):
    """Largest relative differences to ``eig`` of the state matrix and, for
    the lowest tenth, to the inverse state matrix."""
    n = system.n
    state_matrix = system.state_matrices()[0]
    reference = np.sort(np.abs(scipy.linalg.eigvals(state_matrix).imag))[::2]
    inverse_state = -scipy.linalg.solve(system.G, system.M)
    low = np.sort(1.0 / np.abs(scipy.linalg.eigvals(inverse_state).imag))[::2]
    count = max(1, n // 10)
    return (
        float(np.max(np.abs(frequencies - reference) / reference)),
        float(np.max(np.abs(frequencies[:count] - low[:count]) / low[:count])),
    )


def measure(case, n, repeats, alternatives, pause, clock=time.perf_counter):
    m, g, k = case_system(case, n)
    rng = np.random.default_rng(n + 1)
    x = rng.standard_normal((2 * n, 2 * n))
    symmetric = x + x.T
    system = GyroscopicSystem(m, g, k)
    big_m, big_g = system.M, system.G
    state_matrix = system.state_matrices()[0]

    def textbook():
        k_star = big_g.T @ scipy.linalg.solve(big_m, big_g, assume_a="pos")
        return scipy.linalg.eigh(0.5 * (k_star + k_star.T), big_m)

    fast = {
        "workbench": lambda: modal_analysis(GyroscopicSystem(m, g, k)),
        "floor": lambda: np.linalg.eigh(symmetric),
    }
    if alternatives:
        fast["textbook"] = textbook
        fast["scipy eig"] = lambda: scipy.linalg.eig(state_matrix, right=True)
    rounds = {name: [] for name in fast}
    for index in range(repeats):
        names = list(fast) if index % 2 == 0 else list(fast)[::-1]  # neither always first
        for name in names:
            if name in ("workbench", "floor") or index < ALTERNATIVE_ROUNDS:
                rounds[name].append(best_time(fast[name], 1, pause, clock))
    times = {name: min(values) for name, values in rounds.items()}
    # the same round's floor is the fairest baseline on a machine whose speed drifts
    paired = np.array(rounds["workbench"]) / np.array(rounds["floor"])
    times["paired ratio"] = float(np.median(paired))
    times["paired quartiles"] = tuple(float(q) for q in np.percentile(paired, [25, 75]))
    if alternatives:
        plant = system.to_statespace()
        slow_repeats = repeats if n <= 250 else 1
        times["modal_form"] = best_time(
            lambda: control.modal_form(plant), slow_repeats, pause, clock
        )

    modes = modal_analysis(system)
    residuals = modes.residuals()
    differences = reference_differences(system, modes.frequencies)
    return times, residuals, differences, modes.frequencies


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--cases", nargs="+", choices=list(CASES), default=list(DEFAULT_CASES), metavar="CASE"
    )
    parser.add_argument(
        "--sizes", type=int, nargs="+", help="sizes n for every case (default: per case)"
    )
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument(
        "--pause", type=float, default=0.2, help="seconds of rest before each timed call"
    )
    parser.add_argument(
        "--no-alternatives",
        dest="alternatives",
        action="store_false",
        help="time only the workbench and the floor",
    )
    parser.add_argument(
        "--cpu-time",
        action="store_true",
        help="time process CPU time (needs OPENBLAS_NUM_THREADS=1; leaves out stolen time)",
    )
    parser.add_argument(
        "--damped-sizes",
        type=int,
        nargs="*",
        default=[500],
        help="sizes n of the damped, circulatory cases (the general route against eig)",
    )
    args = parser.parse_args(argv)
    threads = os.environ.get("OPENBLAS_NUM_THREADS")
    if args.cpu_time and threads != "1":
        parser.error(
            "--cpu-time needs OPENBLAS_NUM_THREADS=1 in the environment (with more BLAS threads "
            f"the CPU time counts their spinning); got OPENBLAS_NUM_THREADS={threads!r}"
        )
    clock = time.process_time if args.cpu_time else time.perf_counter
    columns = [
        ("case", 8),
        ("n", 5),
        ("w range", 17),
        ("workbench", 10),
        ("floor", 8),
        ("ratio", 6),
        ("paired", 7),
        ("quartiles", 10),
    ]
    if args.alternatives:
        columns += [
            ("textbook", 9),
            ("ratio", 6),
            ("scipy eig", 10),
            ("ratio", 6),
            ("modal_form", 11),
            ("speedup", 8),
        ]
    columns += [("P^T M P - I", 12), ("P^T G P + A", 12), ("freq diff", 10), ("low diff", 9)]
    print(
        ("CPU times, one BLAS thread" if args.cpu_time else "wall-clock times")
        + " [s] best of repeats; ratio = time / floor; paired = median over rounds of "
        "workbench / floor of the same round (quartiles: its spread over the rounds); "
        "speedup = modal_form / workbench"
    )
    print(" ".join(f"{name:>{width}}" for name, width in columns))
    for case in args.cases:
        for n in args.sizes or CASES[case]:
            times, residuals, differences, frequencies = measure(
                case, n, args.repeats, args.alternatives, args.pause, clock
            )
            floor = times["floor"]
            values = [
                case,
                n,
                f"{frequencies[0]:.1e}-{frequencies[-1]:.1e}",
                f"{times['workbench']:.3f}",
                f"{floor:.3f}",
                f"{times['workbench'] / floor:.2f}",
                f"{times['paired ratio']:.2f}",
                "{:.2f}-{:.2f}".format(*times["paired quartiles"]),
            ]
            if args.alternatives:
                values += [
                    f"{times['textbook']:.3f}",
                    f"{times['textbook'] / floor:.2f}",
                    f"{times['scipy eig']:.3f}",
                    f"{times['scipy eig'] / floor:.2f}",
                    f"{times['modal_form']:.3f}",
                    f"{times['modal_form'] / times['workbench']:.1f}",
                ]
            values += [
                f"{residuals.orthonormality:.1e}",
                f"{residuals.decoupling:.1e}",
                f"{differences[0]:.1e}",
                f"{differences[1]:.1e}",
            ]
            print(
                " ".join(
                    f"{value:>{width}}" for value, (_, width) in zip(values, columns, strict=True)
                ),
                flush=True,
            )
    if args.damped_sizes:
        print_damped(args.damped_sizes, args.repeats, args.pause, clock)


def print_damped(sizes, repeats, pause, clock):
    """The general route on damped, circulatory plants against one ``eig``."""
    print()
    print(
        "damped, circulatory plants: the general route (values, right and left vectors, the "
        "real block form) against scipy.linalg.eig of the 2n state matrix (right vectors); "
        "paired = median over rounds of workbench / eig of the same round"
    )
    columns = [("n", 5), ("workbench", 10), ("eig", 8), ("ratio", 6), ("paired", 7)]
    columns += [("W^T A V - J", 12), ("W^T V - I", 10)]
    print(" ".join(f"{name:>{width}}" for name, width in columns))
    for n in sizes:
        system = damped_plant(n)
        a = system.state_matrices("Q")[0]
        calls = {
            "workbench": lambda system=system: modal_analysis(system),
            "eig": lambda a=a: scipy.linalg.eig(a),
        }
        rounds = {name: [] for name in calls}
        for index in range(repeats):
            order = list(calls) if index % 2 == 0 else list(calls)[::-1]
            for name in order:
                rounds[name].append(best_time(calls[name], 1, pause, clock))
        ours, floor = min(rounds["workbench"]), min(rounds["eig"])
        paired = float(np.median(np.array(rounds["workbench"]) / np.array(rounds["eig"])))
        residuals = modal_analysis(system).residuals()
        values = [n, f"{ours:.3f}", f"{floor:.3f}", f"{ours / floor:.2f}", f"{paired:.2f}"]
        values += [f"{residuals.decoupling:.1e}", f"{residuals.orthonormality:.1e}"]
        print(
            " ".join(
                f"{value:>{width}}" for value, (_, width) in zip(values, columns, strict=True)
            ),
            flush=True,
        )


if __name__ == "__main__":
    main()
