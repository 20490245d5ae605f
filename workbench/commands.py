"""The ``workbench`` commands: each reads a design file and prints or writes.

`workbench.cli` parses the arguments and imports this module only once a
command runs, so that ``workbench --help`` and argument errors do not pay
for importing python-control and matplotlib.
"""

from __future__ import annotations

import dataclasses
import io
import json
import math
import os
import time
from argparse import Namespace
from collections.abc import Iterable
from typing import TYPE_CHECKING

import numpy as np

from . import __version__
from .designs import Design, load_design
from .errors import ArgumentError, DesignFileError, OutputError
from .io.output import write_files
from .plant import ModalBasis, modal_analysis
from .progress import Progress

if TYPE_CHECKING:  # each command imports the analyses, pandas and matplotlib it uses
    import pandas as pd
    from matplotlib.figure import Figure

    from .simulation import SimulationResult

__all__ = [
    "calibrate",
    "campbell",
    "compare_designs",
    "modes",
    "observe",
    "place",
    "report",
    "simulate_law",
    "study",
]


def modes(args: Namespace) -> None:
    """``workbench modes``: print the modal analysis of the design's plant.

    The natural frequencies and dominant coordinates, the residuals, and a
    reduced model's frequencies against the full model's.

    Parameters
    ----------
    args : argparse.Namespace
        ``design`` (the file) and ``json`` (print one JSON record).
    """
    import pandas as pd

    design = load_design(args.design)
    basis = modal_analysis(design.system())
    residuals = basis.residuals()
    reduction = design.reduction
    accuracy = None if reduction is None else reduction.accuracy()
    if args.json:
        record: dict[str, object] = {
            "design": design.name,
            "spin_rate": design.spin_rate,
            "frequencies": basis.frequencies.tolist(),
            "orthonormality_residual": residuals.orthonormality,
            "decoupling_residual": residuals.decoupling,
        }
        if not basis.is_conservative:  # the general route's eigenvalues, damping and blocks
            record["route"] = basis.route
            record["eigenvalues"] = [[z.real, z.imag] for z in basis.eigenvalues.tolist()]
            record["damping_ratios"] = [
                None if math.isnan(value) else value for value in basis.damping_ratios.tolist()
            ]
            record["kinds"] = list(basis.kinds or ())
            record["rigid_body_modes"] = basis.rigid_body_modes
        if reduction is not None and accuracy is not None:
            record["reduction"] = {
                "full_n": reduction.full.n,
                "retained": [reduction.full.coordinates[j] for j in reduction.retained],
                "interior_modes": int(reduction.interior_frequencies.size),
                "full_frequencies": accuracy["full model [rad/s]"].tolist(),
            }
        print(json.dumps(record, indent=2))
        return
    table = basis.to_pandas()
    spin = "" if design.spin_rate is None else f", spin rate {design.spin_rate:.10g} rad/s"
    print(f"{design.name}: {basis.n} modes ({basis.route} route){spin}")
    if basis.is_conservative:
        print(
            f"residuals: |P^T M P - I| = {residuals.orthonormality:.1e}, "
            f"|P^T G P + A| / max w = {residuals.decoupling:.1e}"
        )
    else:
        rigid = basis.rigid_body_modes
        rank = f" (n - rank(k + h) = {rigid})" if rigid else ""
        print(
            f"with {design.system().nonconservative_terms()}{rank}; residuals: "
            f"|W^T V - I| = {residuals.orthonormality:.1e}, "
            f"|W^T A V - J| / rho = {residuals.decoupling:.1e}"
        )
    with pd.option_context("display.width", 120, "display.max_rows", 200):
        print(table.to_string(float_format=lambda v: f"{v:.6f}"))
    if reduction is not None and accuracy is not None:
        print(
            f"\nreduced from n = {reduction.full.n}: {len(reduction.retained)} retained "
            f"coordinates and {reduction.interior_frequencies.size} fixed-interface modes "
            "([reduction]); against the full model's lowest pairs (sparse route):"
        )
        with pd.option_context("display.width", 120, "display.max_rows", 200):
            print(accuracy.to_string(float_format=lambda v: f"{v:.6g}"))


