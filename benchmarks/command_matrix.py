"""Wall time of every command on every design of the test matrix.

Runs ``python -m workbench <command> <design> ...`` as a user would (start-up
included) for the designs of tests/test_matrix.py and prints a Markdown table,
design x command, in seconds; a cell is "n/a" where the design lacks what the
command needs (the command then ends in one line, exit 2). Also the start-up
time of ``workbench --help``, best of five.

    python benchmarks/command_matrix.py
"""

import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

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


def _seconds(argv, cwd):
    start = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-m", "workbench", *argv],
        capture_output=True,
        text=True,
        cwd=cwd,
        check=False,
    )
    elapsed = time.perf_counter() - start
    if done.returncode == 2:
        return "n/a"
    if done.returncode != 0:
        return f"exit {done.returncode}"
    return f"{elapsed:.1f}"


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


def main():
    help_times = []
    for _ in range(5):
        start = time.perf_counter()
        subprocess.run(
            [sys.executable, "-m", "workbench", "--help"], capture_output=True, check=True
        )
        help_times.append(time.perf_counter() - start)
    print(f"workbench --help: {min(help_times):.3f} s (best of 5)\n")
    rows, columns = {}, []
    with tempfile.TemporaryDirectory() as folder:
        for name in DESIGNS:
            path = ROOT / "designs" / f"{name}.toml"
            data = tomllib.loads(path.read_text(encoding="utf-8"))
            out = Path(folder) / name
            row = {}
            for label, argv in _commands(str(path), data, out):
                key = (
                    "simulate (each law) --out"
                    if label.startswith("simulate") and "--observer" not in label
                    else label
                )
                seconds = _seconds([str(a) for a in argv], folder)
                row[key] = seconds if key not in row else f"{row[key]} / {seconds}"
                if key not in columns:
                    columns.append(key)
            rows[name] = row
            print(f"{name}: {row}", file=sys.stderr, flush=True)
    print("| design | " + " | ".join(columns) + " |")
    print("|---" * (len(columns) + 1) + "|")
    for name, row in rows.items():
        print(f"| {name} | " + " | ".join(row.get(column, "n/a") for column in columns) + " |")


if __name__ == "__main__":
    main()
