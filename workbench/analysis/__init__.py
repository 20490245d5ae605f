"""Analyses of simulated loops: figures of time responses and phase planes."""

from .figures import observer_figure, phase_plane_figure, response_figure, signal_label

__all__ = ["observer_figure", "phase_plane_figure", "response_figure", "signal_label"]