#: Most spin rates `campbell` takes (each one modal analysis).
MAX_CAMPBELL_POINTS = 2001

#: The default range of `campbell`, times the design's spin rate (the report's Campbell diagram's).
CAMPBELL_FACTORS = (0.25, 2.0)


def campbell(args: Namespace) -> None:
    """``workbench campbell``: each mode's damped frequency and damping ratio
    over the spin rate, and the onset of instability.

    Parameters
    ----------
    args : argparse.Namespace
        ``design``, ``range`` (LOW HIGH or None: 0 to twice the design's spin
        rate), ``points`` and ``json``.
    """
    import pandas as pd

    from .analysis.stability_map import stability_map

    design = load_design(args.design)
    if design.spin_rate is None:
        raise ArgumentError(
            f"{args.design}: the plant has no spin rate to vary (a dual_spin plant, or "
            'model = "matrices" / "files" with spin_rate, has one)'
        )
    if args.points < 2 or args.points > MAX_CAMPBELL_POINTS:
        raise ArgumentError(f"--points must be from 2 to {MAX_CAMPBELL_POINTS}; got {args.points}")
    if args.range is None:
        if design.spin_rate <= 0:
            raise ArgumentError(
                f"--range: the design spins at {design.spin_rate:g} rad/s; give LOW HIGH"
            )
        low, high = (factor * design.spin_rate for factor in CAMPBELL_FACTORS)
        # within the plant's bearing tables (a given --range outside them is refused)
        low, high = design.spin_rates_within(low, high)
    else:
        low, high = args.range
        if not (math.isfinite(low) and math.isfinite(high) and low < high):
            raise ArgumentError(f"--range: expected finite LOW < HIGH; got {low:g} {high:g}")
        span = design.plant.spin_rate_range
        if span is not None and not span[0] <= low < high <= span[1]:
            raise ArgumentError(
                f"--range: the plant's bearings are tabulated for spin rates {span[0]:g} to "
                f"{span[1]:g} rad/s (never extrapolated); got {low:g} {high:g}"
            )
    rates = np.linspace(low, high, args.points)
    result = stability_map(lambda rate: design.system(spin_rate=rate), rates)
    if args.json:
        record = {
            "design": design.name,
            "spin_rates": result.spin_rates.tolist(),
            "damped_frequencies": result.frequencies.tolist(),
            "damping_ratios": result.damping_ratios.tolist(),
            "log_decrements": result.log_decrements.tolist(),
            "onset": result.onset,
        }
        print(json.dumps(record, indent=2))
        return
    onset = (
        "no mode turns unstable in the range"
        if result.onset is None
        else f"unstable from {result.onset:.10g} rad/s (onset, root-found)"
    )
    count = result.frequencies.shape[1]
    print(f"{design.name}: {count} modes at {rates.size} spin rates, {low:g} to {high:g} rad/s")
    print(onset)
    shown = min(count, 4)
    rows = np.unique(np.linspace(0, rates.size - 1, min(rates.size, 11)).round().astype(int))
    table = pd.DataFrame(
        {"spin rate [rad/s]": result.spin_rates[rows]}
        | {
            f"{label}{mode + 1}": values[rows, mode]
            for mode in range(shown)
            for label, values in (("w", result.frequencies), ("zeta", result.damping_ratios))
        }
    )
    with pd.option_context("display.width", 120):
        print(table.to_string(index=False, float_format=lambda v: f"{v:.6g}"))
    if shown < count or rows.size < rates.size:
        print(
            f"(w: damped frequency [rad/s], zeta: damping ratio; --json for all {count} modes "
            f"at all {rates.size} rates)"
        )
    else:
        print("(w: damped frequency [rad/s], zeta: damping ratio)")


