"""The paper's relay case over 30 s: the exact route against python-control.

Times in one run, from the design file's initial state, on the same 3001
output points:

- ``exact``: `workbench.simulate(..., method="exact")`, everything included
  (event-by-event closed form with Filippov slides, evaluation at the
  output times, x = P w, metrics);
- `control.input_output_response` on the same interconnected loop with
  its defaults (RK45, rtol 1e-3, atol 1e-6), with LSODA at its defaults,
  with the workbench's setting (RK45, max_step 0.01 s) and with a finer
  step (RK45, max_step 0.002 s);

and prints each route's time, the ratio to the exact route, the largest
deviation of the modal state from the exact solution over the run and at
the final time, in units of the deadband d = 0.001.

Run:  python benchmarks/relay_simulation.py [--design designs/dual_spin_1979.toml]
"""

import argparse
import time
from pathlib import Path

import control
import numpy as np

from workbench import load_design, simulate

ROOT = Path(__file__).resolve().parents[1]

SETTINGS = {
    "python-control defaults (RK45)": {},
    "LSODA defaults": {"solve_ivp_method": "LSODA"},
    "RK45 max_step 0.01 (workbench)": {"solve_ivp_kwargs": {"max_step": 1e-2}},
    "RK45 max_step 0.002": {"solve_ivp_kwargs": {"max_step": 2e-3}},
}


def best_time(function, repeats):
    best, value = np.inf, None
    for _ in range(repeats):
        start = time.perf_counter()
        value = function()
        best = min(best, time.perf_counter() - start)
    return best, value


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--design", default=str(ROOT / "designs" / "dual_spin_1979.toml"))
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args(argv)
    design = load_design(args.design)
    spec = design.simulation
    loop = design.closed_loop("relay")
    timepts = spec.timepts()
    deadband = float(np.max(loop.law.deadbands_for(loop.modes.n)))
    exact_time, reference = best_time(
        lambda: simulate(loop, spec.initial_state, timepts, method="exact"), args.repeats
    )
    w0 = loop.initial_state(spec.initial_state)
    n2 = 2 * loop.modes.n
    print(
        f"{design.name}: relay, {timepts[0]:g}-{timepts[-1]:g} s, {timepts.size} output points, "
        f"deadband d = {deadband:g}"
    )
    print(
        f"{'route':34s} {'time [s]':>9s} {'/ exact':>9s} {'max |w - exact| / d':>20s} "
        f"{'final |w - exact| / d':>22s}"
    )
    print(f"{'exact (workbench)':34s} {exact_time:9.4f} {1.0:9.1f} {0.0:20.2e} {0.0:22.2e}")
    for name, options in SETTINGS.items():
        elapsed, response = best_time(
            lambda options=options: control.input_output_response(
                loop.system, timepts, 0.0, w0, **options
            ),
            1,
        )
        w = np.atleast_2d(response.outputs)[:n2]
        deviation = np.abs(w - reference.w)
        print(
            f"{name:34s} {elapsed:9.3f} {elapsed / exact_time:9.0f} "
            f"{deviation.max() / deadband:20.2e} {deviation[:, -1].max() / deadband:22.2e}",
            flush=True,
        )


if __name__ == "__main__":
    main()
