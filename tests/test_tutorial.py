"""docs/tutorial.md runs: its python blocks, in order, in one namespace."""

import os
import re

from conftest import ROOT


def test_tutorial_code_runs(tmp_path, monkeypatch):
    text = (ROOT / "docs" / "tutorial.md").read_text(encoding="utf-8")
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.DOTALL)
    assert len(blocks) >= 6
    # run from a copy of the layout the tutorial assumes: designs/ beside the cwd
    os.symlink(ROOT / "designs", tmp_path / "designs")
    monkeypatch.chdir(tmp_path)
    namespace = {}
    for number, block in enumerate(blocks, 1):
        exec(compile(block, f"tutorial block {number}", "exec"), namespace)  # noqa: S102
    assert (tmp_path / "report" / "report.html").exists()
    assert (tmp_path / "phase_plane_3.png").exists()
