"""The ``workbench`` command line.

``workbench modes DESIGN [--json]``
    Natural frequencies of the design's plant, with the residuals of the
    modal analysis.
``workbench calibrate DESIGN [--json]``
    Run the design's ``[calibration]`` and print the fitted parameters
    and the residuals against the reported frequencies.
``workbench observe DESIGN [--json]``
    Design the ``[observer]`` by pole placement and print the table of
    requested and achieved poles.
``workbench simulate DESIGN --law NAME [--method M] [--out DIR] [--json]``
    Simulate the design's law from its initial state and print the
    per-mode metrics; ``--out`` writes the paper's figures (responses of
    theta2_dot and zeta1 against the uncontrolled plant, and for a relay
    the phase plane of mode 3) with the metrics and events as CSV.
``workbench report DESIGN --out DIR``
    The full comparison report: report.md, a self-contained report.html,
    figures/*.png, data/*.csv and summary.json, written atomically;
    progress on stderr.
``workbench compare DESIGN [--json]``
    Modal against coupled control through the design's ``[actuators]``:
    one row per design (metrics, spin-rate robustness, spillover), and the
    realization table of the actuators; ``--json`` one record per design.

A design file that cannot be used gives a one-line error on stderr and
exit status 2.
"""

import argparse
import io
import json
import math
import os
import signal
import sys
import time

import numpy as np
import pandas as pd

from . import __version__
from ._output import write_files
from .analysis import observer_figure, phase_plane_figure, response_figure
from .analysis.comparison import compare
from .designs import load_design
from .errors import DesignFileError, WorkbenchError
from .plant import modal_analysis
from .report import write_report
from .simulation import METHODS, simulate

__all__ = ["main"]

EXIT_USAGE = 2


def _modes(args):
    design = load_design(args.design)
    modes = modal_analysis(design.system())
    residuals = modes.residuals()
    if args.json:
        record = {
            "design": design.name,
            "spin_rate": design.spin_rate,
            "frequencies": modes.frequencies.tolist(),
            "orthonormality_residual": residuals.orthonormality,
            "decoupling_residual": residuals.decoupling,
        }
        print(json.dumps(record, indent=2))
        return
    table = modes.to_pandas()
    spin = "" if design.spin_rate is None else f", spin rate {design.spin_rate:.10g} rad/s"
    print(f"{design.name}: {modes.n} modes ({modes.route} route){spin}")
    print(
        f"residuals: |P^T M P - I| = {residuals.orthonormality:.1e}, "
        f"|P^T G P + A| / max w = {residuals.decoupling:.1e}"
    )
    with pd.option_context("display.width", 120, "display.max_rows", 200):
        print(table.to_string(float_format=lambda v: f"{v:.6f}"))


def _calibrate(args):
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


#: Signals of the paper's Figs. 3-4 and the pair of its Fig. 5 (other plants:
#: the last coordinate's velocity and the first coordinate, and mode 1).
FIGURE_SIGNALS = ("theta2_dot", "zeta1")
PHASE_PLANE_MODE = 3


def _figure_signals(system):
    if all(signal in system.state_names for signal in FIGURE_SIGNALS):
        return FIGURE_SIGNALS, PHASE_PLANE_MODE
    return (f"{system.coordinates[-1]}_dot", system.coordinates[0]), 1


def _finite(value):
    return None if isinstance(value, float) and not math.isfinite(value) else value


def _simulation_record(result):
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


def _png(figure):
    """A figure as PNG bytes (rendered in memory: nothing is written until
    every file of a command is ready)."""
    buffer = io.BytesIO()
    figure.savefig(buffer, dpi=120, format="png", metadata={"Software": None})
    return buffer.getvalue()


def _csv(table):
    return table.to_csv().encode("utf-8")


def _simulate(args):
    design = load_design(args.design)
    if design.simulation is None:
        raise DesignFileError(f"{design.path}: the design has no [simulation] table")
    spec = design.simulation
    modes = design.modes()
    band = None if args.law in design.laws and design.laws[args.law].kind == "relay" else spec.band
    loop = design.closed_loop(args.law, modes=modes, observer=args.observer)
    step = spec.time_step if loop.dt is None else loop.dt
    design.check_run_size(step, 8 * modes.n, "observer.dt" if loop.dt else "simulation.time_step")
    timepts = spec.timepts(loop.dt)
    with design.keyed("observer.dt" if loop.dt else f"laws.{args.law}, [simulation]"):
        result = simulate(
            loop,
            spec.initial_state,
            timepts,
            method=args.method,
            band=band,
            max_memory=design.max_memory,
        )
    if args.out is not None:
        signals, phase_mode = _figure_signals(modes.system)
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
        if result.law == "relay" and not args.observer:
            figures[f"relay_phase_plane_{phase_mode}.png"] = phase_plane_figure(result, phase_mode)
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
    with pd.option_context("display.width", 140):
        print(result.metrics.to_string(float_format=lambda v: f"{v:.4g}"))
    if len(result.sliding):
        print("sliding intervals:")
        print(result.sliding.to_string(index=False, float_format=lambda v: f"{v:.4f}"))


