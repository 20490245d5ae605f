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
``workbench simulate DESIGN --law NAME [--method M] [--observer] [--out DIR] [--force] [--json]``
    Simulate the design's law from its initial state and print the
    per-mode metrics; ``--out`` writes figures (responses of the slowest
    modes' dominant coordinates against the uncontrolled plant, a relay's
    phase plane) with the metrics and events as CSV.
``workbench compare DESIGN [--json]``
    Modal against coupled control through the design's ``[actuators]``:
    one row per design (metrics, spin-rate robustness, spillover), and the
    realization table of the actuators; ``--json`` one record per design.
``workbench place DESIGN [--count K] [--criterion C] [--curve] [--json]``
    Choose K actuators among the design's ``[placement]`` candidates by a
    criterion (docs/placement.md): the best sets and their scores; with
    ``--curve`` the best score for every k from 1 to K.
``workbench study STUDY [--workers N | --scheduler ADDRESS] [--store PATH] [--report DIR] [--json]``
    Run a design study (docs/studies.md): the cases its results store
    lacks, on a local Dask cluster (``--workers 0``: in this process) or a
    running one (``--connect-timeout S``: the seconds it has to answer);
    ``--report`` writes the study report, ``--csv`` and ``--parquet``
    export the results, ``--from-store`` skips the run.
