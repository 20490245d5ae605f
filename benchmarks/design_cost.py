"""Design cost of modal against coupled control as the order grows.

Synthetic gyroscopic plants, n in {8, 50, 100, 250, 500}, one actuator per
coordinate and a velocity sensor on every coordinate. Timed in one run:

- modal route: `modal_analysis` + the per-mode gains (`ModalDamping`) + the
  least-squares allocation through the actuators + the decoupled observer
  (`design_observer`, Sylvester placement);
- coupled routes on the 2n-state plant: `control.lqr`; `control.place` for the
  state feedback (at the modal law's poles) plus `control.place` for a coupled
  observer (at the modal observer's poles).

Quick timings are the best of three runs. `control.place` (YT) runs in a
child process with a time budget: beyond
some order it does not finish in minutes, and the table says so instead of
waiting. Run: ``python benchmarks/design_cost.py [--budget SECONDS]``.
"""

import argparse
import multiprocessing
import time

import control
import numpy as np

from workbench import Actuators
from workbench.analysis.cost import time_lqr, time_modal_route
from workbench.plant.synthetic import random_system

ORDERS = (8, 50, 100, 250, 500)


def _place_job(a, b, c, feedback_poles, observer_poles, queue):
    start = time.perf_counter()
    gain = control.place(a, b, feedback_poles)
    observer = control.place(a.T, c.T, observer_poles).T
    elapsed = time.perf_counter() - start
    error = max(
        np.abs(
            np.sort_complex(np.linalg.eigvals(a - b @ gain)) - np.sort_complex(feedback_poles)
        ).max(),
        np.abs(
            np.sort_complex(np.linalg.eigvals(a - observer @ c)) - np.sort_complex(observer_poles)
        ).max(),
    )
    queue.put((elapsed, float(error)))


def timed_place(a, b, c, feedback_poles, observer_poles, budget):
    queue = multiprocessing.Queue()
    child = multiprocessing.Process(
        target=_place_job, args=(a, b, c, feedback_poles, observer_poles, queue)
    )
    child.start()
    child.join(budget)
    if child.is_alive():
        child.terminate()
        child.join()
        return None, None
    return queue.get()


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--budget",
        type=float,
        default=60.0,
        help="seconds allowed for control.place at each order (default 60)",
    )
    parser.add_argument("--orders", type=int, nargs="+", default=list(ORDERS))
    args = parser.parse_args()
    print(
        "| n | states | modal analysis + gains [s] | modal observer [s] | modal route [s] | "
        "control.lqr [s] | lqr / modal gains | control.place + observer [s] | "
        "place / modal route | modal observer pole error |"
    )
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    place_gave_up = False
    for n in args.orders:
        system = random_system(n)
        actuators = Actuators([f"u{i}" for i in range(n)], np.eye(n))
        # best of three for the quick ones: single short timings are noisy
        runs = [time_modal_route(system, actuators)]
        while len(runs) < 3 and sum(runs[-1][:2]) < 2.0:
            runs.append(time_modal_route(system, actuators))
        gains_time = min(run[0] for run in runs)
        observer_time = min(run[1] for run in runs)
        _, _, observer_error, modes, law = runs[0]
        modal_time = gains_time + observer_time
        lqr_times = [time_lqr(system, actuators)]
        while len(lqr_times) < 3 and lqr_times[-1] < 2.0:
            lqr_times.append(time_lqr(system, actuators))
        lqr_time = min(lqr_times)
        a, _ = system.state_matrices("Q")
        b = actuators.input_matrix(system)
        if place_gave_up:
            place_cell = ratio_cell = "not run"
        else:
            c = np.eye(2 * n)[:n]
            observer_poles = [complex(-1.0, s * w) for w in modes.frequencies for s in (1, -1)]
            place_time, _ = timed_place(
                a, b, c, law.poles(modes.frequencies), observer_poles, args.budget
            )
            if place_time is None:
                place_gave_up = True
                place_cell, ratio_cell = (
                    f"> {args.budget:g} (stopped)",
                    f"> {args.budget / modal_time:.0f}",
                )
            else:
                place_cell, ratio_cell = f"{place_time:.3f}", f"{place_time / modal_time:.1f}"
        print(
            f"| {n} | {2 * n} | {gains_time:.3f} | {observer_time:.3f} | {modal_time:.3f} | "
            f"{lqr_time:.3f} | {lqr_time / gains_time:.1f} | {place_cell} | {ratio_cell} | "
            f"{observer_error:.1e} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
