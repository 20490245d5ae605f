"""The command line: modes and calibrate, text and JSON, and bad input."""

import json
import re
import signal
import subprocess
import sys

import numpy as np
import pytest
from conftest import PAPER_DESIGN, ROOT, default_signals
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
    result = subprocess.run(
        [sys.executable, "-m", "workbench", "modes", str(PAPER_DESIGN), "--json"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    assert len(json.loads(result.stdout)["frequencies"]) == 8
    result = subprocess.run(
        [sys.executable, "-m", "workbench", "modes", str(tmp_path / "x.toml")],
        capture_output=True,
        text=True,
        check=False,
    )
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert result.stderr.strip().startswith("workbench: error:")


def test_simulate_writes_the_figures_and_prints_json(capsys, tmp_path):
    status, out, err = run(
        capsys, "simulate", PAPER_DESIGN, "--law", "relay", "--out", tmp_path, "--json"
    )
    assert status == 0, err
    record = json.loads(out)
    assert record["law"] == "relay" and record["t_final"] == 30.0
    assert len(record["w_initial"]) == 16 and len(record["w_final"]) == 16
    assert [m["mode"] for m in record["modes"]] == list(range(1, 9))
    assert all(m["time_in_band"] < 3.0 for m in record["modes"][:5])
    assert record["modes"][0]["switches"] >= 1 and 0 < record["realizability"] < 1
    written = sorted(p.name for p in tmp_path.iterdir())
    assert written == [
        ".workbench-manifest.json",
        "relay_events.csv",
        "relay_metrics.csv",
        "relay_phase_plane_1.png",
        "relay_phase_plane_3.png",
        "relay_theta2_dot.png",
        "relay_zeta1.png",
    ]
    assert all((tmp_path / name).stat().st_size > 1000 for name in written if name.endswith(".png"))
    status, out, _ = run(capsys, "simulate", PAPER_DESIGN, "--law", "proportional")
    assert status == 0 and "proportional law, exact route" in out


def test_simulate_unknown_law_is_an_error(capsys):
    status, out, err = run(capsys, "simulate", PAPER_DESIGN, "--law", "bang")
    assert status == 2 and out == ""
    assert "no law 'bang' in [laws] (known: proportional, relay)" in err


def test_ctrl_c_during_start_up_is_one_line(tmp_path):
    """SIGINT while python-control and matplotlib are being imported: the
    interpreter's own import-time lines (``-X importtime``) are the marker;
    the command prints one line and exits 130, no traceback."""
    command = [
        sys.executable,
        "-X",
        "importtime",
        "-m",
        "workbench",
        "report",
        str(PAPER_DESIGN),
        "--out",
        str(tmp_path / "report"),
    ]
    process = subprocess.Popen(
        command,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=default_signals,
    )
    for line in process.stderr:
        if re.search(r"\|\s*numpy$", line):  # numpy is in; scipy, control, matplotlib to come
            process.send_signal(signal.SIGINT)
            break
    _, rest = process.communicate(timeout=120)
    assert process.returncode == 130, rest
    lines = [line for line in rest.splitlines() if not line.startswith("import time:")]
    assert lines == ["workbench: interrupted (nothing half-written)"]
    assert not (tmp_path / "report").exists()


def test_help_does_not_import_the_numerical_stack():
    """``workbench --help`` and argument errors stay in the standard library."""
    code = (
        "import sys, workbench.cli as cli\n"
        "try:\n    cli.main(['--help'])\nexcept SystemExit:\n    pass\n"
        "print(sorted(name for name in ('numpy', 'control', 'matplotlib', 'pandas') "
        "if name in sys.modules))"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    )
    assert result.stdout.strip().splitlines()[-1] == "[]"


def test_a_modal_analysis_imports_neither_python_control_nor_matplotlib():
    """``workbench modes`` reads the design and analyses the plant: no
    python-control (nor, through it, scipy.signal and matplotlib.pyplot)."""
    absent = ("control", "scipy.signal", "matplotlib")
    code = (
        "import sys, contextlib, io, workbench.cli as cli\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    cli.main(['modes', 'designs/oscillator.toml'])\n"
        f"print(sorted(name for name in {absent!r} if name in sys.modules))"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT
    )
    assert result.stdout.strip().splitlines()[-1] == "[]"


def test_every_option_of_simulate_says_what_it_does(capsys):
    """``workbench simulate --help`` explains each option, ``--method`` included."""
    with pytest.raises(SystemExit):
        main(["simulate", "--help"])
    text = capsys.readouterr().out
    method = text[text.rindex("--method {") :].split("\n  --")[0]  # the option, not the usage
    assert "exact" in method and "python-control:" in method and "input_output_response" in method