def calibrate(args: Namespace) -> None:
    """``workbench calibrate``: run the design's ``[calibration]`` and print the fit.

    Parameters
    ----------
    args : argparse.Namespace
        ``design`` (the file) and ``json`` (print one JSON record).
    """
    design = load_design(args.design)
    result = design.calibrate()
    if args.json:
        record = {
            "design": design.name,
            "parameters": result.parameters,
            "targets": result.targets.tolist(),
            "frequencies": result.frequencies.tolist(),
            "relative_residuals": result.residuals.tolist(),
            "max_relative_residual": result.max_relative_residual,
            "jacobian_condition": result.jacobian_condition,
        }
        print(json.dumps(record, indent=2))
        return
    values = ", ".join(f"{k} = {v:.10g}" for k, v in result.parameters.items())
    print(f"{design.name}: fitted {values} ({result.evaluations} modal analyses)")
    print(f"largest relative residual {result.max_relative_residual:.2e}")
    print(result.to_pandas().to_string(float_format=lambda v: f"{v:.6g}"))


def _figure_choices(
    design: Design, modes: ModalBasis, result: SimulationResult
) -> tuple[list[str], tuple[int, ...]]:
    """What ``simulate --out`` draws: the design's ``[report] signals`` (its
    plant states) and phase-plane modes if given, else the velocity of the
    dominant coordinate of each of the two slowest modes of this run, and
    the slowest mode's phase plane (relays)."""

    spec, system = design.report, modes.system
    settling = result.metrics["time_in_band [s]"].to_numpy(dtype=float)
    order = sorted(range(modes.n), key=lambda r: (-np.nan_to_num(settling[r], nan=np.inf), r))
    dominant = modes.to_pandas()["dominant coordinate"]
    signals = [name for name in (spec.signals or ()) if name in system.state_names]
    if not signals:
        signals = list(dict.fromkeys(f"{dominant.loc[r + 1]}_dot" for r in order[:2]))
    return signals, tuple(spec.phase_plane_modes or (order[0] + 1,))


def _finite(value: object) -> object:
    return None if isinstance(value, float) and not math.isfinite(value) else value


def _simulation_record(result: SimulationResult) -> dict[str, object]:

    metrics = result.metrics.reset_index()
    modes = []
    for row in metrics.to_dict(orient="records"):
        record = {
            key.split(" [")[0].replace(" ", "_"): _finite(value) for key, value in row.items()
        }
        record["settled"] = record["time_in_band"] is not None  # null: not settled
        modes.append(record)
    return {
        "law": result.law,
        "method": result.method,
        "t_final": float(result.time[-1]),
        "w_initial": result.w[:, 0].tolist(),
        "w_final": result.w[:, -1].tolist(),
        "x_final": result.x[:, -1].tolist(),
        "realizability": result.realizability,
        "modes": modes,
        "sliding": result.sliding.to_dict(orient="records"),
        "events": len(result.events),
    }


def _png(figure: Figure) -> bytes:
    """A figure as PNG bytes (rendered in memory: nothing is written until
    every file of a command is ready)."""
    buffer = io.BytesIO()
    figure.savefig(buffer, dpi=120, format="png", metadata={"Software": None})
    return buffer.getvalue()


def _csv(table: pd.DataFrame) -> bytes:
    return table.to_csv().encode("utf-8")


