"""`workbench report`: structure, data behind every table and figure,
determinism, the atomic write and bad input."""

import json
import re
import signal
import subprocess
import sys
import time

import pandas as pd
import pytest

from conftest import PAPER_DESIGN
from workbench import report as report_module
from workbench.cli import main

SECTIONS = ["The plant and its modes", "The designs", "Time responses", "Phase planes",
            "Root loci", "Comparison", "Design cost", "The paper's misprints found on the way"]


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    folder = tmp_path_factory.mktemp("reports") / "report"
    status = main(["report", str(PAPER_DESIGN), "--out", str(folder)])
    assert status == 0
    return folder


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
    assert len(re.findall(r"^\*Figure \d+: .+\(data/figure_\w+\.csv\)\*$", markdown,
                          flags=re.MULTILINE)) == len(figures)
    tables = re.findall(r"^\*Table \d+: .+\(data/(\w+)\.csv\)\*$", markdown, flags=re.MULTILINE)
    assert len(tables) >= 10
    for name in tables:
        assert (written / "data" / f"{name}.csv").exists()
    for name in ("lqr", "pole_placement", "modal_proportional"):
        assert f"Closed-loop poles of {name}" in markdown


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
    for design in ("lqr", "modal_relay"):
        energy = data.loc[design, "control energy"]
        assert f"{energy:.5g}" in markdown
        assert summary["designs"][design]["control energy"] == pytest.approx(energy, rel=1e-12)
    assert summary["frequencies"][0] == pytest.approx(1.669418, rel=1e-6)


def _numbers(folder):
    data = {path.name: path.read_text() for path in sorted((folder / "data").glob("*.csv"))
            if path.name != "design_cost.csv"}  # timings: the only run-dependent numbers
    summary = json.loads((folder / "summary.json").read_text())
    summary.pop("timings")
    return data, summary


def test_same_design_same_numbers(written, tmp_path):
    again = tmp_path / "again"
    report_module.write_report(PAPER_DESIGN, again)
    assert _numbers(again) == _numbers(written)


def test_interrupted_run_leaves_the_earlier_report(written, tmp_path, monkeypatch):
    folder = tmp_path / "report"
    report_module.write_report(PAPER_DESIGN, folder)
    before = _numbers(folder)
    stamp = (folder / "summary.json").stat().st_mtime_ns
    calls = []

    def interrupted(figure):
        calls.append(figure)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return b"png"

    monkeypatch.setattr(report_module, "_figure_png", interrupted)
    with pytest.raises(KeyboardInterrupt):
        report_module.write_report(PAPER_DESIGN, folder)
    assert _numbers(folder) == before
    assert (folder / "summary.json").stat().st_mtime_ns == stamp
    assert sorted(path.name for path in tmp_path.iterdir()) == ["report"]  # nothing left over


def test_sigint_mid_run(tmp_path):
    """A real interrupt of the command: the folder holds the earlier report,
    whole, or the new one, whole; no staging folder is left."""
    folder = tmp_path / "report"
    command = [sys.executable, "-m", "workbench", "report", str(PAPER_DESIGN), "--out", str(folder)]
    subprocess.run(command, check=True, capture_output=True)
    before = _numbers(folder)
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    time.sleep(2.5)
    process.send_signal(signal.SIGINT)
    process.communicate(timeout=60)
    assert _numbers(folder) == before
    assert sorted(path.name for path in tmp_path.iterdir()) == ["report"]


def test_progress_on_stderr(written, tmp_path, capsys):
    status = main(["report", str(PAPER_DESIGN), "--out", str(tmp_path / "r")])
    out, err = capsys.readouterr()
    assert status == 0
    assert "workbench report: comparison" in err and "writing" in err
    assert "report written to" in out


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
