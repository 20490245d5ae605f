"""Shared fixtures and system generators for the tests."""

import os

if os.environ.get("PYTEST_XDIST_WORKER"):  # before numpy and scipy load OpenBLAS
    # The suite runs on as many workers as cores (pyproject.toml): one BLAS
    # thread each, so that the workers' BLAS threads do not compete for the cores.
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from pathlib import Path

import numpy as np
import pytest
from scipy.linalg import block_diag

ROOT = Path(__file__).resolve().parents[1]
PAPER_DESIGN = ROOT / "designs" / "dual_spin_1979.toml"


@pytest.fixture(scope="session")
def paper_report(tmp_path_factory):
    """The paper's report, written once for the session: ``(folder, Report)``."""
    from workbench.report import write_report

    folder = tmp_path_factory.mktemp("paper_report") / "report"
    return folder, write_report(PAPER_DESIGN, folder)


@pytest.fixture
def rng():
    return np.random.default_rng(0)


def random_spd(rng, n, condition=10.0):
    """Random symmetric positive definite matrix with a given condition."""
    q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    eigenvalues = np.geomspace(1.0, condition, n)
    return (q * eigenvalues) @ q.T


def random_skew(rng, n, scale=1.0):
    c = rng.standard_normal((n, n))
    return scale * (c - c.T) / np.sqrt(2 * n)


def random_gyroscopic(rng, n, gyroscopic_scale=1.0, condition=10.0):
    """(m, g, k) with m, k SPD and a skew g of comparable size."""
    return (
        random_spd(rng, n, condition),
        random_skew(rng, n, gyroscopic_scale),
        random_spd(rng, n, condition),
    )


def rotor_block(inertia, momentum, stiffness):
    """2-DOF isotropic spinning rotor: m = J I, g = h i, k = kappa I."""
    return (
        inertia * np.eye(2),
        momentum * np.array([[0.0, 1.0], [-1.0, 0.0]]),
        stiffness * np.eye(2),
    )


def rotor_frequencies(inertia, momentum, stiffness):
    """Closed form: J w^2 -+ h w - kappa = 0, the two positive roots."""
    root = np.sqrt(momentum**2 + 4.0 * inertia * stiffness)
    return np.array(
        [(root - abs(momentum)) / (2 * inertia), (root + abs(momentum)) / (2 * inertia)]
    )


def block_diagonal(blocks):
    """Assemble (m, g, k) triples into one block-diagonal triple."""
    return tuple(block_diag(*[b[i] for b in blocks]) for i in range(3))


def congruence(matrices, transform):
    """(T^T m T, T^T g T, T^T k T): the same system in coordinates q = T q'."""
    return tuple(transform.T @ a @ transform for a in matrices)


def default_signals():
    """For ``preexec_fn``: the child gets the default SIGINT and SIGTERM
    actions, whatever the test runner inherited (a shell's background job
    ignores SIGINT, and Python keeps an ignored SIGINT ignored)."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def start_in_terminal(command):
    """Start `command` with its stderr on a pseudo-terminal (so that it shows
    its progress, as for a user at a terminal), stdout on a pipe; returns the
    process and an iterator over the lines it writes to stderr."""
    import os
    import pty
    import subprocess

    master, slave = pty.openpty()
    process = subprocess.Popen(
        command, stdout=subprocess.PIPE, stderr=slave, text=True, preexec_fn=default_signals
    )
    os.close(slave)

    def lines():
        buffer = b""
        while True:
            try:
                chunk = os.read(master, 4096)
            except OSError:  # EIO: the terminal's other side closed
                chunk = b""
            if not chunk:
                break
            buffer += chunk
            while b"\n" in buffer:
                line, buffer = buffer.split(b"\n", 1)
                yield line.decode(errors="replace").rstrip("\r").split("\r")[-1].strip()
        os.close(master)

    return process, lines()
