"""An earlier commit's tree beside this checkout, for "old route vs new" benchmarks.

`export` extracts a commit with ``git archive`` into a folder and compiles
its modules (as ``pip install`` would), so that neither route pays for
compiling at start-up; `environment` is the environment a subprocess
imports that tree's workbench with.
"""

import compileall
import os
import subprocess
import tarfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: The commit before the block-advanced loops (issue 30): the per-sample routes.
BASELINE = "578ca9d"


def export(ref, folder):
    """The tree of commit `ref` in ``folder/tree``, its modules compiled; both
    checkouts compiled alike (this one's too)."""
    archive = Path(folder, "tree.tar")
    with archive.open("wb") as out:
        subprocess.run(["git", "-C", str(ROOT), "archive", ref], stdout=out, check=True)
    tree = Path(folder, "tree")
    with tarfile.open(archive) as tar:
        tar.extractall(tree, filter="data")
    for root in (tree, ROOT):
        compileall.compile_dir(root / "workbench", quiet=1)
    return tree


def environment(tree):
    """``os.environ`` with `tree`'s workbench first on the path."""
    return {**os.environ, "PYTHONPATH": str(tree)}