def simulate_law(args: Namespace) -> None:
    """``workbench simulate``: simulate a law of the design and print its metrics.

    With ``out``, the figures (responses against the uncontrolled plant, or
    through the observer, and a relay's phase planes) and the metrics and
    events as CSV are written there.

    Parameters
    ----------
    args : argparse.Namespace
        ``design`` (the file), ``law`` (a name of ``[laws]``), ``method``
        (the route), ``observer`` (through the ``[observer]``), ``out`` (a
        folder or None), ``force``, ``json`` and ``quiet``.
    """
    from .analysis import observer_figure, phase_plane_figure, response_figure
    from .simulation import simulate

    design = load_design(args.design)
    if design.simulation is None:
        raise DesignFileError(f"{design.path}: the design has no [simulation] table")
    spec = design.simulation
    modes = design.modes()
    own_band = args.law in design.laws and not design.laws[args.law].law_class.is_linear
    band = None if own_band else spec.band
    loop = design.closed_loop(args.law, modes=modes, observer=args.observer)
    step = spec.time_step if loop.dt is None else loop.dt
    design.check_run_size(step, 8 * modes.n, "observer.dt" if loop.dt else "simulation.time_step")
    timepts = spec.timepts(loop.dt)
    with (
        design.keyed("observer.dt" if loop.dt else f"laws.{args.law}, [simulation]"),
        _progress(args, "workbench simulate") as progress,
    ):
        progress(f"{args.law}, {args.method} route")
        result = simulate(
            loop,
            spec.initial_state,
            timepts,
            method=args.method,
            band=band,
            max_memory=design.max_memory,
        )
    if args.out is not None:
        signals, phase_modes = _figure_choices(design, modes, result)
        prefix = f"{result.law}_observer" if args.observer else result.law
        if args.observer:
            figures = {
                f"{prefix}_{signal}.png": observer_figure(result, signal) for signal in signals
            }
        else:
            free = simulate(
                design.closed_loop(None, modes=modes),
                spec.initial_state,
                spec.timepts(),
                band=spec.band,
            )
            figures = {
                f"{prefix}_{signal}.png": response_figure([free, result], signal)
                for signal in signals
            }
        if not result.loop.is_linear and not args.observer:
            for mode in phase_modes:
                figures[f"{prefix}_phase_plane_{mode}.png"] = phase_plane_figure(result, mode)
        files = {name: _png(figure) for name, figure in figures.items()}
        files[f"{prefix}_metrics.csv"] = _csv(result.metrics)
        files[f"{prefix}_events.csv"] = _csv(result.events)
        write_files(args.out, files, force=args.force, version=__version__)
    if args.json:
        print(json.dumps(_simulation_record(result), indent=2))
        return
    print(
        f"{design.name}: {result.law} law, {result.method} route, "
        f"{result.time[0]:g}-{result.time[-1]:g} s, {len(result.events)} relay events, "
        f"realizability residual {result.realizability:.3f}"
    )
    print(result.metrics.to_string(float_format=lambda v: f"{v:.4g}", line_width=WIDTH))
    if len(result.sliding):
        print("sliding intervals:")
        print(result.sliding.to_string(index=False, float_format=lambda v: f"{v:.4f}"))


def observe(args: Namespace) -> None:
    """``workbench observe``: design the ``[observer]`` and print its poles.

    Parameters
    ----------
    args : argparse.Namespace
        ``design`` (the file) and ``json`` (print one JSON record).
    """

    design = load_design(args.design)
    observer = design.design_observer()
    spec = design.observer
    assert spec is not None  # design_observer refuses a design without [observer]
    if args.json:
        pairs = lambda values: [[float(v.real), float(v.imag)] for v in values]  # noqa: E731
        record = {
            "design": design.name,
            "sensors": list(observer.sensors),
            "dt": spec.dt,
            "requested": pairs(observer.requested),
            "achieved": pairs(observer.achieved),
            "max_error": observer.max_pole_error,
        }
        print(json.dumps(record, indent=2))
        return
    dt = spec.dt
    sampled = "continuous" if dt is None else f"sampled every {dt:g} s"
    print(
        f"{design.name}: observer on {len(observer.sensors)} velocity sensors "
        f"({', '.join(observer.sensors)}), {sampled}"
    )
    print(f"largest |achieved - requested| = {observer.max_pole_error:.1e}")
    print(observer.pole_table().to_string(float_format=lambda v: f"{v:.6g}"))


#: The comparison's metrics `workbench compare` prints (``--wide``: all), by
#: `workbench.runs.METRICS` key; their headers are the metrics' short ones.
KEY_METRICS = (
    "settling_time",
    "control_energy",
    "fuel",
    "peak_force_ratio",
    "switches",
    "max_real_part",
)

#: Console width the tables fit.
WIDTH = 100


#: What ``[comparison] design_undamped`` does, said where the comparison is shown.
_DESIGN_UNDAMPED = (
    "designed on the undamped model (without c and h), run on the damped plant "
    "([comparison] design_undamped)"
)


