"""Hostile inputs for the workbench: design files, commands, API calls.

`design_cases()` generates the design-file cases: every class of defect of
the reliability issue (lost files, output-step-dependent metrics, unstable
designs, hangs and unbounded memory, tracebacks, unescaped text) and a
schema sweep that puts wrong kinds and out-of-range values into every key
of the shipped designs. `api_cases()` are bad calls of the public API.

Each case states what must happen: a one-line error naming a key (exit
status 2), or success with a check of what came out. `run_case` runs one
case in this process (tests/test_fuzz.py); ``python tests/fuzzing.py``
runs them all as subprocesses of the installed workbench (each under a
time and an address-space limit) and prints the table by class, so the
same cases can be run against an older checkout (``PYTHONPATH=...``).

The newer surfaces have their cases in modules of their own, each with a
``cases()`` and a ``main()`` that prints its before/after table for the
checkout ``PYTHONPATH`` names (`SURFACES`): model files
(``fuzz_model_files.py``), studies -- the results store, the scheduler,
the workers (``fuzz_studies.py``), placement searches and reductions
(``fuzz_placement.py``), and the API's boundary (``fuzz_api.py``). Their
tests (``test_fuzz_<surface>.py``) make the same assertions as these: exit
status 2 and one line naming the key, within `run_bounded`'s CPU and memory
bounds, no traceback, nothing written.
"""

import contextlib
import io
import json
import math
import os
import re
import resource
import signal
import subprocess
import sys
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import tomli_w

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "designs" / "dual_spin_1979.toml"
ROTOR = ROOT / "designs" / "rotor.toml"

#: The surfaces whose hostile cases live in modules of their own.
SURFACES = ("fuzz_model_files", "fuzz_studies", "fuzz_placement", "fuzz_api")

#: Limits of a subprocess run (``python tests/fuzzing.py``).
TIMEOUT = 120
ADDRESS_SPACE = 3 * 2**30


@dataclass(frozen=True)
class Case:
    """One hostile input and what must come of it.

    Attributes
    ----------
    name, group : str
        What it is, and its class (``"schema"``, ``"grid"``, ...).
    text : str or None
        The design file (None: `special` makes the path).
    command : tuple of str
        Arguments after ``workbench``, ``{design}`` and ``{out}`` filled in.
    key : str or None
        The key (a regex) the one-line error must name; None: the command
        must succeed and `check` hold.
    check : str or None
        Name of a check in `CHECKS` run on success.
    special : str or None
        ``"fifo"``, ``"dev_zero"``, ``"user_files"``, ``"user_csv"``: set up the
        files the case needs.
    """

    name: str
    group: str
    text: str = None
    command: tuple = ("modes", "{design}")
    key: str = None
    check: str = None
    special: str = None


def _load(path):
    return tomllib.loads(path.read_text(encoding="utf-8"))


def _dump(data):
    return tomli_w.dumps(data)


def _with(data, path, value):
    """A deep copy of `data` with the key path ``a.b[1]`` set to `value`."""
    copy = json.loads(json.dumps(data))
    target, parts = copy, re.findall(r"[^.\[\]]+|\[\d+\]", path)
    for part in parts[:-1]:
        target = target[int(part[1:-1])] if part.startswith("[") else target[part]
    last = parts[-1]
    if last.startswith("["):
        target[int(last[1:-1])] = value
    else:
        target[last] = value
    return copy


def _without(data, path):
    copy = json.loads(json.dumps(data))
    *head, last = path.split(".")
    target = copy
    for part in head:
        target = target[part]
    del target[last]
    return copy


#: Values that are never valid where a number belongs.
_BAD_NUMBERS = {
    "string": "fast",
    "boolean": True,
    "nan": math.nan,
    "inf": math.inf,
    "huge": 1e308,
    "400 digits": 10**400,
    "table": {"x": 1},
}

