"""Cases per second of the Monte Carlo study: today's code beside an earlier commit's, one run.

The study is designs/studies/dual_spin_monte_carlo.toml (the paper's seven
designs, designed once on the nominal spacecraft, each run on a spacecraft
whose inertias and spin rate are drawn within 10 %), its first ``--cases``
cases, computed three ways by each route:

- ``in process``: `Study.run(workers=0)` (store writes included);
- ``1 worker`` and ``2 workers``: `Study.run(client)` on a local
  `dask.distributed` cluster of single-threaded worker processes started
  beforehand as the route's own `Study.run` would start it
  (`workbench.studies.study.local_cluster` where the route has one, Dask's
  defaults before), its start-up printed apart, not in the rate.

The routes are this checkout (``new``) and the commit ``--baseline``
(``old``, default 578ca9d: the per-sample loops), exported with
``git archive`` into a temporary folder; each runs in its own Python process
with ``PYTHONPATH`` on its tree (the Dask workers inherit it), the same
environment otherwise. Printed: the side-by-side table, each route's
per-case overhead (the gaps between a worker's consecutive cases, from
``WORKBENCH_STUDY_TRACE``), and the largest relative difference of any
metric of any case between the two routes' stores.

``--full`` also runs the whole shipped study (1,000 cases) with today's
code as a user would, ``workbench study ... --workers 2 --report DIR``,
end to end: start-up, the cluster, the store written, the report built.

Run:  python benchmarks/study_throughput.py [--cases 32] [--baseline REF] [--full]
"""

import argparse
import json
import logging
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from baseline import BASELINE, environment, export

ROOT = Path(__file__).resolve().parents[1]
STUDY = ROOT / "designs" / "studies" / "dual_spin_monte_carlo.toml"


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
    return sorted(found)


def measure(cases, folder):
    """One route's three runs (in this process's code); a JSON record."""
    from distributed import Client, LocalCluster

    import workbench as wb

    try:  # the cluster the route's own Study.run would start
        from workbench.studies.study import local_cluster as make_cluster
    except ImportError:  # before it had one of its own: Dask's defaults

        def make_cluster(workers):
            return LocalCluster(
                n_workers=workers,
                threads_per_worker=1,
                processes=True,
                dashboard_address=":0",
                silence_logs=logging.ERROR,
            )

    def fresh(name):
        return wb.Study.from_file(STUDY, store=Path(folder, f"{name}.sqlite")).head(cases)

    record = {"rows": [], "gaps": {}, "startup": {}}
    item = fresh("serial")
    started = time.perf_counter()
    item.run(workers=0)
    record["rows"].append(["in process", 0, time.perf_counter() - started])
    for workers in (1, 2):
        trace = Path(folder, f"trace{workers}")
        os.environ["WORKBENCH_STUDY_TRACE"] = str(trace)  # the workers inherit it
        started = time.perf_counter()
        with make_cluster(workers) as cluster, Client(cluster) as client:
            record["startup"][workers] = time.perf_counter() - started
            item = fresh(f"workers{workers}")
            started = time.perf_counter()
            item.run(client)
            record["rows"].append(
                [f"{workers} worker{'s' * (workers > 1)}", workers, time.perf_counter() - started]
            )
        del os.environ["WORKBENCH_STUDY_TRACE"]
        record["gaps"][workers] = gaps(trace)
    return record


def run_route(tree, cases, folder):
    """`measure` in a fresh interpreter importing workbench from `tree`."""
    done = subprocess.run(
        [
            sys.executable,
            str(Path(__file__).resolve()),
            "--measure",
            str(folder),
            "--cases",
            str(cases),
        ],
        env=environment(tree),
        capture_output=True,
        text=True,
        check=False,
        cwd=folder,
    )
    if done.returncode != 0:
        raise SystemExit(f"the route in {tree} failed:\n{done.stderr[-3000:]}")
    return json.loads(done.stdout.splitlines()[-1])


