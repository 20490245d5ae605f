"""Packages whose public names are imported on first use (PEP 562).

A package's ``__init__`` names its public names and the modules that define
them; `lazy_exports` gives it the module ``__getattr__`` and ``__dir__`` that
import a module when one of its names is first asked for, so that importing
the package imports nothing heavy (``workbench --help`` stays in the standard
library, a design file is read without python-control).
"""

from collections.abc import Callable, Mapping
from importlib import import_module
from typing import Any

__all__ = ["lazy_exports"]


def lazy_exports(
    package: str, exports: Mapping[str, str], namespace: dict[str, Any]
) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """``(__getattr__, __dir__)`` of a package that imports its names on first use.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    exports : mapping
        Public name to the module that defines it, relative to `package`
        (``".simulator"``).
    namespace : dict
        The package's ``globals()``: a name imported is kept there, so that
        later look-ups skip ``__getattr__``.

    Returns
    -------
    getattr, dir : callable
        To assign to the package's ``__getattr__`` and ``__dir__``.
    """

    def __getattr__(name: str) -> Any:
        if name not in exports:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(import_module(exports[name], package), name)
        namespace[name] = value
        return value

    def __dir__() -> list[str]:
        return sorted({*namespace, *exports})

    return __getattr__, __dir__