#: Keys of the paper's design that hold numbers, as key paths.
_PAPER_NUMBER_KEYS = [
    "plant.spin_rate",
    "plant.rotor_axial_inertia",
    "plant.inertia[1]",
    "plant.a[0]",
    "plant.appendage_frequencies[2]",
    "plant.stiffness_normalization",
    "laws.relay.deadbands",
    "laws.proportional.rates",
    "laws.relay.gain_coefficients[0]",
    "simulation.duration",
    "simulation.time_step",
    "simulation.band",
    "simulation.initial_state[2]",
    "observer.dt",
    "observer.poles[0][0]",
    "actuators.T_theta1.limit",
    "actuators.F_zeta1.influence.zeta1",
    "comparison.band",
    "comparison.control_weight",
    "comparison.sample_time",
    "comparison.state_weight",
    "comparison.spin_rate_errors[0]",
]


def _key_pattern(path):
    return re.escape(path)


def schema_cases():
    """Wrong kinds and values in every numeric key of the paper's design,
    plus missing, unknown and misspelt keys."""
    paper = _load(PAPER)
    cases = []
    for path in _PAPER_NUMBER_KEYS:
        for label, value in _BAD_NUMBERS.items():
            cases.append(
                Case(
                    f"{path} = {label}",
                    "schema",
                    _dump(_with(paper, path, value)),
                    key=_key_pattern(path),
                )
            )
    rotor = _load(ROTOR)
    for path in ("plant.m", "plant.k", "simulation.initial_state", "observer.sensors"):
        cases.append(
            Case(
                f"{path} = string", "schema", _dump(_with(rotor, path, "x")), key=_key_pattern(path)
            )
        )
    cases += [
        Case(
            "typo spin_rte",
            "schema",
            _dump(_with(_without(paper, "plant.spin_rate"), "plant.spin_rte", 6.28)),
            key=r"plant: unknown key\(s\): spin_rte \(did you mean spin_rate\?\).*missing "
            r"required key\(s\): spin_rate",
        ),
        Case(
            "unknown top-level table",
            "schema",
            _dump(_with(paper, "colour", {"a": 1})),
            key=r"unknown key\(s\): colour",
        ),
        Case(
            "[comparison] missing: compare with the defaults",
            "schema",
            _dump(_without(rotor, "comparison")),
            ("compare", "{design}"),
        ),
        Case(
            "[actuators] missing, compare",
            "schema",
            _dump(_without(rotor, "actuators")),
            ("compare", "{design}"),
            key=r"needs an \[actuators\] table",
        ),
        Case(
            "[observer] missing, observe",
            "schema",
            _dump(_without(rotor, "observer")),
            ("observe", "{design}"),
            key=r"no \[observer\] table",
        ),
        Case(
            "plant.model unknown",
            "schema",
            _dump(_with(rotor, "plant.model", "beam")),
            key=r"plant\.model: unknown model 'beam'",
        ),
        Case(
            "band of the wrong length",
            "schema",
            _dump(_with(rotor, "laws.relay.deadbands", [0.1, 0.2, 0.3])),
            key=r"laws\.relay\.deadbands: expected one number or 2",
        ),
        Case(
            "inertia of 1 (mass matrix not positive definite)",
            "schema",
            _dump(_with(paper, "plant.inertia[0]", 1.0)),
            key=r"plant: the mass matrix m .*built from inertia.*not positive definite",
        ),
        Case(
            "spin_rate 1e6 (stiffness scales)",
            "schema",
            _dump(_with(paper, "plant.spin_rate", 1e6)),
            key=r"plant: the stiffness matrix k .*spin_rate = 1e\+06.*singular to working "
            r"precision",
        ),
        Case(
            "name with a control character",
            "escaping",
            _dump(_with(rotor, "name", "a\x1b[2Jb")),
            key=r"name: control character '\\x1b'",
        ),
        Case(
            "description with NUL",
            "escaping",
            _dump(_with(rotor, "description", "a\x00b")),
            key=r"description: control character '\\x00'",
        ),
        Case(
            "name with a bidirectional override",
            "escaping",
            _dump(_with(rotor, "name", "abc\u202edef")),
            key=r"name: control character",
        ),
        Case("a byte-order mark", "schema", "\ufeff" + ROTOR.read_text(), check=None),
    ]
    return cases


