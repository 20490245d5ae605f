"""Analyses of simulated loops: figures of time responses and phase planes."""

from .figures import phase_plane_figure, response_figure, signal_label

__all__ = ["phase_plane_figure", "response_figure", "signal_label"]
