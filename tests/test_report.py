"""`workbench report`: structure, data behind every table and figure,
determinism, the atomic write and bad input."""

import hashlib
import json
import os
import random
import re
import shutil
import signal
import subprocess
import sys

import pandas as pd
import pytest
from conftest import PAPER_DESIGN, ROOT, start_in_terminal

from workbench import report as report_module
from workbench.cli import main
from workbench.errors import OutputError
from workbench.io.output import MANIFEST
from workbench.report import Figure, Text

SECTIONS = [
    "The plant and its modes",
    "The designs",
    "Time responses",
    "Phase planes",
    "Frequency responses",
    "Root loci",
    "Comparison",
    "Findings",
    "The paper's misprints found on the way",
]


@pytest.fixture(scope="module")
def built(paper_report):
    return paper_report


@pytest.fixture(scope="module")
def written(built):
    return built[0]


def test_every_figure_has_units_a_legend_and_a_caption(built):
    _, report = built
    captions = {block.name: block.caption for block in report.blocks if isinstance(block, Figure)}
    assert set(captions) == set(report.figures)
    for name, (figure, data) in report.figures.items():
        assert captions[name] and len(data) > 0
        for label in ("xlabel", "ylabel"):
            given = [getattr(axes, f"get_{label}")() for axes in figure.axes]
            given = [text for text in given if text]
            assert given and all("[" in text for text in given), (name, label, given)
        assert any(axes.get_legend() is not None for axes in figure.axes), name


def test_structure_and_captions(written):
    markdown = (written / "report.md").read_text(encoding="utf-8")
    headings = re.findall(r"^## (.+)$", markdown, flags=re.MULTILINE)
    assert headings == SECTIONS
    figures = sorted(path.stem for path in (written / "figures").glob("*.png"))
    assert len(figures) >= 10
    for name in figures:
        # every figure shown, captioned, and its data written
        assert f"](figures/{name}.png)" in markdown
        assert (written / "data" / f"figure_{name}.csv").exists()
    assert len(
        re.findall(r"^\*Figure \d+: .+\(data/figure_\w+\.csv\)\*$", markdown, flags=re.MULTILINE)
    ) == len(figures)
    tables = re.findall(r"^\*Table \d+: .+\(data/(\w+)\.csv\)\*$", markdown, flags=re.MULTILINE)
    assert len(tables) >= 8
    for name in tables:
        assert (written / "data" / f"{name}.csv").exists()
    poles = pd.read_csv(written / "data" / "poles.csv", index_col=0)
    assert {"lqr", "pole_placement", "modal_proportional", "modal observer"} <= set(poles.columns)
    for name in ("lqr", "pole_placement", "modal_proportional_observer"):  # every design's own
        assert (written / "data" / f"poles_{name}.csv").exists()


def test_html_is_self_contained(written):
    page = (written / "report.html").read_text(encoding="utf-8")
    sources = re.findall(r'src="([^"]+)"', page)
    assert sources and all(source.startswith("data:image/png;base64,") for source in sources)
    assert len(sources) == len(list((written / "figures").glob("*.png")))
    assert "<link" not in page and "<script" not in page
    assert page.count("<table") >= 10


def test_table_numbers_are_the_data(written):
    """The comparison table of report.md is data/comparison.csv, rounded."""
    data = pd.read_csv(written / "data" / "comparison.csv", index_col=0)
    markdown = (written / "report.md").read_text(encoding="utf-8")
    summary = json.loads((written / "summary.json").read_text())
    section = markdown[markdown.index("## Comparison") :]
    for design in ("lqr", "modal_relay"):
        energy = data.loc[design, "control energy"]
        rows = [line for line in section.splitlines() if line.startswith(f"| {design} |")]
        shown = [
            float(cell.replace("−", "-"))
            for row in rows
            for cell in row.split("|")[2:-1]
            if re.fullmatch(r"[−\d.e+]+", cell.strip())
        ]
        assert any(value == pytest.approx(energy, rel=5e-4) for value in shown), rows
        assert summary["designs"][design]["control energy"] == pytest.approx(energy, rel=1e-12)
    assert summary["frequencies"][0] == pytest.approx(1.669418, rel=1e-6)