def issue_cases():
    """The defects the fuzzing pass of the reliability issue found."""
    paper, rotor = _load(PAPER), _load(ROTOR)
    report = ("report", "{design}", "--out", "{out}")
    compare = ("compare", "{design}", "--json")
    deep = "name = 'deep'\n[plant]\nmodel = 'matrices'\nm = " + "[" * 200_000 + "]" * 200_000
    return [
        # lost files
        Case(
            "report over an earlier report with the user's files",
            "data loss",
            ROTOR.read_text(),
            report,
            key=r"--out .*holds 2 files the workbench did not write",
            special="user_files",
        ),
        Case(
            "report over a folder with a legacy marker and holiday.jpg",
            "data loss",
            ROTOR.read_text(),
            report,
            key=r"--out .*did not write",
            special="legacy_marker",
        ),
        Case(
            "simulate --out over the user's relay_metrics.csv",
            "data loss",
            ROTOR.read_text(),
            ("simulate", "{design}", "--law", "relay", "--out", "{out}"),
            key=r"--out .*relay_metrics\.csv",
            special="user_csv",
        ),
        Case(
            "report --out $PWD/.",
            "data loss",
            ROTOR.read_text(),
            ("report", "{design}", "--out", "{cwd}/."),
            key=r"--out .*name the output folder",
        ),
        # metrics that depended on the output step
        Case(
            "time_step 0.05: the comparison's rows",
            "grid",
            _dump(_with(rotor, "simulation.time_step", 0.05)),
            compare,
            check="same_as_rotor",
        ),
        Case(
            "time_step 0.5: the comparison's rows",
            "grid",
            _dump(_with(_with(rotor, "simulation.time_step", 0.5), "observer.dt", 0.5)),
            compare,
            check="same_as_rotor",
        ),
        Case(
            "time_step 18 with duration 30",
            "grid",
            _dump(_with(_with(paper, "simulation.time_step", 18.0), "simulation.duration", 30.0)),
            compare,
            key=r"simulation\.time_step: expected a whole fraction",
        ),
        Case(
            "time_step 0.07 (horizon 30.03 s)",
            "grid",
            _dump(_with(paper, "simulation.time_step", 0.07)),
            compare,
            key=r"simulation\.time_step: expected a whole fraction",
        ),
        Case(
            "duration 1e9, time_step 1e6",
            "grid",
            _dump(_with(_with(paper, "simulation.duration", 1e9), "simulation.time_step", 1e6)),
            compare,
            key=r"simulation\.duration 1e\+09 s at comparison\.sample_time.*limit",
        ),
        # unstable designs
        Case(
            "observer poles in the right half-plane",
            "unstable",
            _dump(_with(rotor, "observer.poles[0]", [1.0, 9.0])),
            ("observe", "{design}"),
            key=r"observer\.poles\[0\]: expected a negative real part",
        ),
        Case(
            "observer poles on the imaginary axis",
            "unstable",
            _dump(_with(rotor, "observer.poles[1]", [0.0, 14.0])),
            ("simulate", "{design}", "--law", "relay", "--observer"),
            key=r"observer\.poles\[1\]: expected a negative real part",
        ),
        Case(
            "unstable observer allowed: the report says so",
            "unstable",
            _dump(_with(_with(rotor, "observer.poles[0]", [1.0, 9.0]), "allow_unstable", True)),
            report,
            check="report_warns_unstable",
        ),
        Case(
            "a zero damping rate: undamped closed loop refused",
            "unstable",
            _dump(_with(rotor, "laws.damp.rates", [0.8, 0.0])),
            compare,
            key=r"laws\.damp.*on the imaginary axis",
        ),
        # hangs and memory
        Case("a FIFO as the design file", "resources", None, key=r"a FIFO", special="fifo"),
        Case(
            "/dev/zero as the design file",
            "resources",
            None,
            key=r"character device",
            special="dev_zero",
        ),
        Case(
            "duration 1e5 at step 0.01",
            "resources",
            _dump(_with(rotor, "simulation.duration", 1e5)),
            ("simulate", "{design}", "--law", "relay"),
            key=r"simulation\.duration 100000 s at simulation\.time_step 0\.01 s: .*would need "
            r".*; the limit is 500 MB \(\[limits\] memory_mb\)",
        ),
        Case(
            "time_step = sample_time = 1e-6",
            "resources",
            _dump(
                _with(
                    _with(
                        _with(paper, "simulation.time_step", 1e-6), "comparison.sample_time", 1e-6
                    ),
                    "observer.dt",
                    1e-6,
                )
            ),
            report,
            key=r"simulation\.duration 30 s at simulation\.time_step 1e-06 s",
        ),
        Case(
            "samples of 0.2 s over 1e5 s (internal steps)",
            "resources",
            _dump(
                _with(
                    _with(_with(paper, "simulation.duration", 1e5), "simulation.time_step", 1.0),
                    "comparison.sample_time",
                    0.2,
                )
            ),
            compare,
            key=r"comparison\.sample_time 0\.2 s: the relays' 5e\+05 samples.*limit is 5e\+06",
        ),
        Case(
            "an unstable observer through python-control",
            "unstable",
            _dump(
                _with(
                    _with(_with(rotor, "observer.poles[0]", [5.0, 9.0]), "allow_unstable", True),
                    "simulation.duration",
                    200.0,
                )
            ),
            ("simulate", "{design}", "--law", "damp", "--observer", "--method", "python-control"),
            key=r"observer\.dt: method='python-control' failed",
        ),
        Case(
            "sample_time 1e-9",
            "resources",
            _dump(_with(paper, "comparison.sample_time", 1e-9)),
            compare,
            key=r"comparison\.sample_time 1e-09 s.*limit",
        ),
        Case(
            "duration 1e9 at step 0.01",
            "resources",
            _dump(_with(paper, "simulation.duration", 1e9)),
            ("simulate", "{design}", "--law", "relay"),
            key=r"simulation\.duration 1e\+09 s at simulation\.time_step 0\.01 s: .*would need",
        ),
        Case(
            "a 12 MB design file",
            "resources",
            "name = 'big'\n# " + "x" * 12_000_000 + "\n",
            key=r"12,000,\d+ bytes; the limit is 10,000,000",
        ),
        # tracebacks
        Case(
            "deadbands 0.1: relays never switch (report)",
            "traceback",
            _dump(_with(rotor, "laws.relay.deadbands", 10.0)),
            report,
            check="report_no_switches",
        ),
        Case(
            "deadbands 1e30 (simulate --out)",
            "traceback",
            _dump(_with(rotor, "laws.relay.deadbands", 1e30)),
            ("simulate", "{design}", "--law", "relay", "--out", "{out}"),
            check="five_files",
        ),
        Case(
            "8 identical observer pairs with 2 sensors",
            "traceback",
            _dump(
                _with(
                    _with(paper, "observer.sensors", ["theta1", "theta2"]),
                    "observer.poles",
                    [[-1.0, 2.0]] * 8,
                )
            ),
            key=r"observer\.poles: pole -1[+-]2j is requested 8 times; 2 sensor",
        ),
        Case(
            "observer.dt 100 (longer than the horizon)",
            "traceback",
            _dump(_with(paper, "observer.dt", 100.0)),
            key=r"observer\.dt: expected a whole fraction of simulation\.duration",
        ),
        Case(
            "control_weight 1e-300",
            "traceback",
            _dump(_with(paper, "comparison.control_weight", 1e-300)),
            compare,
            key=r"comparison\.control_weight: expected 0 or a magnitude",
        ),
        Case(
            "observer poles at -1e308",
            "traceback",
            _dump(_with(paper, "observer.poles[0]", [-1e308, 1.8])),
            key=r"observer\.poles\[0\]\[0\]: expected 0 or a magnitude",
        ),
        Case(
            "m scaled by 1e-300",
            "traceback",
            _dump(_with(rotor, "plant.m", [[1e-300, 0.0], [0.0, 1e-300]])),
            key=r"plant\.m\[0\]\[0\]: expected 0 or a magnitude",
        ),
        Case(
            "spin_rate 1e308",
            "traceback",
            _dump(_with(paper, "plant.spin_rate", 1e308)),
            key=r"plant\.spin_rate: expected 0 or a magnitude",
        ),
        Case(
            "gains 1e308",
            "traceback",
            _dump(_with(rotor, "laws.relay.gains", 1e308)),
            ("simulate", "{design}", "--law", "relay"),
            key=r"laws\.relay\.gains: expected 0 or a magnitude",
        ),
        Case(
            "an integer with 400 digits",
            "traceback",
            _dump(_with(paper, "simulation.duration", 10**400)),
            key=r"simulation\.duration: expected a finite number",
        ),
        Case("a 200,000-deep nested array", "traceback", deep, key=r"nested too deeply"),
        Case(
            "control_weight 1e-28 (Riccati)",
            "traceback",
            _dump(_with(rotor, "comparison.control_weight", 1e-28)),
            compare,
            key=r"comparison\.(state|control)_weight",
            check=None,
        ),
        # text that lands in the report
        Case(
            "a name with </title><script>",
            "escaping",
            _dump(_with(rotor, "name", "x</title><script>alert(1)</script>")),
            report,
            check="report_escapes_name",
        ),
        Case(
            "a description with # INJECTED after a newline",
            "escaping",
            _dump(_with(rotor, "description", "rotor\n# INJECTED")),
            report,
            check="report_escapes_description",
        ),
    ]