``workbench report DESIGN --out DIR [--force] [--timings]``
    The full comparison report: report.md, a self-contained report.html,
    figures/*.png, data/*.csv and summary.json, written atomically;
    progress on stderr.

Every error the workbench expects gives one line on stderr and exit status
2; Ctrl-C (at any moment, start-up included) and SIGTERM one line and exit
130 and 143. This module imports only the standard library: the commands
(workbench/commands.py, with python-control and matplotlib) are imported
once a command runs, inside that handling.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
from collections.abc import Sequence
from types import FrameType
from typing import NoReturn, TypeAlias

from . import __version__

__all__ = ["main"]

EXIT_USAGE = 2

#: The solver routes of ``simulate --method`` (workbench.simulation.METHODS).
METHODS = ("exact", "python-control")

#: The placement criteria (workbench.analysis.placement.CRITERIA).
CRITERIA = ("realization", "reach", "gramian", "max_real_part")


class _Terminated(KeyboardInterrupt):
    """SIGTERM, handled like Ctrl-C: clean up, one line, exit 143."""


def _on_sigterm(signum: int, frame: FrameType | None) -> NoReturn:
    raise _Terminated


#: Longest error line printed: the messages quote user text shortened
#: (`workbench.display.quoted`); this bounds a message that would not.
MAX_ERROR_LINE = 2000


def _printable(text: object) -> str:
    """One line without control characters (escaped as in repr), at most
    `MAX_ERROR_LINE` characters."""
    text = " ".join(str(text).split())
    if len(text) > MAX_ERROR_LINE:
        text = f"{text[: MAX_ERROR_LINE - 40]}… ({len(text)} characters)"
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


#: The subcommands' parsers (``parser.add_subparsers()``).
_Commands: TypeAlias = "argparse._SubParsersAction[argparse.ArgumentParser]"


def _design_command(
    commands: _Commands, name: str, help_text: str, run: str
) -> argparse.ArgumentParser:
    command = commands.add_parser(name, help=help_text, description=help_text)
    command.add_argument("design", metavar="DESIGN", help="design file (TOML)")
    command.set_defaults(run=run)
    return command


def _quiet_option(command: argparse.ArgumentParser) -> None:
    command.add_argument(
        "--quiet",
        action="store_true",
        help="no progress on stderr (there is none when stderr is not a terminal)",
    )


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="workbench", description="Modal control of gyroscopic flexible structures."
    )
    parser.add_argument("--version", action="version", version=f"workbench {__version__}")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    _add_printing_command(commands, "modes", "modes", "natural frequencies of a design's plant")
    _add_printing_command(
        commands, "calibrate", "calibrate", "fit the design's [calibration] parameters"
    )
    _add_printing_command(
        commands, "observe", "observe", "design the [observer] and print its poles"
    )
    _add_campbell(commands)
    _add_compare(commands)
    _add_simulate(commands)
    _add_place(commands)
    _add_report(commands)
    _add_study(commands)
    return parser


def _add_printing_command(commands: _Commands, name: str, run: str, help_text: str) -> None:
    """A command that prints what it computes on a design (``modes``, ``calibrate``,
    ``observe``): ``DESIGN [--json]``."""
    command = _design_command(commands, name, help_text, run)
    command.add_argument("--json", action="store_true", help="print JSON")


def _add_campbell(commands: _Commands) -> None:
    command = _design_command(
        commands,
        "campbell",
        "damped frequencies, damping ratios and the onset of instability over the spin rate",
        "campbell",
    )
    command.add_argument(
        "--range",
        nargs=2,
        type=float,
        metavar=("LOW", "HIGH"),
        help="spin rates [rad/s] (default: a quarter to twice the design's)",
    )
    command.add_argument(
        "--points", type=_positive, default=51, help="spin rates in the range (default 51)"
    )
    command.add_argument("--json", action="store_true", help="print JSON")


def _add_compare(commands: _Commands) -> None:
    command = _design_command(
        commands,
        "compare",
        "compare modal against coupled control through the [actuators]",
        "compare_designs",
    )
    command.add_argument("--json", action="store_true", help="print JSON")
    command.add_argument(
        "--wide", action="store_true", help="print every column (default: the key ones)"
    )
    _quiet_option(command)


def _add_simulate(commands: _Commands) -> None:
    command = _design_command(commands, "simulate", "simulate a law of the design", "simulate_law")
    command.add_argument("--law", required=True, help="a law of the design's [laws]")
    command.add_argument(
        "--method",
        choices=METHODS,
        default="exact",
        help="exact: the closed-form modal solution, the relay event by event (default); "
        "python-control: control.input_output_response on the interconnected loop",
    )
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
    _quiet_option(command)


def _add_place(commands: _Commands) -> None:
    command = _design_command(
        commands, "place", "choose actuators among the [placement] candidates", "place"
    )
    command.add_argument(
        "--count", type=int, metavar="K", help="actuators to choose (default: [placement] count)"
    )
    command.add_argument(
        "--criterion",
        choices=CRITERIA,
        help="score of a set (default: [placement] criterion)",
    )
    command.add_argument(
        "--curve", action="store_true", help="also the best score for every k from 1 to K"
    )
    command.add_argument("--json", action="store_true", help="print JSON")
    _quiet_option(command)


def _add_report(commands: _Commands) -> None:
    command = _design_command(
        commands, "report", "write the comparison report of a design", "report"
    )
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
    command.add_argument(
        "--timings", action="store_true", help="include machine timings (the design-cost table)"
    )
    _quiet_option(command)


def _add_study(commands: _Commands) -> None:
    command = commands.add_parser(
        "study", help="run a design study", description="Run a design study (docs/studies.md)."
    )
    command.add_argument("study", metavar="STUDY", help="study file (TOML)")
    command.set_defaults(run="study")
    where = command.add_mutually_exclusive_group()
    where.add_argument(
        "--workers",
        type=_count,
        metavar="N",
        help="local Dask worker processes (default: this machine's cores; 0: in this process)",
    )
    where.add_argument(
        "--scheduler", metavar="ADDRESS", help="a running Dask scheduler (tcp://host:8786)"
    )
    command.add_argument(
        "--connect-timeout",
        type=_seconds,
        metavar="S",
        help="seconds the --scheduler has to answer as a Dask scheduler (default 10)",
    )
    command.add_argument(
        "--store", metavar="PATH", help="results store (SQLite; default ./<name>.sqlite)"
    )
    command.add_argument("--batch", type=_positive, metavar="N", help="cases per task")
    command.add_argument("--report", metavar="DIR", help="write the study report here")
    command.add_argument(
        "--force",
        action="store_true",
        help="replace an earlier report even if the folder holds other files (they are kept)",
    )
    command.add_argument("--csv", metavar="PATH", help="export the results as CSV (a new file)")
    command.add_argument(
        "--parquet", metavar="PATH", help="export the results as Parquet (a new file)"
    )
    command.add_argument(
        "--from-store",
        action="store_true",
        help="compute nothing: the report and exports from the store as it is",
    )
    command.add_argument("--json", action="store_true", help="print JSON")
    _quiet_option(command)


def _count(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0; got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0; got {value}")
    return value


def _seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected seconds (a number > 0); got {text!r}") from None
    if not 0 < value < float("inf"):
        raise argparse.ArgumentTypeError(f"expected seconds (a number > 0); got {text!r}")
    return value


def _positive(text: str) -> int:
    value = _count(text)
    if value == 0:
        raise argparse.ArgumentTypeError("expected an integer >= 1; got 0")
    return value


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``workbench`` console script.

    Parameters
    ----------
    argv : sequence of str, optional
        The arguments after the program's name (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit status: 0, 2 (an error the workbench expects, one line on
        stderr), 130 (Ctrl-C) or 143 (SIGTERM).
    """
    try:
        previous = signal.signal(signal.SIGTERM, _on_sigterm)
    except ValueError:  # not the main thread: leave signals alone
        previous = None
    try:
        args = _parser().parse_args(argv)
        from . import commands  # noqa: PLC0415 - the heavy imports, inside the handling
        from .errors import WorkbenchError  # noqa: PLC0415

        try:
            getattr(commands, args.run)(args)
        except WorkbenchError as error:
            print(f"workbench: error: {_printable(error)}", file=sys.stderr)
            return EXIT_USAGE
    except BrokenPipeError:  # the reader (head, less) stopped early: not an error
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - silence the final flush
        return 0
    except _Terminated:
        print("workbench: terminated (nothing half-written)", file=sys.stderr)
        return 128 + signal.SIGTERM
    except KeyboardInterrupt:
        print("workbench: interrupted (nothing half-written)", file=sys.stderr)
        return 130
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
    return 0


if __name__ == "__main__":
    sys.exit(main())
