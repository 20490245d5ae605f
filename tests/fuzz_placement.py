"""Hostile placement searches and reductions (issue 29, points 5 and 6).

Placement: searches whose size is known before they start (the number of
sets they score: ``C(c, k)``, or greedy + swap's passes), which must be
refused before any work past ``[limits] placement_sets``. Late refusals: a
``[reduction]`` whose reduced plant would exceed the dense limit (or the
memory limit), known from the design file, which must be refused when the
file is read, before the Craig-Bampton work.

`cases()` lists them, each a `Case` whose `build` writes its design into a
folder; `bounded` cases are run as subprocesses under `fuzzing.run_bounded`
(they ran for minutes, or allocated gigabytes, before), the others in this
process. ``python tests/fuzz_placement.py [PYTHONPATH]`` runs every case
under `run_bounded` and prints its exit status, CPU time, peak memory and
the first and last lines of stderr (the before/after table of the issue:
``PYTHONPATH`` an older checkout).
"""

import json
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PANEL = ROOT / "designs" / "dual_spin_panels.toml"

#: The sparse plant of the reduction cases: a 35 x 30 spinning lattice.
LATTICE = (35, 30)  # n = 2100, above the dense limit (2000)


@dataclass(frozen=True)
class Case:
    """One hostile input and the one-line refusal it must get.

    Attributes
    ----------
    name : str
    build : callable
        ``build(folder) -> Path``: writes the design file (and what it
        reads) into `folder`.
    argv : tuple of str
        The command after ``workbench``; ``{design}`` and ``{out}`` filled in.
    key : str
        A regex the error line must match (the key or option it names).
    bounded : bool
        Run under `fuzzing.run_bounded` (it cost minutes or gigabytes before).
    """

    name: str
    build: Callable[[Path], Path]
    argv: tuple[str, ...] = ("place", "{design}")
    key: str = "placement_sets"
    bounded: bool = False


def panel(edits=(), append=""):
    """A builder of the panel design with `edits` (``(old, new)``) and `append`."""

    def build(folder):
        text = PANEL.read_text(encoding="utf-8")
        for old, new in edits:
            assert old in text, old
            text = text.replace(old, new)
        path = folder / "design.toml"
        path.write_text(text + append, encoding="utf-8")
        return path

    return build


#: 40 x 24 grid points in y and z and two torques: 1,922 candidates.
BIG_GRID = (("grid = [6, 3]", "grid = [40, 24]"), ('"y", "z", "yz"', '"y", "z"'))


def lattice_design(modes, retain=4, memory_mb=None, tables=""):
    """A builder of a ``files`` design on the sparse lattice with ``[reduction]``."""

    def build(folder):
        import scipy.sparse  # noqa: PLC0415

        from workbench.plant.synthetic import spinning_lattice  # noqa: PLC0415

        system = spinning_lattice(*LATTICE, spin_rate=1.0)
        for name in "mgk":
            scipy.sparse.save_npz(
                folder / f"{name}.npz", scipy.sparse.csr_array(getattr(system, name))
            )
        names = json.dumps([f"q{j}" for j in range(1, retain + 1)])
        limits = "" if memory_mb is None else f"\n[limits]\nmemory_mb = {memory_mb}\n"
        text = (
            'name = "lattice"\n[plant]\nmodel = "files"\nm = "m.npz"\ng = "g.npz"\nk = "k.npz"\n'
            f"\n[reduction]\nmodes = {modes}\nretain = {names}\n{limits}{tables}"
        )
        path = folder / "lattice.toml"
        path.write_text(text, encoding="utf-8")
        return path

    return build


def lattice_tables(modes, retain=4):
    """What the other commands read of the lattice design besides ``[reduction]``:
    a law, an actuator, a simulation from a full state, an observer of every
    reduced mode."""
    n = LATTICE[0] * LATTICE[1] * 2
    state = [0.0] * n + [1e-3 * ((j % 7) - 3) for j in range(n)]
    poles = [[-1.0, 1.0 + 0.1 * r] for r in range(retain + modes)]
    return f"""
[laws.damp]
kind = "modal_damping"
rates = 0.4

[actuators.F1]
influence = {{ q1 = 1.0 }}

[simulation]
initial_state = {json.dumps(state)}
duration = 1.0
time_step = 0.1

[observer]
sensors = ["q2"]
poles = {json.dumps(poles)}
"""