def design_cases():
    """Every design-file case."""
    return issue_cases() + schema_cases()


# ----------------------------------------------------------------- checks


def _same_as_rotor(out, err, folder, reference):
    rows = {row["design"]: row for row in json.loads(out)}
    for name, row in reference.items():
        for key, value in row.items():
            if isinstance(value, float) and key != "design time [s]":
                got = rows[name][key]
                if got is None or abs(got - value) > 1e-6 * max(abs(value), 1e-12):
                    return f"{name} {key}: {got} against {value} at time_step 0.01"
    return None


def _report_text(folder):
    return (folder / "out" / "report.md").read_text(encoding="utf-8"), (
        folder / "out" / "report.html"
    ).read_text(encoding="utf-8")


def _report_warns_unstable(out, err, folder, reference):
    markdown, _ = _report_text(folder)
    return None if "Warning: unstable designs" in markdown else "no warning in report.md"


def _report_no_switches(out, err, folder, reference):
    markdown, _ = _report_text(folder)
    return None if "never switched" in markdown else "no statement that the relays never switch"


def _five_files(out, err, folder, reference):
    written = sorted(p.name for p in (folder / "out").iterdir() if not p.name.startswith("."))
    return (
        None
        if len(written) == 5 and all((folder / "out" / p).stat().st_size > 0 for p in written)
        else f"wrote {written}"
    )


