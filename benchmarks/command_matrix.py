"""Wall time of every command on every design, beside an earlier commit's.

Runs ``python -m workbench <command> <design> ...`` as a user would (start-up
included) for the designs of tests/test_matrix.py and prints a Markdown table,
design x command, in seconds, each cell ``new (old)``: this checkout, and the
commit ``--baseline`` (default 578ca9d, before issue 30) exported beside it
(benchmarks/baseline.py; both compiled, as an install would). A cell is
"n/a" where the design lacks what the command needs (the command then ends
in one line, exit 2).

First the targets of issue 30, best of ``--repeat`` runs of each route:
``workbench --help``, ``modes`` on the oscillator, ``compare`` and
``report`` on the paper's design.

    python benchmarks/command_matrix.py [--baseline REF] [--repeat 3] [--targets-only]
"""

import argparse
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

from baseline import BASELINE, environment, export

ROOT = Path(__file__).resolve().parents[1]
DESIGNS = [
    "dual_spin_1979",
    "dual_spin_actuators",
    "dual_spin_panels",
    "rotor",
    "spinning_chain",
    "shear_building",
    "oscillator",
]


def _seconds(argv, cwd, env=None):
    start = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-m", "workbench", *argv],
        capture_output=True,
        text=True,
        cwd=cwd,
        check=False,
        env=env,
    )
    elapsed = time.perf_counter() - start
    if done.returncode == 2:
        return "n/a"
    if done.returncode != 0:
        return f"exit {done.returncode}"
    return elapsed


def _commands(design, data, out):
    laws = list(data.get("laws", {}))
    relay = next(
        (name for name, law in data.get("laws", {}).items() if law["kind"] == "relay"), None
    )
    yield "modes", ["modes", design]
    yield "calibrate", ["calibrate", design]
    yield "observe", ["observe", design]
    for law in laws:
        yield f"simulate {law} --out", ["simulate", design, "--law", law, "--out", out / law]
    if relay is not None:
        yield "simulate relay --observer", ["simulate", design, "--law", relay, "--observer"]
    yield "compare", ["compare", design]
    yield "place", ["place", design]
    yield "report", ["report", design, "--out", out / "report"]


#: Issue 30's targets: (label, argv, target seconds).
TARGETS = [
    ("workbench --help", ["--help"], 0.1),
    ("modes oscillator", ["modes", str(ROOT / "designs" / "oscillator.toml")], 1.0),
    ("compare dual_spin_1979", ["compare", str(ROOT / "designs" / "dual_spin_1979.toml")], 2.0),
    (
        "report dual_spin_1979",
        ["report", str(ROOT / "designs" / "dual_spin_1979.toml"), "--out", "{out}", "--force"],
        6.0,
    ),
]


def _best(argv, folder, env, repeat):
    times = []
    for _ in range(repeat):
        seconds = _seconds(argv, folder, env)
        if not isinstance(seconds, float):
            return seconds
        times.append(seconds)
    return min(times)


def targets(old_env, folder, repeat):
    """The targets' table: best of `repeat` for each route, new and old alternating."""
    print("| command | new [s] | old [s] | target [s] | met |\n|---|---|---|---|---|")
    for label, argv, target in TARGETS:
        argv = [a.format(out=Path(folder, "targets")) for a in argv]
        new = _best(argv, folder, None, repeat)
        old = _best(argv, folder, old_env, repeat)
        met = "yes" if isinstance(new, float) and new <= target else "no"
        print(f"| {label} | {new:.2f} | {old:.2f} | {target:.1f} | {met} |", flush=True)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", default=BASELINE)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--targets-only", action="store_true")
    args = parser.parse_args()
    rows, columns = {}, []
    with tempfile.TemporaryDirectory() as folder:
        old_env = environment(export(args.baseline, folder))
        print(f"new: this checkout; old: {args.baseline}\n")
        targets(old_env, folder, args.repeat)
        if args.targets_only:
            return
        for name in DESIGNS:
            path = ROOT / "designs" / f"{name}.toml"
            data = tomllib.loads(path.read_text(encoding="utf-8"))
            row = {}
            for route, env in (("new", None), ("old", old_env)):
                out = Path(folder) / route / name
                for label, argv in _commands(str(path), data, out):
                    key = (
                        "simulate (each law) --out"
                        if label.startswith("simulate") and "--observer" not in label
                        else label
                    )
                    seconds = _seconds([str(a) for a in argv], folder, env)
                    cell = seconds if isinstance(seconds, str) else f"{seconds:.1f}"
                    entry = row.setdefault(key, {"new": [], "old": []})
                    entry[route].append(cell)
                    if key not in columns:
                        columns.append(key)
            rows[name] = {
                key: " / ".join(cells["new"]) + " (" + " / ".join(cells["old"]) + ")"
                for key, cells in row.items()
            }
            print(f"{name}: {rows[name]}", file=sys.stderr, flush=True)
    print("\n| design | " + " | ".join(columns) + " |")
    print("|---" * (len(columns) + 1) + "|")
    for name, row in rows.items():
        print(f"| {name} | " + " | ".join(row.get(column, "n/a") for column in columns) + " |")


if __name__ == "__main__":
    main()