def _observe(args):
    design = load_design(args.design)
    observer = design.design_observer()
    if args.json:
        pairs = lambda values: [[float(v.real), float(v.imag)] for v in values]  # noqa: E731
        record = {
            "design": design.name,
            "sensors": list(observer.sensors),
            "dt": design.observer.dt,
            "requested": pairs(observer.requested),
            "achieved": pairs(observer.achieved),
            "max_error": observer.max_pole_error,
        }
        print(json.dumps(record, indent=2))
        return
    dt = design.observer.dt
    sampled = "continuous" if dt is None else f"sampled every {dt:g} s"
    print(
        f"{design.name}: observer on {len(observer.sensors)} velocity sensors "
        f"({', '.join(observer.sensors)}), {sampled}"
    )
    print(f"largest |achieved - requested| = {observer.max_pole_error:.1e}")
    print(observer.pole_table().to_string(float_format=lambda v: f"{v:.6g}"))


def _compare(args):
    design = load_design(args.design)
    comparison = compare(design)
    table = comparison.to_pandas()
    if args.json:
        records = [
            {
                "design": name,
                **{
                    key: _finite(value.item() if hasattr(value, "item") else value)
                    for key, value in row.items()
                },
                "settled": bool(np.isfinite(row["settling time [s]"])),
            }
            for name, row in table.iterrows()
        ]
        print(json.dumps(records, indent=2))
        return
    spec = design.comparison
    print(
        f"{design.name}: {len(table)} designs through the actuators "
        f"{', '.join(design.actuators.names)}; settling band {spec.band:g}, "
        f"relays sampled every {spec.sample_time:g} s"
    )
    print(table.T.to_string(float_format=lambda v: f"{v:.4g}"))
    print()
    print("Realization of a unit Z_r force on each mode by the actuators (least squares):")
    print(comparison.realization.to_string(float_format=lambda v: f"{v:.4g}"))


def _report(args):
    started = time.perf_counter()

    def progress(message):
        print(
            f"workbench report: {message} ({time.perf_counter() - started:.1f} s)",
            file=sys.stderr,
            flush=True,
        )

    design = load_design(args.design)
    report = write_report(design, args.out, progress, force=args.force)
    print(
        f"{design.name}: report written to {args.out}/ (report.md, report.html, "
        f"{len(report.figures)} figures, {len(report.tables) + len(report.figures)} data files) "
        f"in {time.perf_counter() - started:.1f} s"
    )


def _parser():
    parser = argparse.ArgumentParser(
        prog="workbench",
        description="Modal control of gyroscopic flexible structures.",
    )
    parser.add_argument("--version", action="version", version=f"workbench {__version__}")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, function, help_text in (
        ("modes", _modes, "natural frequencies of a design's plant"),
        ("calibrate", _calibrate, "fit the design's [calibration] parameters"),
        ("observe", _observe, "design the [observer] and print its poles"),
        ("compare", _compare, "compare modal against coupled control through the [actuators]"),
    ):
        command = commands.add_parser(name, help=help_text, description=help_text)
        command.add_argument("design", metavar="DESIGN", help="design file (TOML)")
        command.add_argument("--json", action="store_true", help="print JSON")
        command.set_defaults(run=function)
    command = commands.add_parser(
        "simulate", help="simulate a law of the design", description="simulate a law of the design"
    )
    command.add_argument("design", metavar="DESIGN", help="design file (TOML)")
    command.add_argument("--law", required=True, help="a law of the design's [laws]")
    command.add_argument("--method", choices=METHODS, default="exact")
    command.add_argument(
        "--observer",
        action="store_true",
        help="close the law through the design's [observer] (sampled at its dt)",
    )
    command.add_argument("--out", metavar="DIR", help="write the figures and tables here")
    command.add_argument(
        "--force",
        action="store_true",
        help="overwrite files in --out that the workbench did not write",
    )
    command.add_argument("--json", action="store_true", help="print JSON")
    command.set_defaults(run=_simulate)
    command = commands.add_parser(
        "report",
        help="write the comparison report",
        description="write the comparison report of a design",
    )
    command.add_argument("design", metavar="DESIGN", help="design file (TOML)")
    command.add_argument(
        "--out",
        metavar="DIR",
        required=True,
        help="report folder (new, empty, or an earlier report)",
    )
    command.add_argument(
        "--force",
        action="store_true",
        help="replace an earlier report even if the folder holds other files (they are kept)",
    )
    command.set_defaults(run=_report)
    return parser


class _Terminated(KeyboardInterrupt):
    """SIGTERM, handled like Ctrl-C: clean up, one line, exit 143."""


def _on_sigterm(signum, frame):
    raise _Terminated


def _printable(text):
    """One line without control characters (escaped as in repr)."""
    text = " ".join(str(text).split())
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


def main(argv=None):
    """Entry point of the ``workbench`` console script."""
    try:
        previous = signal.signal(signal.SIGTERM, _on_sigterm)
    except ValueError:  # not the main thread: leave signals alone
        previous = None
    try:
        args = _parser().parse_args(argv)
        args.run(args)
    except BrokenPipeError:  # the reader (head, less) stopped early: not an error
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - silence the final flush
        return 0
    except _Terminated:
        print("workbench: terminated (nothing half-written)", file=sys.stderr)
        return 128 + signal.SIGTERM
    except KeyboardInterrupt:
        print("workbench: interrupted (nothing half-written)", file=sys.stderr)
        return 130
    except WorkbenchError as error:
        print(f"workbench: error: {_printable(error)}", file=sys.stderr)
        return EXIT_USAGE
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
    return 0


if __name__ == "__main__":
    sys.exit(main())