def _report_escapes_name(out, err, folder, reference):
    markdown, page = _report_text(folder)
    if "<script>" in page or "<script>" in markdown.replace("\\<script\\>", ""):
        return "raw <script> in the report"
    return None


def _report_escapes_description(out, err, folder, reference):
    markdown, page = _report_text(folder)
    if re.search(r"^# INJECTED", markdown, flags=re.MULTILINE) or "<h1>INJECTED" in page:
        return "the description made a heading"
    return None


CHECKS = {
    "same_as_rotor": _same_as_rotor,
    "report_warns_unstable": _report_warns_unstable,
    "report_no_switches": _report_no_switches,
    "five_files": _five_files,
    "report_escapes_name": _report_escapes_name,
    "report_escapes_description": _report_escapes_description,
}


# ----------------------------------------------------------------- running


@dataclass
class Outcome:
    """What a case did: ``verdict`` one of ``clean error``, ``ok``, ``wrong
    message``, ``traceback``, ``hang``, ``memory``, ``silently wrong``, ``lost
    file``; ``expected`` whether that is what the case asks for."""

    case: Case
    verdict: str
    expected: bool
    detail: str = ""
    status: int = None
    lines: list = field(default_factory=list)


def prepare(case, folder, earlier_report=None):
    """Write the case's files into `folder`; returns the argv.

    `earlier_report(design, out)` writes a real earlier report (with the
    workbench under test) for the ``user_files`` case.
    """
    folder.mkdir(parents=True, exist_ok=True)
    design = folder / "design.toml"
    if case.special == "fifo":
        os.mkfifo(design)
    elif case.special == "dev_zero":
        design = Path("/dev/zero")
    else:
        design.write_text(case.text, encoding="utf-8")
    out = folder / "out"
    if case.special == "user_files":  # an earlier report, then the user's own files in it
        earlier_report(design, out)
        (out / "my_notes.txt").write_text("mine")
        (out / "figures" / "annotated.png").write_bytes(b"mine")
    elif case.special == "legacy_marker":
        out.mkdir()
        (out / ".workbench-report").write_text("written by workbench report\n")
        (out / "holiday.jpg").write_bytes(b"mine")
    elif case.special == "user_csv":
        out.mkdir()
        (out / "relay_metrics.csv").write_text("mine")
    return [part.format(design=design, out=out, cwd=folder) for part in case.command]