def _numbers(folder):
    data = {
        path.name: path.read_text()
        for path in sorted((folder / "data").glob("*.csv"))
        if path.name != "design_cost.csv"
    }  # timings: the only run-dependent numbers
    summary = json.loads((folder / "summary.json").read_text())
    summary.pop("timings")
    return data, summary


def test_same_design_same_numbers(written, tmp_path):
    again = tmp_path / "again"
    report_module.write_report(PAPER_DESIGN, again)
    assert _numbers(again) == _numbers(written)


def test_interrupted_run_leaves_the_earlier_report(written, tmp_path, monkeypatch):
    folder = tmp_path / "report"
    shutil.copytree(written, folder)
    before = _numbers(folder)
    stamp = (folder / "summary.json").stat().st_mtime_ns
    calls = []

    def interrupted(figure):
        calls.append(figure)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return b"png"

    monkeypatch.setattr(report_module.render, "figure_png", interrupted)
    with pytest.raises(KeyboardInterrupt):
        report_module.write_report(PAPER_DESIGN, folder)
    assert _numbers(folder) == before
    assert (folder / "summary.json").stat().st_mtime_ns == stamp
    assert sorted(path.name for path in tmp_path.iterdir()) == ["report"]  # nothing left over


ROTOR_DESIGN = ROOT / "designs" / "rotor.toml"


def _command(design, folder, *options):
    return [
        sys.executable,
        "-m",
        "workbench",
        "report",
        str(design),
        "--out",
        str(folder),
        *options,
    ]


def _run_until(command, marker, skip=0):
    """Start `command` at a terminal and read its stage lines up to the `skip`-th
    line after the first one containing `marker`: no sleeping, no timing."""
    process, lines = start_in_terminal(command)
    seen = []
    for line in lines:
        seen.append(line)
        if any(marker in earlier for earlier in seen):
            if skip == 0:
                process.lines = lines
                return process, seen
            skip -= 1
    process.wait()
    raise AssertionError(f"{marker!r} never printed; got {seen}")


def _complete(folder):
    """The report at `folder` is whole: every file the manifest lists is there
    with its hash, and nothing else."""
    manifest = json.loads((folder / MANIFEST).read_text())
    files = {path.relative_to(folder).as_posix() for path in folder.rglob("*") if path.is_file()}
    assert files == set(manifest["files"]) | {MANIFEST}
    for name, entry in manifest["files"].items():
        assert hashlib.sha256((folder / name).read_bytes()).hexdigest() == entry["sha256"], name
    return manifest["files"]


@pytest.fixture(scope="module")
def rotor_report(tmp_path_factory):
    """A report of the rotor written by the command, as a user runs it."""
    folder = tmp_path_factory.mktemp("rotor") / "report"
    finished = subprocess.run(
        _command(ROTOR_DESIGN, folder), check=True, capture_output=True, text=True
    )
    assert finished.stderr == ""  # piped: no progress, nothing extra
    assert "report written to" in finished.stdout  # the result on stdout
    return folder


def test_progress_at_a_terminal(rotor_report, tmp_path):
    """At a terminal each stage ends in a line with its own duration."""
    process, lines = start_in_terminal(_command(ROTOR_DESIGN, _copy(rotor_report, tmp_path)))
    seen = list(lines)
    out = process.communicate(timeout=120)[0]
    assert process.returncode == 0 and "report written to" in out
    stages = [line for line in seen if line.startswith("workbench report: ")]
    assert any(
        line.startswith("workbench report: comparison: runs (7 designs): ") for line in stages
    ), seen
    assert all(re.search(r": \d+\.\d s$", line) for line in stages), stages


def _copy(report, tmp_path):
    folder = tmp_path / "report"
    shutil.copytree(report, folder)
    return folder