def compare_designs(args: Namespace) -> None:
    """``workbench compare``: print the comparison's table and the realization table.

    Parameters
    ----------
    args : argparse.Namespace
        ``design`` (the file), ``json`` (one record per design), ``wide``
        (every column) and ``quiet``.
    """
    from .analysis.comparison import compare
    from .runs import METRICS, metric_record

    design = load_design(args.design)
    with _progress(args, "workbench compare") as progress:
        comparison = compare(design, progress=progress)
    table = comparison.to_pandas()
    if args.json:
        records = [{"design": name, **metric_record(row)} for name, row in table.iterrows()]
        print(json.dumps(records, indent=2))
        return
    spec, actuators = comparison.spec, design.actuators
    assert spec is not None and actuators is not None  # as compare records and requires
    print(
        f"{design.name}: {len(table)} designs through {actuators.p} actuators "
        f"({_shortened(actuators.names, limit=4)})"
    )
    print(
        f"settling band {spec.band:.3g}, relays sampled every {spec.sample_time:g} s; "
        "not settled: NaN"
    )
    if spec.design_undamped:
        print(_DESIGN_UNDAMPED)
    headers = {METRICS[key].label: METRICS[key].console_header for key in KEY_METRICS}
    shown = table if args.wide else table[list(headers)].rename(columns=headers)
    print(shown.to_string(float_format=lambda v: f"{v:.4g}", line_width=WIDTH))
    if not args.wide:
        print(f"({len(table.columns) - len(headers)} more columns with --wide or --json)")
    print()
    print("Realization of a unit Z_r force on each mode by the actuators (least squares):")
    print(comparison.realization.to_string(float_format=lambda v: f"{v:.4g}", line_width=WIDTH))


def place(args: Namespace) -> None:
    """``workbench place``: choose actuators among the ``[placement]`` candidates.

    Parameters
    ----------
    args : argparse.Namespace
        ``design`` (the file), ``count`` and ``criterion`` (None: the
        ``[placement]`` defaults), ``curve`` (the best score for every count
        up to ``count``), ``json`` and ``quiet``.
    """
    from .analysis.placement import (
        CRITERIA,
        placement_curve,
        placement_estimate,
        placement_problem,
        search_placement,
    )

    design = load_design(args.design)
    spec = design.placement
    if spec is None:
        raise DesignFileError(
            f"{design.path}: workbench place needs a [placement] table of candidate "
            "actuators (docs/placement.md)"
        )
    count = spec.count if args.count is None else args.count
    criterion = spec.criterion if args.criterion is None else args.criterion
    candidates = spec.candidates.p
    if not 1 <= count <= candidates:
        raise ArgumentError(f"--count must be in 1..{candidates} (the candidates); got {count}")
    # the search and the curve, counted together before the modal analysis
    counts = (count, *range(1, count + 1)) if args.curve else (count,)
    estimate = placement_estimate(design, counts, criterion)
    curve_label = f" and the curve for k = 1..{count}" if args.curve else ""
    dataclasses.replace(
        estimate, label=f"choosing {count} of {candidates} candidates{curve_label}"
    ).check(design.max_placement_sets)
    with _progress(args, "workbench place") as progress:
        progress("placement: modal analysis and candidates")
        problem = placement_problem(design)
        result = search_placement(
            problem,
            count,
            criterion,
            method=spec.method,
            exhaustive_limit=spec.exhaustive_limit,
            progress=progress,
        )
        curve = (
            placement_curve(
                design, range(1, count + 1), criterion, problem=problem, progress=progress
            )
            if args.curve
            else None
        )
    if args.json:
        record = result.to_json()
        if curve is not None:
            record["curve"] = [
                {
                    "count": int(k),
                    "score": _finite(float(row[criterion])),
                    "actuators": row["best set"].split(", ") if row.notna()["search"] else [],
                    "method": row["search"] if row.notna()["search"] else None,
                    "tried": int(row["sets tried"]) if row.notna()["search"] else None,
                }
                for k, row in curve.iterrows()
            ]
        print(json.dumps(record, indent=2))
        return
    goal, meaning = CRITERIA[criterion]
    print(
        f"{design.name}: {count} of {problem.candidates.p} candidates "
        f"({_shortened(problem.names, limit=4)}), {problem.designed_modes} designed modes"
    )
    print(f"criterion {criterion} ({meaning}; {goal}imize)")
    print(
        f"{result.method}: {result.tried} of {result.combinations} sets scored "
        f"in {result.seconds:.3g} s"
    )
    print(result.to_pandas().to_string(float_format=lambda v: f"{v:.4g}", line_width=WIDTH))
    if curve is not None:
        print()
        print(f"best {criterion} against the number of actuators:")
        shown = curve[[criterion, "best set", "search"]]
        print(shown.to_string(float_format=lambda v: f"{v:.4g}", line_width=WIDTH))