def _user_files_intact(case, folder):
    out = folder / "out"
    expected = {
        "user_files": ["my_notes.txt", "figures/annotated.png"],
        "legacy_marker": ["holiday.jpg"],
        "user_csv": ["relay_metrics.csv"],
    }
    for name in expected.get(case.special, []):
        path = out / name
        if not path.exists() or path.read_bytes() not in (b"mine",):
            return f"{name} lost or changed"
    return None


def judge(case, status, out, err, folder, reference=None, hung=False, memory=False):
    """Classify a run of `case`."""
    lines = err.strip().splitlines()
    if hung:
        return Outcome(case, "hang", False, status=status)
    if memory or "MemoryError" in err:
        return Outcome(case, "memory", False, lines[-1:] if lines else "", status=status)
    lost = _user_files_intact(case, folder)
    if lost:
        return Outcome(case, "lost file", False, lost, status, lines)
    if "Traceback" in err or status not in (0, 2):
        return Outcome(
            case, "traceback", False, lines[-1] if lines else f"exit {status}", status, lines
        )
    if status == 2:
        one_line = len(lines) == 1 and lines[0].startswith("workbench: error:")
        named = case.key is not None and re.search(case.key, err) is not None
        verdict = "clean error" if one_line and named else "wrong message"
        return Outcome(
            case,
            verdict,
            case.key is not None and verdict == "clean error",
            lines[0] if lines else "",
            status,
            lines,
        )
    if case.key is not None:
        return Outcome(case, "silently wrong", False, "accepted (exit 0)", status, lines)
    problem = CHECKS[case.check](out, err, folder, reference) if case.check else None
    if problem:
        return Outcome(case, "silently wrong", False, problem, status, lines)
    return Outcome(case, "ok", True, "", status, lines)


def run_case(case, folder, reference=None):
    """Run `case` in this process through `workbench.cli.main`."""
    from workbench.cli import main  # noqa: PLC0415 - the runner also works without it

    def earlier_report(design, out):
        with contextlib.redirect_stderr(io.StringIO()), contextlib.redirect_stdout(io.StringIO()):
            main(["report", str(design), "--out", str(out)])

    argv = prepare(case, folder, earlier_report)
    stdout, stderr = io.StringIO(), io.StringIO()
    with (
        contextlib.redirect_stdout(stdout),
        contextlib.redirect_stderr(stderr),
        contextlib.chdir(folder),
    ):
        try:
            status = main(argv)
        except SystemExit as exit_:
            status = exit_.code
        except Exception:  # noqa: BLE001 - a traceback is a verdict here
            import traceback  # noqa: PLC0415

            traceback.print_exc()
            status = 1
    return judge(case, status, stdout.getvalue(), stderr.getvalue(), folder, reference)


