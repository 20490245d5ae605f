"""The ``workbench`` command line.

``workbench modes DESIGN [--json]``
    Natural frequencies of the design's plant, with the residuals of the
    modal analysis.
``workbench calibrate DESIGN [--json]``
    Run the design's ``[calibration]`` and print the fitted parameters
    and the residuals against the reported frequencies.

A design file that cannot be used gives a one-line error on stderr and
exit status 2.
"""

import argparse
import json
import sys

import pandas as pd

from . import __version__
from .designs import load_design
from .errors import WorkbenchError
from .plant import modal_analysis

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
    ):
        command = commands.add_parser(name, help=help_text, description=help_text)
        command.add_argument("design", metavar="DESIGN", help="design file (TOML)")
        command.add_argument("--json", action="store_true", help="print JSON")
        command.set_defaults(run=function)
    return parser


def main(argv=None):
    """Entry point of the ``workbench`` console script."""
    args = _parser().parse_args(argv)
    try:
        args.run(args)
    except WorkbenchError as error:
        message = " ".join(str(error).split())
        print(f"workbench: error: {message}", file=sys.stderr)
        return EXIT_USAGE
    return 0


if __name__ == "__main__":
    sys.exit(main())
