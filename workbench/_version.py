"""The version of the workbench (a module of its own: the command line reads it
without importing the package's numerical dependencies)."""

__version__ = "0.1.0"