def _limits():
    resource.setrlimit(resource.RLIMIT_AS, (ADDRESS_SPACE, ADDRESS_SPACE))


def run_case_subprocess(case, folder, reference=None):
    """Run `case` as ``python -m workbench`` under `TIMEOUT` and `ADDRESS_SPACE`."""

    def earlier_report(design, out):
        subprocess.run(
            [sys.executable, "-m", "workbench", "report", str(design), "--out", str(out)],
            capture_output=True,
            check=True,
            timeout=TIMEOUT,
        )

    argv = prepare(case, folder, earlier_report)
    try:
        done = subprocess.run(
            [sys.executable, "-m", "workbench", *argv],
            capture_output=True,
            text=True,
            timeout=TIMEOUT,
            preexec_fn=_limits,
            cwd=folder,
        )
    except subprocess.TimeoutExpired:
        return judge(case, None, "", "", folder, hung=True)
    memory = done.returncode == -9 or "MemoryError" in done.stderr
    return judge(case, done.returncode, done.stdout, done.stderr, folder, reference, memory=memory)


#: Bounds of `run_bounded`: CPU seconds of the child, its peak resident
#: memory, the hang guard (wall seconds: only a run that waits without
#: computing meets it), and the longest error line.
CPU_SECONDS = 30
MEMORY = 1536 * 2**20
HANG_GUARD = 180
MAX_LINE = 600


@dataclass(frozen=True)
class Bounded:
    """A command run by `run_bounded`: its exit status, output and what it cost.

    ``status`` is the exit status (negative: killed by that signal; None: it
    outlived the hang guard); ``cpu_seconds`` and ``max_rss`` are the child's
    own (``wait4``), so they do not depend on what else the machine runs.
    """

    status: int | None
    stdout: str
    stderr: str
    cpu_seconds: float
    max_rss: int

    @property
    def lines(self):
        return self.stderr.strip().splitlines()

    def problem(self, key, cpu_seconds=CPU_SECONDS, memory=MEMORY):
        """None if the run is a clean refusal naming `key` (a regex) within
        the bounds, else what is wrong with it."""
        if self.status is None:
            return f"hang: no exit within {HANG_GUARD} s"
        if self.status == -signal.SIGXCPU or self.cpu_seconds > cpu_seconds:
            return f"took {self.cpu_seconds:.1f} s of CPU (bound {cpu_seconds} s)"
        if self.max_rss > memory or "MemoryError" in self.stderr:
            return f"used {self.max_rss / 2**20:.0f} MB (bound {memory / 2**20:.0f} MB)"
        if "Traceback" in self.stderr:
            return "traceback: " + (self.lines[-1] if self.lines else "")
        if self.status != 2:
            return f"exit {self.status}: {self.lines[-1:] or self.stdout[-200:]}"
        if len(self.lines) != 1 or not self.lines[0].startswith("workbench: error:"):
            return f"not one line: {self.lines[:3]}"
        if len(self.lines[0]) > MAX_LINE:
            return f"a {len(self.lines[0])}-character line"
        if key is not None and not re.search(key, self.lines[0]):
            return f"does not name {key!r}: {self.lines[0]}"
        return None


