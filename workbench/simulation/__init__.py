"""Simulation of closed loops: exact modal solutions and python-control."""

from .simulate import DEFAULT_SOLVERS, METHODS, SimulationResult, simulate

__all__ = ["DEFAULT_SOLVERS", "METHODS", "SimulationResult", "simulate"]
