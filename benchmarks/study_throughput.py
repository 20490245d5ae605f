"""Cases per second of the Monte Carlo study, four ways, side by side in one run.

The study is designs/studies/dual_spin_monte_carlo.toml (the paper's seven
designs, designed once on the nominal spacecraft, each run on a spacecraft
whose inertias and spin rate are drawn within 10 %), its first ``--cases``
cases:

- ``plain loop``: what a user would write without the study machinery, over
  the public API: `compare` once on the nominal design, then per case the
  perturbed spacecraft (``DualSpinSpacecraft.replace``), every design's
  closed-loop poles on it and its run (``respond(..., plant=...)``);
- ``study, in process``: `Study.run(workers=0)` (store writes included);
- ``study, 1 worker`` and ``study, 2 workers``: `Study.run(client)` on a
  local `dask.distributed` cluster of single-threaded worker processes
  started beforehand (its start-up, printed apart, not in the rate).

Each study run writes a fresh store. Two overheads are printed: the worker
time not spent computing cases (workers x seconds minus the cases' own
seconds, recorded in the store) per case, which holds what a run pays once
(each worker's first import, the wait for the last case); and the per-case
overhead itself, the gaps between one worker's consecutive cases in the
trace (``WORKBENCH_STUDY_TRACE``). The two
routes' metrics for the same cases are compared (largest relative
difference of the settling times).

Run:  python benchmarks/study_throughput.py [--cases 32]
"""

import argparse
import logging
import os
import tempfile
import time
from pathlib import Path

import numpy as np

import workbench as wb

STUDY = Path(__file__).resolve().parents[1] / "designs" / "studies" / "dual_spin_monte_carlo.toml"


def plain_loop(study, cases):
    """The Monte Carlo by hand: every design on every perturbed spacecraft."""
    from workbench.analysis.comparison import settings

    design = wb.load_design(study.spec.design_path)
    comparison = wb.compare(design)
    spec = settings(design, design.modes())
    x0 = np.asarray(design.simulation.initial_state, dtype=float)
    timepts = design.simulation.timepts()
    nominal = design.plant
    settling = {}
    for key, case in cases:
        inertia = np.array(nominal.inertia) * [case[f"plant.inertia[{i}]"] for i in range(3)]
        true = nominal.replace(
            inertia=tuple(inertia),
            rotor_transverse_inertia=nominal.rotor_transverse_inertia
            * case["plant.rotor_transverse_inertia"],
            rotor_axial_inertia=nominal.rotor_axial_inertia * case["plant.rotor_axial_inertia"],
            spin_rate=nominal.spin_rate * case["plant.spin_rate"],
        ).system()
        for name, item in comparison.designs.items():
            stable = True
            if item.is_linear:
                poles = np.linalg.eigvals(item.closed_loop_matrix_on(true))
                stable = poles.real.max() < 0
            if stable:
                run = item.respond(x0, timepts, spec.sample_time, spec.band, plant=true)
                settling[(key, name)] = run.settling_time
    return settling


def gaps(trace):
    """From a trace file: the gaps between consecutive cases of each worker [s]."""
    events = {}
    for line in Path(trace).read_text().splitlines():
        event, _, pid, moment = line.split()
        events.setdefault(pid, []).append((float(moment), event))
    found = []
    for items in events.values():
        items.sort()
        ends = [t for t, event in items if event == "end"]
        starts = [t for t, event in items if event == "start"]
        found.extend(start - end for end, start in zip(ends, starts[1:], strict=False))
    return np.array(found)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=32)
    args = parser.parse_args()
    from distributed import Client, LocalCluster

    study = wb.Study.from_file(STUDY)
    cases = study.cases()[: args.cases]
    rows = []
    started = time.perf_counter()
    reference = plain_loop(study, cases)
    plain = time.perf_counter() - started
    rows.append(("plain loop (1 process)", 1, plain, plain))
    with tempfile.TemporaryDirectory() as folder:

        def fresh(name):
            item = wb.Study.from_file(STUDY, store=Path(folder, f"{name}.sqlite"))
            return item.head(args.cases)

        item = fresh("serial")
        started = time.perf_counter()
        item.run(workers=0)
        results = item.results()
        rows.append(("study, in process", 1, time.perf_counter() - started, results.seconds.sum()))
        startups, between = {}, {}
        for workers in (1, 2):
            trace = Path(folder, f"trace{workers}")
            os.environ["WORKBENCH_STUDY_TRACE"] = str(trace)  # the workers inherit it
            started = time.perf_counter()
            with (
                LocalCluster(
                    n_workers=workers,
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=":0",
                    silence_logs=logging.ERROR,
                ) as cluster,
                Client(cluster) as client,
            ):
                startups[workers] = time.perf_counter() - started
                item = fresh(f"workers{workers}")
                started = time.perf_counter()
                item.run(client)
                seconds = time.perf_counter() - started
                compute = item.results().seconds.sum()
            del os.environ["WORKBENCH_STUDY_TRACE"]
            between[workers] = gaps(trace)
            rows.append(
                (f"study, {workers} worker{'s' * (workers > 1)}", workers, seconds, compute)
            )
    worst = 0.0
    for (key, name), value in reference.items():
        stored = results.at[key, f"metric.{name}.settling_time"]
        if np.isfinite(value) and stored is not None and np.isfinite(stored):
            worst = max(worst, abs(stored - value) / abs(value))
    count = len(cases)
    print(f"Monte Carlo study, first {count} cases (7 designs each), this machine:")
    print(
        f"{'route':<26} {'workers':>7} {'seconds':>9} {'cases/s':>9} {'case compute':>13} "
        f"{'overhead/case':>14}"
    )
    for label, workers, seconds, compute in rows:
        overhead = (workers * seconds - compute) / count  # worker time not spent in cases
        print(
            f"{label:<26} {workers:>7} {seconds:>9.2f} {count / seconds:>9.3f} "
            f"{compute:>11.2f} s {1000 * overhead:>11.1f} ms"
        )
    for workers, found in between.items():
        print(
            f"{workers} worker{'s' * (workers > 1)}: gap between a worker's consecutive cases "
            f"(the per-case overhead; aim < 5 ms): median {1000 * np.median(found):.2f} ms, "
            f"95 % {1000 * np.quantile(found, 0.95):.2f} ms, over {found.size} gaps"
        )
    print(
        "(overhead/case above also holds what is paid once per run: each worker's first import "
        "and the last case's wait)"
    )
    one = next(row[2] for row in rows if row[1] == 1 and "worker" in row[0])
    two = next(row[2] for row in rows if row[1] == 2)
    print(f"2 workers against 1: {one / two:.2f}x (aim: >= 1.7x on 2 cores)")
    print(
        f"cluster start-up (not in the rates): 1 worker {startups[1]:.1f} s, "
        f"2 workers {startups[2]:.1f} s"
    )
    print(f"largest relative difference of the settling times, study vs plain loop: {worst:.1e}")


if __name__ == "__main__":
    main()
