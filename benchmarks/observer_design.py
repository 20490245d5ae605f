"""Observer and coupled placement cost: the structured modal route against the old ones.

Part 1, the decoupled observer (`design_observer`) on synthetic gyroscopic
plants (`random_system(n)`, a velocity sensor on every coordinate) at the
paper's pole pattern scaled: the paper's observer poles
(designs/dual_spin_1979.toml ``[observer]``) are ``re_k -+ i f_k w_k`` with
``w_k`` its eight modal frequencies (``re_k = -1``, ``f_k`` = 1.087, 1.045,
1.024, 1.057, 1.037, 1.003, 1.004, 1.001); mode r of the synthetic plant
gets ``re_k -+ i f_k w_r`` with ``k = r mod 8``. Timed in one run, best of
several where short:

- the default (``method="auto"``: YT up to 10 modes, beyond ``modal``,
  `gains.modal_gain`, each pair assigned to a mode, the achieved poles from
  `numpy.linalg.eigvals` up to 200 states and from the similarity check
  beyond); the modal placement's two parts (placement, check) apart;
- ``sylvester``: the old O(n^3) route (random free parameter, scipy's
  Bartels-Stewart solver, eigvals check);
- ``place``: `control.place` (YT), in a child process with a time budget,
  not attempted at larger orders once it fails.

Accuracy: the largest ``|achieved - requested| / |requested|`` the design
reports, the same from `numpy.linalg.eigvals` of its ``A0`` (outside the
timing: the second route), and the similarity check's certified bound
relative to the smallest pole.

Part 2, `workbench compare` on a 40-DOF spinning chain (20 masses of
`spinning_chain`, the three actuators and five velocity sensors of
designs/spinning_chain.toml, observer poles ``-1 -+ 1.05 i w_r``), written
to a temporary folder: the comparison's wall time in-process with the
placements' share (`design_observer`, `design_coupled_observer`,
`design_pole_placement`, `design_lqr`), each placement also by its old route
(``method="place"``), the comparison again with those old routes, and the
command's wall time in a child process (Python start-up and imports
included), run with ``-W error`` so that any warning would fail it.

Run: ``python benchmarks/observer_design.py [--orders ...] [--budget SECONDS]
[--skip-old]``.
"""

import argparse
import multiprocessing
import subprocess
import sys
import tempfile
import time
import warnings
from contextlib import contextmanager
from functools import partial
from pathlib import Path

import numpy as np
import tomli_w

from workbench import design_observer, load_design
from workbench.analysis.comparison import compare, comparison_designs
from workbench.laws import design_coupled_observer, design_lqr, design_pole_placement
from workbench.laws.gains import modal_gain
from workbench.laws.observer import _modal_times, achieved_poles, sensor_matrix
from workbench.laws.poles import matched
from workbench.plant import modal_analysis
from workbench.plant.synthetic import random_system

ROOT = Path(__file__).resolve().parents[1]
ORDERS = (8, 50, 100, 250, 500)


def paper_pattern():
    """``(real parts, f_k)`` of the paper's observer poles, mode by mode."""
    design = load_design(ROOT / "designs" / "dual_spin_1979.toml")
    poles = np.asarray(design.observer.poles)
    upper = poles[poles.imag > 0]
    upper = upper[np.argsort(upper.imag)]
    return upper.real, upper.imag / design.modes().frequencies


def scaled_poles(frequencies, pattern):
    real, factor = pattern
    k = np.arange(frequencies.size) % real.size
    return np.array(
        [
            complex(real[i], s * factor[i] * w)
            for w, i in zip(frequencies, k, strict=True)
            for s in (1, -1)
        ]
    )


def best_time(function, minimum=1.0, at_most=5, at_least=1):
    """Best of repeated calls: at least `at_least`, more while their total is
    under `minimum` s (at most `at_most`)."""
    times, value = [], None
    while len(times) < at_least or (sum(times) < minimum and len(times) < at_most):
        start = time.perf_counter()
        value = function()
        times.append(time.perf_counter() - start)
    return min(times), value


def relative_error(achieved, requested):
    return float(np.max(np.abs(achieved - requested) / np.abs(requested)))


def _place_job(modes, sensors, poles, queue):
    start = time.perf_counter()
    observer = design_observer(modes, sensors, poles, method="place")
    queue.put((time.perf_counter() - start, relative_error(observer.achieved, observer.requested)))