def cases():
    """The hostile placement searches and reductions.

    Returns
    -------
    list of Case
    """
    n = LATTICE[0] * LATTICE[1] * 2
    return [
        # point 5: searches
        Case(
            "count 64 of 1922 candidates",
            panel(BIG_GRID),
            ("place", "{design}", "--count", "64"),
            r"placement_sets.*method = \"greedy\"",
            bounded=True,
        ),
        Case(
            "count 64 of 1922, realization",
            panel(BIG_GRID),
            ("place", "{design}", "--count", "64", "--criterion", "realization"),
            "placement_sets",
            bounded=True,
        ),
        Case(
            "count 8 of 1922, max_real_part",
            panel(BIG_GRID),
            ("place", "{design}", "--count", "8", "--criterion", "max_real_part"),
            "placement_sets",
        ),
        Case(
            "curve to 56 of 56 candidates",
            panel(),
            ("place", "{design}", "--count", "56", "--curve"),
            r"placement_sets.*up to \d+ fits",
            bounded=True,
        ),
        Case(
            "method exhaustive, count 6: C(56, 6) sets",
            panel((("[placement]", '[placement]\nmethod = "exhaustive"'),)),
            ("place", "{design}", "--count", "6"),
            r"placement_sets.*greedy \+ swap \(about",
            bounded=True,
        ),
        Case(
            "a lowered limit",
            panel(append="\n[limits]\nplacement_sets = 1000\n"),
            ("place", "{design}", "--count", "4"),
            r"limit is 1,000 \(\[limits\] placement_sets",
        ),
        Case(
            "--count above the candidates",
            panel(BIG_GRID),
            ("place", "{design}", "--count", "1923"),
            r"--count must be in 1\.\.1922",
        ),
        Case("--count 0", panel(), ("place", "{design}", "--count", "0"), r"--count must be in"),
        Case("--count -3", panel(), ("place", "{design}", "--count", "-3"), r"--count must be in"),
        Case(
            "placement_sets 0",
            panel(append="\n[limits]\nplacement_sets = 0\n"),
            ("place", "{design}"),
            r"limits\.placement_sets",
        ),
        Case(
            "placement_sets a string",
            panel(append='\n[limits]\nplacement_sets = "many"\n'),
            ("place", "{design}"),
            r"limits\.placement_sets",
        ),
        Case(
            "placement_sets a float",
            panel(append="\n[limits]\nplacement_sets = 1.5e6\n"),
            ("place", "{design}"),
            r"limits\.placement_sets",
        ),
        Case(
            "placement_sets a boolean",
            panel(append="\n[limits]\nplacement_sets = true\n"),
            ("modes", "{design}"),
            r"limits\.placement_sets",
        ),
        Case(
            "unknown [placement] method",
            panel((("[placement]", '[placement]\nmethod = "fastest"'),)),
            ("place", "{design}"),
            r"placement\.method",
        ),
        # point 6: late refusals
        Case(
            f"reduced plant 4 + 2050 > 2000 (n = {n})",
            lattice_design(2050),
            ("modes", "{design}"),
            r"reduction\.modes.*2054.*2000.*1996",
            bounded=True,
        ),
        Case(
            f"reduction.modes {n - 5}, the largest accepted",
            lattice_design(n - 5),
            ("modes", "{design}"),
            r"reduction\.modes.*2000",
            bounded=True,
        ),
        Case(
            "reduced plant too large: compare",
            lattice_design(2050, tables=lattice_tables(2050)),
            ("compare", "{design}"),
            r"reduction\.modes",
        ),
        Case(
            "reduced plant too large: observe",
            lattice_design(2050, tables=lattice_tables(2050)),
            ("observe", "{design}"),
            r"reduction\.modes",
        ),
        Case(
            "reduced plant too large: simulate --out",
            lattice_design(2050, tables=lattice_tables(2050)),
            ("simulate", "{design}", "--law", "damp", "--out", "{out}"),
            r"reduction\.modes",
        ),
        Case(
            "reduced plant too large: report",
            lattice_design(2050, tables=lattice_tables(2050)),
            ("report", "{design}", "--out", "{out}"),
            r"reduction\.modes",
        ),
        Case(
            "2000 retained coordinates",
            lattice_design(10, retain=2000),
            ("modes", "{design}"),
            r"reduction: 2000 retained coordinates",
        ),
        Case(
            "a reduction beyond [limits] memory_mb",
            lattice_design(200, memory_mb=1),
            ("modes", "{design}"),
            r"reduction\.modes.*memory_mb",
        ),
    ]


def prepare(case, folder):
    """The case's design written into `folder`, and its argv."""
    path = case.build(folder)
    out = folder / "out"
    return [part.format(design=path, out=out) for part in case.argv]


def main():
    """Run every case under `fuzzing.run_bounded` and print the table."""
    import os  # noqa: PLC0415
    import tempfile  # noqa: PLC0415

    sys.path.insert(0, str(Path(__file__).parent))
    import fuzzing  # noqa: PLC0415

    env = dict(os.environ)
    if len(sys.argv) > 1:
        env["PYTHONPATH"] = sys.argv[1]
    for case in cases():
        with tempfile.TemporaryDirectory() as folder:
            argv = prepare(case, Path(folder))
            outcome = fuzzing.run_bounded(argv, folder, env=env)
            lines = outcome.lines or [outcome.stdout.strip()[-60:]]
            first, last = lines[0][:90], lines[-1][-90:]
            print(
                f"{case.name} | {outcome.status} | {outcome.cpu_seconds:.1f} s | "
                f"{outcome.max_rss / 2**20:.0f} MB | {first} | {last}",
                flush=True,
            )


if __name__ == "__main__":
    main()
