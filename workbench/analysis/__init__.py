"""Analyses of simulated loops: figures of time responses and phase planes."""

from typing import TYPE_CHECKING

from ..lazy import lazy_exports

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

__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, globals())