def _shortened(names: Iterable[str], limit: int = 6) -> str:
    names = list(names)
    return ", ".join(names[:limit]) + (f", ... ({len(names)} in all)" if len(names) > limit else "")


def _progress(args: Namespace, label: str) -> Progress:
    """Stage lines and bars on a terminal's stderr; nothing when piped or --quiet."""
    return Progress(label, enabled=False if args.quiet else None)


def report(args: Namespace) -> None:
    """``workbench report``: write the comparison report of the design.

    Parameters
    ----------
    args : argparse.Namespace
        ``design`` (the file), ``out`` (the report folder), ``force``,
        ``timings`` and ``quiet``.
    """
    from .report import write_report

    started = time.perf_counter()
    design = load_design(args.design)
    with _progress(args, "workbench report") as progress:
        report = write_report(design, args.out, progress, force=args.force, timings=args.timings)
    print(
        f"{design.name}: report written to {args.out}/ (report.md, report.html, "
        f"{len(report.figures)} figures, {len(report.tables) + len(report.figures)} data files) "
        f"in {time.perf_counter() - started:.1f} s"
    )


def study(args: Namespace) -> None:
    """``workbench study``: run a design study, or export and report its store.

    Parameters
    ----------
    args : argparse.Namespace
        ``study`` (the file), ``store``, ``workers``, ``scheduler``,
        ``connect_timeout``, ``batch``, ``report`` (a folder or None), ``force``, ``csv`` and
        ``parquet`` (new files or None), ``from_store``, ``json`` and
        ``quiet``.
    """
    from .io.output import check_folder
    from .report.study_report import write_study_report
    from .studies import Study

    started = time.perf_counter()
    item = Study.from_file(args.study, store=args.store)
    given = (("--csv", args.csv), ("--parquet", args.parquet))
    exports = [(name, value) for name, value in given if value is not None]
    for name, value in exports:
        target = os.path.abspath(value)
        if os.path.lexists(value):
            raise OutputError(f"{name} {value}: exists; the workbench does not overwrite it")
        if not os.path.isdir(os.path.dirname(target)):
            raise OutputError(f"{name} {value}: its folder does not exist")
        if target == os.path.abspath(item.store_path):
            raise OutputError(f"{name} {value}: is the results store (--store)")
    if len({os.path.abspath(value) for _, value in exports}) < len(exports):
        raise OutputError("--csv and --parquet name the same file")
    if args.report is not None:
        check_folder(args.report, force=args.force, option="--report")
    if args.from_store:
        if args.report is None and args.csv is None and args.parquet is None:
            raise ArgumentError("--from-store writes --report, --csv or --parquet; none given")
        if not item.store_path.exists():
            raise OutputError(f"--store {item.store_path}: no such results store")
        run = item.summary()
    else:
        with _progress(args, "workbench study") as progress:
            run = item.run(
                workers=args.workers,
                scheduler=args.scheduler,
                batch=args.batch,
                progress=progress,
                connect_timeout=args.connect_timeout,
            )
    record = run.to_json()
    results = None
    if args.csv or args.parquet:
        results = item.results()
        with item.store(read_only=True) as store:
            if args.csv:
                store.to_csv(args.csv, results)
            if args.parquet:
                store.to_parquet(args.parquet, results)
    if args.report is not None:
        with _progress(args, "workbench study") as progress:
            write_study_report(item, args.report, progress, force=args.force)
        record["report"] = str(args.report)
    if args.json:
        print(json.dumps(record, indent=2))
        return
    elapsed = time.perf_counter() - started
    print(
        f"{item.name}: {run.cases:,} cases; {run.done:,} done, {run.failed:,} failed; "
        f"{run.computed:,} computed by this run in {elapsed:.1f} s; store {run.store}"
    )
    if run.failed:
        print("the failed cases' errors: in the store (--csv, --report)")
    if args.report is not None:
        print(f"report written to {args.report}/ (report.md, report.html)")