def largest_difference(old_store, new_store, cases):
    """The largest relative difference of any metric of any case, and where."""
    import numpy as np

    import workbench as wb

    old = wb.Study.from_file(STUDY, store=old_store).head(cases).results()
    new = wb.Study.from_file(STUDY, store=new_store).head(cases).results()
    worst, where, compared = 0.0, None, 0
    for column in (c for c in old.columns if c.startswith("metric.")):
        for key in old.index:
            before, after = old.at[key, column], new.at[key, column]
            missing = [
                v is None or (isinstance(v, float) and math.isnan(v)) for v in (before, after)
            ]
            if any(missing):
                if missing[0] != missing[1]:
                    return math.inf, (column, key), compared
                continue
            compared += 1
            difference = abs(after - before) / max(abs(before), 1e-300)
            if difference > worst:
                worst, where = float(difference), (column, key[:8])
    del np
    return worst, where, compared


def full_study():
    """The shipped study, 1,000 cases, as `workbench study` runs it on 2 workers."""
    with tempfile.TemporaryDirectory() as folder:
        started = time.perf_counter()
        done = subprocess.run(
            [
                sys.executable,
                "-m",
                "workbench",
                "study",
                str(STUDY),
                "--workers",
                "2",
                "--store",
                str(Path(folder, "study.sqlite")),
                "--report",
                str(Path(folder, "report")),
            ],
            capture_output=True,
            text=True,
            check=False,
        )
        seconds = time.perf_counter() - started
        if done.returncode != 0:
            raise SystemExit(f"workbench study failed:\n{done.stderr[-3000:]}")
        return seconds, done.stdout.strip().splitlines()[-1:]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=32)
    parser.add_argument("--baseline", default=BASELINE, help="the old route's commit")
    parser.add_argument("--full", action="store_true", help="also the 1,000-case study")
    parser.add_argument("--measure", help=argparse.SUPPRESS)  # a route's own process
    args = parser.parse_args()
    if args.measure:
        print(json.dumps(measure(args.cases, args.measure)))
        return
    with tempfile.TemporaryDirectory() as folder:
        old_folder, new_folder = Path(folder, "old"), Path(folder, "new")
        old_folder.mkdir()
        new_folder.mkdir()
        tree = export(args.baseline, folder)
        old = run_route(tree, args.cases, old_folder)
        new = run_route(ROOT, args.cases, new_folder)
        worst, where, compared = largest_difference(
            old_folder / "serial.sqlite", new_folder / "serial.sqlite", args.cases
        )
    count = args.cases
    print(
        f"Monte Carlo study, first {count} cases (7 designs each), this machine "
        f"(old: {args.baseline}, new: this checkout):"
    )
    print(
        f"{'run':<12} {'old s':>8} {'new s':>8} {'old cases/s':>12} {'new cases/s':>12} "
        f"{'old ms/case':>12} {'new ms/case':>12} {'speed-up':>9}"
    )
    for (label, _, before), (_, _, after) in zip(old["rows"], new["rows"], strict=True):
        print(
            f"{label:<12} {before:>8.2f} {after:>8.2f} {count / before:>12.2f} "
            f"{count / after:>12.2f} {1000 * before / count:>12.1f} "
            f"{1000 * after / count:>12.1f} {before / after:>8.1f}x"
        )
    for name, record in (("old", old), ("new", new)):
        for workers, found in record["gaps"].items():
            middle = found[len(found) // 2] if found else math.nan
            print(
                f"{name}, {workers} worker{'s' * (int(workers) > 1)}: median gap between a "
                f"worker's cases (the per-case overhead; aim < 2 ms) {1000 * middle:.2f} ms "
                f"over {len(found)} gaps; cluster start-up {record['startup'][workers]:.1f} s"
            )
    print(
        f"largest relative difference of any metric, new vs old, over {compared} values: "
        f"{worst:.1e}" + (f" ({where[0]}, case {where[1]})" if where else "")
    )
    if args.full:
        seconds, last = full_study()
        print(
            f"the whole study (1,000 cases), `workbench study --workers 2 --report`, end to "
            f"end: {seconds:.1f} s (target 60 s); it printed: {' '.join(last)}"
        )


if __name__ == "__main__":
    main()