def timed_place(modes, sensors, poles, budget):
    queue = multiprocessing.Queue()
    child = multiprocessing.Process(target=_place_job, args=(modes, sensors, poles, queue))
    child.start()
    child.join(budget)
    if child.is_alive():
        child.terminate()
        child.join()
        return None, None
    return queue.get()


def modal_parts(modes, sensors, poles):
    """Seconds of the default route's placement and of its check of the poles."""
    c = sensor_matrix(modes, sensors)
    a = modes.A
    start = time.perf_counter()
    placement = modal_gain(modes.frequencies, _modal_times(a, c), poles)
    a0 = _modal_times(a, np.eye(2 * modes.n) - placement.gain @ c)
    middle = time.perf_counter()
    achieved_poles(a0, poles, placement)
    return middle - start, time.perf_counter() - middle


def observer_table(orders, budget, skip_old):
    pattern = paper_pattern()
    print("Decoupled observer, every velocity sensed, the paper's pole pattern scaled:\n")
    print(
        "| n | states | default [s] | method | modal placement + check [s] | sylvester [s] | "
        "sylvester / default | control.place [s] | place / default | default error | "
        "eigvals error | certified bound | sylvester error |"
    )
    print("|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    place_gave_up = skip_old
    for n in orders:
        system = random_system(n)
        modes = modal_analysis(system)
        sensors = system.coordinates
        poles = scaled_poles(modes.frequencies, pattern)
        modal_time, observer = best_time(
            partial(design_observer, modes, sensors, poles), at_least=3
        )
        parts = min(
            (modal_parts(modes, sensors, poles) for _ in range(3 if n <= 250 else 2)),
            key=sum,
        )
        eigvals = matched(observer.requested, np.linalg.eigvals(observer.A0))
        bound = (
            "none"
            if observer.pole_error_bound is None
            else f"{observer.pole_error_bound / np.abs(poles).min():.1e}"
        )
        if skip_old:
            sylvester_cell = ratio_cell = sylvester_error = "not run"
        else:
            sylvester_time, old = best_time(
                partial(design_observer, modes, sensors, poles, method="sylvester")
            )
            sylvester_cell = f"{sylvester_time:.3f}"
            ratio_cell = f"{sylvester_time / modal_time:.1f}"
            sylvester_error = f"{relative_error(old.achieved, old.requested):.1e}"
        if place_gave_up:
            place_cell = place_ratio = "not run"
        else:
            place_time, _ = timed_place(modes, sensors, poles, budget)
            if place_time is None:
                place_gave_up = True
                place_cell, place_ratio = f"> {budget:g} (stopped)", f"> {budget / modal_time:.0f}"
            else:
                place_cell, place_ratio = f"{place_time:.3f}", f"{place_time / modal_time:.0f}"
        print(
            f"| {n} | {2 * n} | {modal_time:.3f} | {observer.method} | "
            f"{parts[0]:.3f} + {parts[1]:.3f} | "
            f"{sylvester_cell} | {ratio_cell} | {place_cell} | {place_ratio} | "
            f"{relative_error(observer.achieved, observer.requested):.1e} | "
            f"{relative_error(eigvals, observer.requested):.1e} | {bound} | {sylvester_error} |",
            flush=True,
        )


@contextmanager
def old_routes():
    """`compare` with every placement by ``method="place"`` (YT), as before."""
    import workbench.analysis.comparison as comparison  # noqa: PLC0415
    import workbench.designs as designs  # noqa: PLC0415

    saved = (
        comparison.design_pole_placement,
        comparison.design_coupled_observer,
        designs.design_observer,
    )
    comparison.design_pole_placement = partial(design_pole_placement, method="place")
    comparison.design_coupled_observer = partial(design_coupled_observer, method="place")
    designs.design_observer = partial(design_observer, method="place")
    try:
        yield
    finally:
        (
            comparison.design_pole_placement,
            comparison.design_coupled_observer,
            designs.design_observer,
        ) = saved


def chain_design_file(folder, masses=20):
    """The 40-DOF chain design (designs/spinning_chain.toml's tables on 20 masses)."""
    sys.path.insert(0, str(ROOT / "designs"))
    import write_examples as examples  # noqa: PLC0415

    from workbench.plant.structures import spinning_chain  # noqa: PLC0415

    system = spinning_chain(masses=masses)
    frequencies = modal_analysis(system).frequencies
    document = examples.chain_design()
    document["name"] = f"spinning_chain_{system.n}"
    document["description"] = f"{masses} spinning point masses (n = {system.n})"
    document["plant"] = examples._plant(system)
    document["simulation"]["initial_state"] = examples._initial_state(
        system, examples._chain_shape(masses)
    )
    document["observer"]["poles"] = examples._observer_poles(frequencies, -1.0, 1.05)
    document["placement"]["candidates"] = {
        f"F_{name}": {"influence": {name: 1.0}, "unit": "N"} for name in system.coordinates
    }
    path = Path(folder) / f"spinning_chain_{system.n}.toml"
    path.write_text(tomli_w.dumps(examples._clean(document)), encoding="utf-8")
    return path


def chain_compare(skip_old):
    with tempfile.TemporaryDirectory() as folder:
        path = chain_design_file(folder)
        design = load_design(path)
        modes = design.modes()
        system, actuators = modes.system, design.actuators
        spec = design.observer
        law = design.law("damping", modes)
        print(
            f"\n`workbench compare` on {path.name}: n = {modes.n}, {actuators.p} actuators, "
            f"{len(spec.sensors)} sensors\n"
        )
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            start = time.perf_counter()
            comparison = compare(design)
            total = time.perf_counter() - start
            stage, _ = best_time(partial(comparison_designs, design, modes), minimum=0.0)
            if not skip_old:
                with old_routes():
                    start = time.perf_counter()
                    compare(design)
                    old_total = time.perf_counter() - start
            rows = [
                (
                    "design_observer",
                    lambda method: design_observer(modes, spec.sensors, spec.poles, method=method),
                ),
                (
                    "design_coupled_observer",
                    lambda method: design_coupled_observer(
                        system, actuators, spec.sensors, spec.poles, modes=modes, method=method
                    ),
                ),
                (
                    "design_pole_placement",
                    lambda method: design_pole_placement(
                        system, actuators, law.poles(modes.frequencies), modes=modes, method=method
                    ),
                ),
            ]
            print(
                "| step | modal route [s] | max relative pole error | "
                "old route, method='place' [s] | its error | old / new |"
            )
            print("|---|---:|---:|---:|---:|---:|")
            placements = 0.0
            for name, build in rows:
                seconds, item = best_time(lambda build=build: build("modal"), minimum=0.2)
                placements += seconds
                error = _design_error(item)
                if skip_old:
                    old_cell = old_error = ratio = "not run"
                else:
                    old_seconds, old = best_time(lambda build=build: build("place"), minimum=0.0)
                    old_cell, old_error = f"{old_seconds:.3f}", f"{_design_error(old):.1e}"
                    ratio = f"{old_seconds / seconds:.0f}"
                print(
                    f"| {name} | {seconds:.3f} | {error:.1e} | {old_cell} | {old_error} | {ratio} |"
                )
            lqr_seconds, _ = best_time(
                lambda: design_lqr(system, actuators, modes=modes), minimum=0.2
            )
            print(f"| design_lqr | {lqr_seconds:.3f} | | | | |")
        print(
            f"\ncompare(): {total:.2f} s in all for {len(comparison.designs)} designs; building "
            f"them (comparison_designs) {stage:.2f} s, of which the placements above "
            f"{placements:.2f} s and LQR {lqr_seconds:.2f} s; the rest is their simulation"
        )
        if not skip_old:
            print(f"compare() with the three placements by method='place': {old_total:.2f} s")
        start = time.perf_counter()
        child = subprocess.run(
            [sys.executable, "-W", "error", "-m", "workbench", "compare", str(path)],
            capture_output=True,
            text=True,
            check=False,
        )
        elapsed = time.perf_counter() - start
        status = "no warning" if child.returncode == 0 else f"FAILED ({child.stderr[-300:]})"
        print(f"python -W error -m workbench compare {path.name}: {elapsed:.2f} s, {status}")


def _design_error(item):
    """Largest relative pole error of a design (observers: `achieved`; state
    feedback: its closed-loop `poles`)."""
    achieved = getattr(item, "achieved", None)
    return relative_error(item.poles if achieved is None else achieved, item.requested)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--orders", type=int, nargs="+", default=list(ORDERS))
    parser.add_argument(
        "--budget",
        type=float,
        default=60.0,
        help="seconds allowed for control.place at each order (default 60)",
    )
    parser.add_argument(
        "--skip-old", action="store_true", help="time the new routes only (no sylvester, place)"
    )
    parser.add_argument("--no-chain", action="store_true", help="skip the 40-DOF comparison")
    args = parser.parse_args()
    observer_table(args.orders, args.budget, args.skip_old)
    if not args.no_chain:
        chain_compare(args.skip_old)


if __name__ == "__main__":
    main()
