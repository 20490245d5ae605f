"""The command line: modes and calibrate, text and JSON, and bad input."""

import json
import subprocess
import sys

import numpy as np
import pytest

from conftest import PAPER_DESIGN
from test_spacecraft import PAPER_FREQUENCIES
from workbench.cli import main


def run(capsys, *argv):
    status = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return status, out, err


def test_modes_json_reports_the_paper(capsys):
    status, out, err = run(capsys, "modes", PAPER_DESIGN, "--json")
    assert status == 0 and err == ""
    record = json.loads(out)
    assert set(record) >= {"spin_rate", "frequencies", "orthonormality_residual"}
    assert record["spin_rate"] == pytest.approx(6.279995832, rel=1e-12)
    np.testing.assert_allclose(record["frequencies"], PAPER_FREQUENCIES, rtol=1e-5)
    assert record["orthonormality_residual"] <= 1e-10


def test_modes_table(capsys):
    status, out, _ = run(capsys, "modes", PAPER_DESIGN)
    assert status == 0
    assert "dual_spin_1979: 8 modes (gyroscopic route), spin rate 6.279995832 rad/s" in out
    assert "frequency [rad/s]" in out and "1.669418" in out and "19.583472" in out


def test_calibrate(capsys):
    status, out, _ = run(capsys, "calibrate", PAPER_DESIGN)
    assert status == 0 and "fitted spin_rate = 6.27999583" in out
    status, out, _ = run(capsys, "calibrate", PAPER_DESIGN, "--json")
    record = json.loads(out)
    assert record["parameters"]["spin_rate"] == pytest.approx(6.279995832, rel=1e-9)
    assert record["max_relative_residual"] < 1e-5


def test_bad_design_is_one_line_and_status_2(capsys, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("name = 'x'\n[plant]\nmodel = 'dual_spin'\nspin_rate = 'fast'\n")
    for argv in (("modes", bad), ("modes", tmp_path / "missing.toml"), ("calibrate", bad)):
        status, out, err = run(capsys, *argv)
        assert status == 2 and out == ""
        assert err.startswith("workbench: error: ") and err.count("\n") == 1


def test_console_entry_point_as_a_subprocess(tmp_path):
    result = subprocess.run([sys.executable, "-m", "workbench", "modes", str(PAPER_DESIGN), "--json"],
                            capture_output=True, text=True, check=False)
    assert result.returncode == 0, result.stderr
    assert len(json.loads(result.stdout)["frequencies"]) == 8
    result = subprocess.run([sys.executable, "-m", "workbench", "modes", str(tmp_path / "x.toml")],
                            capture_output=True, text=True, check=False)
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert result.stderr.strip().startswith("workbench: error:")