def run_bounded(argv, cwd, address_space=ADDRESS_SPACE, cpu_seconds=CPU_SECONDS, env=None):
    """Run ``python -m workbench *argv`` in `cwd` under an address-space and a
    CPU-time limit; its cost read from the child's own rusage.

    Parameters
    ----------
    argv : list of str
        The arguments after ``workbench``.
    cwd : Path
        The working folder.
    address_space : int
        ``RLIMIT_AS`` of the child [bytes].
    cpu_seconds : int
        ``RLIMIT_CPU`` of the child (it is killed by SIGXCPU beyond twice this).
    env : dict, optional
        Environment of the child.

    Returns
    -------
    Bounded
    """
    import tempfile  # noqa: PLC0415
    import time  # noqa: PLC0415

    def limits():
        resource.setrlimit(resource.RLIMIT_AS, (address_space, address_space))
        resource.setrlimit(resource.RLIMIT_CPU, (2 * cpu_seconds, 2 * cpu_seconds + 5))

    with tempfile.TemporaryFile("w+") as out, tempfile.TemporaryFile("w+") as err:
        child = subprocess.Popen(
            [sys.executable, "-m", "workbench", *map(str, argv)],
            stdout=out,
            stderr=err,
            stdin=subprocess.DEVNULL,
            cwd=cwd,
            env=env,
            preexec_fn=limits,
        )
        deadline = time.monotonic() + HANG_GUARD
        while True:
            pid, status, usage = os.wait4(child.pid, os.WNOHANG)
            if pid:
                break
            if time.monotonic() > deadline:  # the hang guard, not a measurement
                child.kill()
                _, status, usage = os.wait4(child.pid, 0)
                status = None
                break
            time.sleep(0.05)
        child.returncode = 0  # reaped by wait4: keep Popen from waiting again
        out.seek(0)
        err.seek(0)
        code = None if status is None else os.waitstatus_to_exitcode(status)
        return Bounded(
            code, out.read(), err.read(), usage.ru_utime + usage.ru_stime, usage.ru_maxrss * 1024
        )


def rotor_reference(run, folder):
    """The rotor's comparison rows at its own time step (for the grid cases)."""
    case = Case("reference", "grid", ROTOR.read_text(), ("compare", "{design}", "--json"))
    argv = prepare(case, folder)
    if run is run_case:
        from workbench.cli import main  # noqa: PLC0415

        stdout = io.StringIO()
        with contextlib.redirect_stdout(stdout):
            main(argv)
        text = stdout.getvalue()
    else:
        text = subprocess.run(
            [sys.executable, "-m", "workbench", *argv],
            capture_output=True,
            text=True,
            timeout=TIMEOUT,
            check=True,
        ).stdout
    return {row.pop("design"): row for row in json.loads(text)}


def table(outcomes):
    """Counts of verdicts by class, as Markdown."""
    groups = sorted({o.case.group for o in outcomes})
    verdicts = [
        "clean error",
        "ok",
        "wrong message",
        "traceback",
        "hang",
        "memory",
        "silently wrong",
        "lost file",
    ]
    lines = [
        "| class | cases | as required | " + " | ".join(verdicts) + " |",
        "|---" * (len(verdicts) + 3) + "|",
    ]
    for group in groups:
        chosen = [o for o in outcomes if o.case.group == group]
        counts = [sum(o.verdict == v for o in chosen) for v in verdicts]
        lines.append(
            f"| {group} | {len(chosen)} | {sum(o.expected for o in chosen)} | "
            + " | ".join(str(c) for c in counts)
            + " |"
        )
    return "\n".join(lines)


def main():
    import argparse  # noqa: PLC0415
    import tempfile  # noqa: PLC0415

    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--in-process", action="store_true", help="run through cli.main")
    parser.add_argument("--details", action="store_true", help="one line per case")
    args = parser.parse_args()
    run = run_case if args.in_process else run_case_subprocess
    outcomes = []
    with tempfile.TemporaryDirectory() as tmp:
        reference = rotor_reference(run, Path(tmp) / "reference")
        for number, case in enumerate(design_cases()):
            outcome = run(case, Path(tmp) / f"case{number}", reference)
            outcomes.append(outcome)
            if args.details:
                print(
                    f"{case.group:10} {outcome.verdict:15} {case.name}: {outcome.detail}"[:200],
                    flush=True,
                )
    print(table(outcomes))


if __name__ == "__main__":
    main()
