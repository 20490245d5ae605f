"""Simulation of closed loops: exact modal solutions and python-control."""

from typing import TYPE_CHECKING

from ..lazy import lazy_exports

if TYPE_CHECKING:  # the names as the type checker sees them
    from .simulator import DEFAULT_SOLVERS, METHODS, SimulationResult, simulate

#: Public name -> the module that defines it (imported on first use, PEP 562,
#: so that `workbench.simulation.source` comes without python-control).
_EXPORTS = {
    "DEFAULT_SOLVERS": ".simulator",
    "METHODS": ".simulator",
    "SimulationResult": ".simulator",
    "simulate": ".simulator",
}

__all__ = ["DEFAULT_SOLVERS", "METHODS", "SimulationResult", "simulate"]

__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, globals())
