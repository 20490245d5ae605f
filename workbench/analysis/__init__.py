"""Analyses of simulated loops: figures of time responses and phase planes."""

from importlib import import_module as _import_module
from typing import TYPE_CHECKING
from typing import Any as _Any

if TYPE_CHECKING:  # the names as the type checker sees them
    from .figures import observer_figure, phase_plane_figure, response_figure, signal_label

#: Public name -> the module that defines it (imported on first use, PEP 562,
#: so that an analysis that draws nothing does not import matplotlib).
_EXPORTS = {
    "observer_figure": ".figures",
    "phase_plane_figure": ".figures",
    "response_figure": ".figures",
    "signal_label": ".figures",
}

__all__ = ["observer_figure", "phase_plane_figure", "response_figure", "signal_label"]


def __getattr__(name: str) -> _Any:
    if name not in _EXPORTS:
        raise AttributeError(f"module 'workbench.analysis' has no attribute {name!r}")
    value = getattr(_import_module(_EXPORTS[name], __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted([*globals(), *__all__])
