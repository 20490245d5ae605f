"""Design cost of modal against coupled control as the order grows.

Synthetic gyroscopic plants, n in {8, 50, 100, 250, 500}, one actuator per
coordinate and a velocity sensor on every coordinate. Timed in one run:

- modal route: `modal_analysis` + the per-mode gains (`ModalDamping`) + the
  least-squares allocation through the actuators + the decoupled observer
  (`design_observer`, Sylvester placement);
- coupled routes on the 2n-state plant: `control.lqr`; `control.place` for the
  state feedback (at the modal law's poles) plus `control.place` for a coupled
  observer (at the modal observer's poles).

`control.place` (YT) runs in a child process with a time budget: beyond
some order it does not finish in minutes, and the table says so instead of
waiting. Run: ``python benchmarks/design_cost.py [--budget SECONDS]``.
"""

import argparse
import multiprocessing
import time

import control
import numpy as np

from workbench import Actuators, GyroscopicSystem, ModalDamping, design_observer, modal_analysis

ORDERS = (8, 50, 100, 250, 500)


def synthetic_plant(n, seed=0):
    rng = np.random.default_rng(seed)

    def spd(condition):
        q, _ = np.linalg.qr(rng.standard_normal((n, n)))
        return (q * np.geomspace(1.0, condition, n)) @ q.T

    c = rng.standard_normal((n, n))
    return GyroscopicSystem(spd(10.0), (c - c.T) / np.sqrt(2 * n), spd(100.0))


def modal_route(system, actuators):
    """Seconds for (modal analysis + gains + allocation, decoupled observer)."""
    start = time.perf_counter()
    modes = modal_analysis(system)
    law = ModalDamping(0.4)
    law.gain(modes.n)
    np.linalg.pinv(actuators.modal_influence(modes))
    middle = time.perf_counter()
    poles = [complex(-1.0, s * w) for w in modes.frequencies for s in (1, -1)]
    observer = design_observer(modes, system.coordinates, poles, method="sylvester")
    end = time.perf_counter()
    return (middle - start, end - middle), observer.max_pole_error, modes, law


def _place_job(a, b, c, feedback_poles, observer_poles, queue):
    start = time.perf_counter()
    gain = control.place(a, b, feedback_poles)
    observer = control.place(a.T, c.T, observer_poles).T
    elapsed = time.perf_counter() - start
    error = max(np.abs(np.sort_complex(np.linalg.eigvals(a - b @ gain))
                       - np.sort_complex(feedback_poles)).max(),
                np.abs(np.sort_complex(np.linalg.eigvals(a - observer @ c))
                       - np.sort_complex(observer_poles)).max())
    queue.put((elapsed, float(error)))


def timed_place(a, b, c, feedback_poles, observer_poles, budget):
    queue = multiprocessing.Queue()
    child = multiprocessing.Process(target=_place_job,
                                    args=(a, b, c, feedback_poles, observer_poles, queue))
    child.start()
    child.join(budget)
    if child.is_alive():
        child.terminate()
        child.join()
        return None, None
    return queue.get()


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--budget", type=float, default=60.0,
                        help="seconds allowed for control.place at each order (default 60)")
    parser.add_argument("--orders", type=int, nargs="+", default=list(ORDERS))
    args = parser.parse_args()
    print("| n | states | modal analysis + gains [s] | modal observer [s] | modal route [s] | "
          "control.lqr [s] | lqr / modal gains | control.place + observer [s] | "
          "place / modal route | modal observer pole error |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    place_gave_up = False
    for n in args.orders:
        system = synthetic_plant(n)
        actuators = Actuators([f"u{i}" for i in range(n)], np.eye(n))
        (gains_time, observer_time), observer_error, modes, law = modal_route(system, actuators)
        modal_time = gains_time + observer_time
        a, _ = system.state_matrices("Q")
        b = actuators.input_matrix(system)
        start = time.perf_counter()
        control.lqr(a, b, system.M, np.eye(n))
        lqr_time = time.perf_counter() - start
        if place_gave_up:
            place_cell = ratio_cell = "not run"
        else:
            c = np.eye(2 * n)[:n]
            observer_poles = [complex(-1.0, s * w) for w in modes.frequencies for s in (1, -1)]
            place_time, _ = timed_place(a, b, c, law.poles(modes.frequencies), observer_poles,
                                        args.budget)
            if place_time is None:
                place_gave_up = True
                place_cell, ratio_cell = f"> {args.budget:g} (stopped)", f"> {args.budget / modal_time:.0f}"
            else:
                place_cell, ratio_cell = f"{place_time:.3f}", f"{place_time / modal_time:.1f}"
        print(f"| {n} | {2 * n} | {gains_time:.3f} | {observer_time:.3f} | {modal_time:.3f} | "
              f"{lqr_time:.3f} | {lqr_time / gains_time:.1f} | {place_cell} | {ratio_cell} | "
              f"{observer_error:.1e} |", flush=True)


if __name__ == "__main__":
    main()
