"""Placement scores per second, and the search against the exhaustive optimum.

Part 1 -- scores per second of sets of k = 4 among 100 candidates, for the
realization residual and the gramian criterion, in one run:

- ``workbench``: `PlacementProblem.scores` on a batch of seeded random sets
  (the modal basis, ``B_w`` of every candidate, the Gram matrices and each
  candidate's gramian computed once, their cost reported apart as
  ``setup``);
- ``direct``: each set from scratch with the same modal basis:
  ``B_w = P^T [B_q; 0]`` of the set, then ``numpy.linalg.lstsq`` and the
  residual, or ``scipy.linalg.solve_continuous_lyapunov`` and its smallest
  eigenvalue;

on n = 8 (the panel design's plant, 99 grid forces and a torque) and on
n = 200 (a seeded random gyroscopic plant, 100 random force columns),
with every mode designed and, at n = 200, also the lowest 20. The two
routes' scores are compared (largest relative difference).

Part 2 -- the search on a case with more than 10^5 combinations (the panel
design's 56 candidates, k = 4: 367,290 sets; gramian and realization):
greedy + swap against the best of 10^4 seeded random sets and the
exhaustive optimum, with sets tried and seconds.

Run:  python benchmarks/placement.py [--sets 2000] [--skip-search]
"""

import argparse
import math
import time

import numpy as np
import scipy.linalg

import workbench as wb
from workbench.analysis.placement import placement_problem, search_placement
from workbench.plant.locations import ForceAt, TorqueOn, influence_column

PANEL_DESIGN = "designs/dual_spin_panels.toml"


def panel_candidates(design):
    """99 forces on an 11 x 3 grid in y, z and both, and the x torque."""
    craft = design.plant
    locations = [
        ForceAt(tuple(point), direction)
        for point in craft.shapes.grid(11, 3)
        for direction in ("y", "z", "yz")
    ] + [TorqueOn("x")]
    columns = np.column_stack([influence_column(location, craft) for location in locations])
    return wb.Actuators([f"c{j}" for j in range(columns.shape[1])], columns)


def random_design(n, seed=0):
    """A seeded random gyroscopic plant (as a matrices design) and 100 columns."""
    rng = np.random.default_rng(seed)
    a, b, c = (rng.standard_normal((n, n)) for _ in range(3))
    m = a @ a.T / n + np.eye(n)
    k = b @ b.T / n + np.eye(n)
    g = (c - c.T) / np.sqrt(n)
    system = wb.GyroscopicSystem(m, g, k)
    design = wb.Design(name=f"random_{n}", description="", plant=system)
    candidates = wb.Actuators([f"c{j}" for j in range(100)], rng.standard_normal((n, 100)))
    return design, candidates


def direct_scores(problem, sets, criterion):
    """Each set from scratch: its modal influence, then lstsq or a Lyapunov solve."""
    modes, rows = problem.modes, 2 * problem.designed_modes
    gain = problem.gain
    closed = (modes.A + problem.law.gain(modes.n))[:rows, :rows]
    values = []
    for chosen in sets:
        columns = problem.candidates.influence[:, chosen]
        modal = modes.P.T @ np.vstack([columns, np.zeros_like(columns)])
        if criterion == "realization":
            forces = np.linalg.lstsq(modal[:rows], gain, rcond=None)[0]
            realized = modal @ forces
            realized[:rows] -= gain
            values.append(np.linalg.norm(realized) / np.linalg.norm(gain))
        else:
            gramian = scipy.linalg.solve_continuous_lyapunov(closed, -modal[:rows] @ modal[:rows].T)
            values.append(np.linalg.eigvalsh(gramian)[0])
    return np.array(values)


def rate(function, count, repeats=3):
    best = math.inf
    for _ in range(repeats):
        start = time.perf_counter()
        result = function()
        best = min(best, time.perf_counter() - start)
    return count / best, result


def scores_table(set_count):
    cases = []
    panel = wb.load_design(PANEL_DESIGN)
    cases.append(("n = 8 (panels)", panel, panel_candidates(panel), None))
    design, candidates = random_design(200)
    cases.append(("n = 200, all modes", design, candidates, None))
    cases.append(("n = 200, lowest 20", design, candidates, 20))
    print(f"Scores per second, sets of 4 among 100 candidates ({set_count} seeded random sets)\n")
    header = (
        f"{'case':<20} {'criterion':<12} {'setup [s]':>9} {'workbench /s':>13} "
        f"{'direct /s':>10} {'ratio':>7} {'max rel. diff':>13}"
    )
    print(header)
    print("-" * len(header))
    for label, design, candidates, designed in cases:
        modes = design.modes()
        rng = np.random.default_rng(1)
        sets = np.array([rng.choice(candidates.p, 4, replace=False) for _ in range(set_count)])
        for criterion in ("realization", "gramian"):
            start = time.perf_counter()
            problem = placement_problem(design, candidates, designed, modes=modes)
            problem.scores(sets[:1], criterion)  # the per-design parts, computed once
            setup = time.perf_counter() - start
            fast_rate, fast = rate(lambda: problem.scores(sets, criterion), len(sets))  # noqa: B023
            few = sets[: max(20, set_count // 20)]
            direct_rate, direct = rate(
                lambda: direct_scores(problem, few, criterion),  # noqa: B023
                len(few),
                repeats=1,
            )
            scale = np.abs(direct).max()
            difference = np.abs(fast[: len(few)] - direct).max() / scale
            print(
                f"{label:<20} {criterion:<12} {setup:>9.3f} {fast_rate:>13.4g} "
                f"{direct_rate:>10.4g} {fast_rate / direct_rate:>7.0f} {difference:>13.1e}"
            )


def search_table():
    design = wb.load_design(PANEL_DESIGN)
    problem = placement_problem(design)
    k = 4
    total = math.comb(problem.candidates.p, k)
    print(
        f"\nThe search: {problem.candidates.p} candidates of the panel design, "
        f"k = {k} ({total} sets)\n"
    )
    header = f"{'criterion':<12} {'route':<22} {'best':>11} {'sets':>8} {'seconds':>8}  set"
    print(header)
    print("-" * len(header))
    for criterion in ("gramian", "realization"):
        greedy = search_placement(problem, k, criterion, method="greedy+swap")
        rng = np.random.default_rng(0)
        sample = np.array(
            [rng.choice(problem.candidates.p, k, replace=False) for _ in range(10_000)]
        )
        start = time.perf_counter()
        values = problem.scores(sample, criterion)
        values = np.where(problem.reaches_all(sample), values, np.nan)
        index = int(np.nanargmax(values) if criterion == "gramian" else np.nanargmin(values))
        sample_seconds = time.perf_counter() - start
        exhaustive = search_placement(problem, k, criterion, method="exhaustive")
        rows = [
            ("greedy + swap", greedy.score, greedy.tried, greedy.seconds, greedy.actuators),
            (
                "best of 10^4 random",
                values[index],
                len(sample),
                sample_seconds,
                tuple(problem.names[i] for i in sample[index]),
            ),
            (
                "exhaustive",
                exhaustive.score,
                exhaustive.tried,
                exhaustive.seconds,
                exhaustive.actuators,
            ),
        ]
        for route, score, tried, seconds, names in rows:
            print(
                f"{criterion:<12} {route:<22} {score:>11.6g} {tried:>8} {seconds:>8.2f}  "
                f"{', '.join(names)}"
            )


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sets", type=int, default=2000)
    parser.add_argument("--skip-search", action="store_true")
    args = parser.parse_args()
    scores_table(args.sets)
    if not args.skip_search:
        search_table()


if __name__ == "__main__":
    main()