@pytest.mark.parametrize(
    ("signal_number", "status", "word"),
    [(signal.SIGINT, 130, "interrupted"), (signal.SIGTERM, 143, "terminated")],
)
def test_interrupt_mid_run(rotor_report, tmp_path, signal_number, status, word):
    """A real interrupt of a run at a printed stage: the folder keeps the
    earlier report, whole; no staging folder is left; one line, exit 130
    (SIGINT) or 143 (SIGTERM)."""
    folder = _copy(rotor_report, tmp_path)
    before = _numbers(folder)
    process, _ = _run_until(_command(ROTOR_DESIGN, folder), "workbench report: comparison")
    process.send_signal(signal_number)
    rest = [line for line in process.lines if line]
    process.wait(timeout=120)
    assert process.returncode == status, rest  # interrupted mid-run, not finished
    assert rest[-1] == f"workbench: {word} (nothing half-written)"
    assert _numbers(folder) == before
    assert sorted(path.name for path in tmp_path.iterdir()) == ["report"]


def test_sigkill_at_every_stage_leaves_a_whole_report(rotor_report, tmp_path):
    """SIGKILL at each progress line of a run (and a line or a random jitter
    after it): `--out` holds the earlier or the new report, whole; the next
    run leaves no staging folder beside it."""
    folder = _copy(rotor_report, tmp_path)
    earlier = _complete(folder)
    shuffle = random.Random(10)
    stages = [
        "comparison: designs",
        "comparison: runs",
        "frequency responses",
        "root loci",
        "writing",
    ]
    for stage in stages:
        process, _ = _run_until(
            _command(ROTOR_DESIGN, folder),
            f"workbench report: {stage}",
            skip=shuffle.choice([0, 0, 1]),
        )
        for _ in range(shuffle.randrange(0, 50_000)):  # a random extra moment, no sleep
            pass
        process.kill()
        process.wait()
        files = _complete(folder)
        assert files == earlier or set(files) == set(earlier), stage
    leftovers = [path.name for path in tmp_path.iterdir() if path.name != "report"]
    subprocess.run(_command(ROTOR_DESIGN, folder), check=True, capture_output=True)
    assert sorted(path.name for path in tmp_path.iterdir()) == ["report"], leftovers
    _complete(folder)


def test_user_files_survive_and_force_keeps_them(rotor_report, tmp_path, capsys):
    """An earlier report with the user's files in it: refused (one line, exit 2,
    nothing changed); with --force replaced, the user's files kept."""
    folder = _copy(rotor_report, tmp_path)
    (folder / "my_notes.txt").write_text("mine")
    (folder / "figures" / "annotated.png").write_bytes(b"mine")
    snapshot = {path: path.read_bytes() for path in folder.rglob("*") if path.is_file()}
    assert main(_command(ROTOR_DESIGN, folder)[3:]) == 2
    _, err = capsys.readouterr()
    assert err.count("\n") == 1 and "my_notes.txt" in err and "--force" in err
    assert {path: path.read_bytes() for path in folder.rglob("*") if path.is_file()} == snapshot
    assert main(_command(ROTOR_DESIGN, folder, "--force")[3:]) == 0
    assert (folder / "my_notes.txt").read_text() == "mine"
    assert (folder / "figures" / "annotated.png").read_bytes() == b"mine"
    assert (folder / "report.md").exists()


@pytest.mark.parametrize("case", ["missing parent", "a file", "foreign folder"])
def test_unwritable_out(tmp_path, capsys, case):
    if case == "missing parent":
        out = tmp_path / "no" / "such" / "report"
    elif case == "a file":
        out = tmp_path / "file.txt"
        out.write_text("mine")
    else:
        out = tmp_path / "mine"
        out.mkdir()
        (out / "notes.txt").write_text("mine")
    before = sorted(path.name for path in tmp_path.rglob("*"))
    status = main(["report", str(PAPER_DESIGN), "--out", str(out)])
    _, err = capsys.readouterr()
    assert status == 2
    assert err.count("\n") == 1 and err.startswith("workbench: error: --out")
    assert sorted(path.name for path in tmp_path.rglob("*")) == before


