"""Relay control through the sampled observer: exact route against python-control.

The sampled-data loop of Sec. VII.D: continuous plant, relay on the
observed eta_hat, observer discretized exactly (zero-order hold) at
dt = 0.001 s. Times in one run:

- ``exact``: `workbench.simulate(..., method="exact")`, the plant advanced
  exactly between samples by its 2 x 2 pair exponentials under the held
  forces, the observer by its sampled matrices;
- ``python-control``: `control.input_output_response` on the discrete
  `control.interconnect` of the same blocks (python-control's own ZOH of
  the plant);

for the paper's case over 30 s and a seeded synthetic 200-mode gyroscopic
plant over 3 s (its observer placed by the Sylvester method:
`control.place` takes minutes beyond ~50 modes), with the largest
difference between the two routes' modal states (relative to their
largest value).

Run:  python benchmarks/observer_loop.py
"""

import argparse
import time
from functools import partial
from pathlib import Path

import numpy as np

from workbench import (
    GyroscopicSystem,
    RelayControl,
    closed_loop,
    design_observer,
    load_design,
    modal_analysis,
    simulate,
)

ROOT = Path(__file__).resolve().parents[1]
DT = 0.001


def paper_case():
    design = load_design(ROOT / "designs" / "dual_spin_1979.toml")
    modes = design.modes()
    observer = design.design_observer(modes)
    loop = closed_loop(modes, design.law("relay", modes), observer=observer, dt=DT)
    return "paper (n = 8), 30 s", loop, design.simulation.initial_state, 30.0


def synthetic_case(n=200, seed=200):
    rng = np.random.default_rng(seed)
    a, b, c = (rng.standard_normal((n, n)) for _ in range(3))
    system = GyroscopicSystem(
        a @ a.T / n + np.eye(n), (c - c.T) / np.sqrt(n), b @ b.T / n + np.eye(n)
    )
    modes = modal_analysis(system)
    poles = [complex(-1.0, s * 1.05 * w) for w in modes.frequencies for s in (1, -1)]
    observer = design_observer(modes, system.coordinates, poles, method="sylvester")
    law = RelayControl.from_frequency_squared(0.002, 1e-3, modes.frequencies)
    x0 = np.zeros(2 * n)
    x0[:n] = 1e-2 * rng.standard_normal(n)
    return f"synthetic (n = {n}), 3 s", closed_loop(modes, law, observer=observer, dt=DT), x0, 3.0


def timed(function):
    start = time.perf_counter()
    value = function()
    return time.perf_counter() - start, value


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--modes", type=int, default=200, help="size of the synthetic plant")
    args = parser.parse_args(argv)
    print(
        f"{'case':28s} {'steps':>6s} {'exact [s]':>10s} {'python-control [s]':>19s} "
        f"{'ratio':>7s} {'max |w_pc - w_exact| / max |w|':>31s}"
    )
    for name, loop, x0, duration in (paper_case(), synthetic_case(args.modes)):
        timepts = np.arange(int(round(duration / DT)) + 1) * DT
        exact_time, exact = timed(partial(simulate, loop, x0, timepts, method="exact"))
        numeric_time, numeric = timed(partial(simulate, loop, x0, timepts, method="python-control"))
        difference = np.abs(numeric.w - exact.w).max() / np.abs(exact.w).max()
        print(
            f"{name:28s} {timepts.size - 1:6d} {exact_time:10.3f} {numeric_time:19.3f} "
            f"{numeric_time / exact_time:7.1f} {difference:31.1e}",
            flush=True,
        )


if __name__ == "__main__":
    main()
