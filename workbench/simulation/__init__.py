"""Simulation of closed loops: exact modal solutions and python-control."""

from importlib import import_module as _import_module
from typing import TYPE_CHECKING
from typing import Any as _Any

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


def __getattr__(name: str) -> _Any:
    if name not in _EXPORTS:
        raise AttributeError(f"module 'workbench.simulation' has no attribute {name!r}")
    value = getattr(_import_module(_EXPORTS[name], __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted([*globals(), *__all__])