def test_bad_design_file(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text(PAPER_DESIGN.read_text().replace("limit = 0.5", "limit = 'big'", 1))
    out = tmp_path / "report"
    status = main(["report", str(bad), "--out", str(out)])
    _, err = capsys.readouterr()
    assert status == 2 and err.count("\n") == 1 and "actuators.T_theta1.limit" in err
    assert sorted(path.name for path in tmp_path.iterdir()) == ["bad.toml"]


MATRICES_DESIGN = """name = "two_rotors"
[plant]
model = "matrices"
m = [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 2.0, 0.0], [0.0, 0.0, 0.0, 2.0]]
g = [[0.0, 1.0, 0.0, 0.2], [-1.0, 0.0, 0.1, 0.0], [0.0, -0.1, 0.0, 0.5], [-0.2, 0.0, -0.5, 0.0]]
k = [[4.0, 0.0, 0.5, 0.0], [0.0, 4.0, 0.0, 0.5], [0.5, 0.0, 9.0, 0.0], [0.0, 0.5, 0.0, 9.0]]
[laws.p]
kind = "modal_damping"
rates = 0.4
[laws.r]
kind = "relay"
gains = 0.05
deadbands = 0.001
[simulation]
initial_state = [0.1, 0.0, 0.05, 0.0, 0.0, 0.0, 0.0, 0.0]
duration = 10.0
time_step = 0.01
[actuators.u1]
influence = { q1 = 1.0 }
[actuators.u2]
influence = { q3 = 1.0, q4 = 0.5 }
[comparison]
designed_modes = 1
"""


def test_report_of_a_matrices_plant_without_observer(tmp_path):
    """No spin rate, no observer, two actuators for four coordinates: the
    sections that need them are left out, the rest is there."""
    file = tmp_path / "two_rotors.toml"
    file.write_text(MATRICES_DESIGN)
    report = report_module.build_report(file)
    assert "campbell" not in report.figures and "locus_spin_rate" not in report.figures
    assert "locus_damping" in report.figures
    planes = [name for name in report.figures if name.startswith("phase_plane_")]
    assert len(planes) == 2  # the two slowest modes under the relay
    bodes = [name for name in report.figures if name.startswith("bode_")]
    assert [name.split("_")[1] for name in bodes] == ["u1", "u2"]  # one per actuator
    assert list(report.tables["comparison"].index) == [
        "modal_proportional",
        "modal_relay",
        "lqr",
        "pole_placement",
    ]


def _tiny_build(design, progress, timings=None):
    return _tiny_report()


def _tiny_report():
    tiny = report_module.Report(title="tiny")
    tiny.extend([Text("nothing")])
    return tiny


@pytest.mark.parametrize("name", [".", ".."])
def test_out_must_name_a_folder(tmp_path, monkeypatch, name):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(OutputError, match="name the output folder itself"):
        report_module.write_report(PAPER_DESIGN, name)


def test_out_symlink_refused(tmp_path):
    (tmp_path / "target").mkdir()
    (tmp_path / "link").symlink_to(tmp_path / "target")
    with pytest.raises(OutputError, match="symbolic link"):
        report_module.write_report(PAPER_DESIGN, tmp_path / "link")


def test_report_folder_has_the_umask_mode(tmp_path, monkeypatch):
    monkeypatch.setattr(report_module, "build_report", _tiny_build)
    report_module.write_report(PAPER_DESIGN, tmp_path / "r")
    umask = os.umask(0)
    os.umask(umask)
    assert (tmp_path / "r").stat().st_mode & 0o777 == 0o777 & ~umask


@pytest.mark.parametrize(
    ("argv", "stage"),
    [
        (["compare", str(ROTOR_DESIGN)], "workbench compare: comparison: runs (7 designs): "),
        (
            ["place", str(ROOT / "designs" / "dual_spin_panels.toml"), "--count", "4"],
            "workbench place: placement: greedy+swap, about 34,627 sets to evaluate (",
        ),
    ],
)
def test_compare_and_place_show_progress_only_at_a_terminal(argv, stage):
    """At a terminal the stages end in lines with their durations; piped, or
    with --quiet, stderr stays empty and stdout is the same table."""
    command = [sys.executable, "-m", "workbench", *argv]
    process, lines = start_in_terminal(command)
    seen = list(lines)
    out = process.communicate(timeout=300)[0]
    assert process.returncode == 0
    assert any(line.startswith(stage) and re.search(r": \d+\.\d s$", line) for line in seen), seen
    for extra in ([], ["--quiet"]):
        piped = subprocess.run(
            command + extra, capture_output=True, text=True, timeout=300, check=False
        )
        assert piped.returncode == 0 and piped.stderr == ""
        assert piped.stdout.splitlines()[0] == out.splitlines()[0]
    quiet, quiet_lines = start_in_terminal(command + ["--quiet"])
    assert [line for line in quiet_lines if line] == []
    quiet.communicate(timeout=300)


def test_long_name_lists_read_without_nested_parentheses():
    """The plant's coordinates and the actuators are listed in parentheses in
    the report's sentences: a long list ends 'and N more', not '(N in all)'."""
    from workbench.report.sections import _names

    assert _names([f"q{i}" for i in range(1, 29)]) == "q1, q2, q3, q4, q5, q6, q7, q8 and 20 more"
    assert _names(["a", "b"]) == "a, b"


def _files(folder):
    return {
        path.relative_to(folder).as_posix(): path.read_bytes()
        for path in sorted(folder.rglob("*"))
        if path.is_file()
    }


def test_the_figure_helper_writes_what_this_process_alone_would(built, tmp_path, monkeypatch):
    """The figures drawn half in a forked helper are the bytes drawn here,
    and a helper that dies after one figure leaves the rest to this process."""
    import pickle

    import workbench.report.render as render
    from workbench.progress import QUIET

    frozen = pickle.dumps(built[1])  # each write draws figures never drawn before

    def fresh():
        return pickle.loads(frozen)

    report = fresh()
    monkeypatch.setattr(render.os, "cpu_count", lambda: 2)
    # pytest-xdist's own threads would keep the helper away (a fork beside threads)
    monkeypatch.setattr(render.threading, "enumerate", lambda: [render.threading.main_thread()])
    folders = {name: tmp_path / name for name in ("helper", "alone", "dying")}
    for folder in folders.values():
        folder.mkdir()
    forked = []
    original = render._figure_helper
    monkeypatch.setattr(
        render, "_figure_helper", lambda *a: forked.append(original(*a)) or forked[-1]
    )
    render.write_folder(report, folders["helper"], QUIET)
    assert forked[-1] is not None  # a helper drew half of them
    monkeypatch.setattr(render, "_figure_helper", lambda *a: None)
    render.write_folder(fresh(), folders["alone"], QUIET)

    def dying(connection, figures, names):
        connection.send((names[0], *render._figure_files(*figures[names[0]])))
        os._exit(1)  # the helper dies mid-way, without a word

    monkeypatch.setattr(render, "_figure_helper", original)
    monkeypatch.setattr(render, "_draw_for", dying)
    render.write_folder(fresh(), folders["dying"], QUIET)
    alone = _files(folders["alone"])
    assert len([name for name in alone if name.endswith(".png")]) == len(report.figures) >= 4
    assert _files(folders["helper"]) == alone
    assert _files(folders["dying"]) == alone


def test_no_figure_helper_beside_other_threads(built, monkeypatch):
    """A fork beside other threads (a Dask client's, a notebook's) could
    deadlock in the child: the figures are then all drawn in this process."""
    import threading

    import workbench.report.render as render

    monkeypatch.setattr(render.os, "cpu_count", lambda: 2)
    release = threading.Event()
    other = threading.Thread(target=release.wait, daemon=True)
    other.start()
    try:
        assert render._figure_helper(built[1].figures, list(built[1].figures)) is None
    finally:
        release.set()
        other.join()
