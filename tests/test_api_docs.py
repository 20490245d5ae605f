"""Every public callable is annotated and documented in numpydoc.

As python-control's ``control/tests/docstrings_test.py``: every argument of a
public function, method or class constructor is listed in its Parameters
section, and a callable that returns something has a Returns (or Yields)
section. Public means: defined in a workbench module, its name (and its
class's) not starting with ``_``; a method without a docstring of its own
inherits its base's (`inspect.getdoc`), which must then hold.
"""

import dataclasses
import importlib
import inspect
import re
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "workbench"
MODULES = sorted(
    ".".join(path.relative_to(PACKAGE.parent).with_suffix("").parts).removesuffix(".__init__")
    for path in PACKAGE.rglob("*.py")
    if path.name != "__main__.py"
)
SECTION = re.compile(r"^(?P<name>[A-Z][A-Za-z ]+)\n-{3,}\n", re.M)
ENTRY = re.compile(r"^(?P<names>\*{0,2}[A-Za-z_][\w, *]*?)\s*(:|$)", re.M)


def _sections(doc):
    """Section name -> its text."""
    marks = list(SECTION.finditer(doc))
    return {
        mark["name"]: doc[mark.end() : marks[i + 1].start() if i + 1 < len(marks) else None]
        for i, mark in enumerate(marks)
    }


def _documented(text):
    """The names a Parameters or Attributes section lists (``a, b : type``)."""
    names = set()
    for line in text.splitlines():
        if line and not line[0].isspace():
            head = line.split(":", 1)[0]
            names.update(part.strip().lstrip("*") for part in head.split(","))
    return names


def _arguments(function):
    parameters = inspect.signature(function).parameters.values()
    return [p for p in parameters if p.name not in ("self", "cls")]


def _public_callables(module_name):
    """(qualified name, callable, kind) for every public callable of a module."""
    module = importlib.import_module(module_name)
    for name, value in vars(module).items():
        if name.startswith("_") or getattr(value, "__module__", None) != module_name:
            continue
        if inspect.isfunction(value):
            yield name, value, "function"
        elif inspect.isclass(value):
            yield name, value, "class"
            for attribute, member in vars(value).items():
                if attribute.startswith("_"):
                    continue
                if isinstance(member, (staticmethod, classmethod)):
                    member = member.__func__
                if inspect.isfunction(member):
                    if member.__module__ != module_name:  # made by a base class (matplotlib's set)
                        continue
                    yield f"{name}.{attribute}", getattr(value, attribute), "method"
                elif isinstance(member, property | __import__("functools").cached_property):
                    yield f"{name}.{attribute}", member, "property"


def _constructor_arguments(cls):
    if dataclasses.is_dataclass(cls):
        return [f.name for f in dataclasses.fields(cls) if f.init and not f.name.startswith("_")]
    init = cls.__dict__.get("__init__")
    if init is None:
        return []
    return [p.name for p in _arguments(init)]


def _problems(module_name):
    problems = []
    for name, value, kind in _public_callables(module_name):
        doc = inspect.getdoc(value) or ""
        if not doc.strip():
            problems.append(f"{name}: no docstring")
            continue
        if kind == "property":
            continue
        sections = _sections(doc)
        if kind == "class":
            wanted = _constructor_arguments(value)
            listed = _documented(sections.get("Parameters", "")) | _documented(
                sections.get("Attributes", "")
            )
            missing = [argument for argument in wanted if argument not in listed]
            if missing:
                problems.append(f"{name}: constructor arguments not documented: {missing}")
            continue
        arguments = _arguments(value)
        missing_types = [p.name for p in arguments if p.annotation is inspect.Parameter.empty]
        returns = inspect.signature(value).return_annotation
        if missing_types:
            problems.append(f"{name}: arguments without a type annotation: {missing_types}")
        if returns is inspect.Signature.empty:
            problems.append(f"{name}: no return annotation")
        if arguments:
            listed = _documented(sections.get("Parameters", ""))
            missing = [p.name for p in arguments if p.name not in listed]
            if "Parameters" not in sections:
                problems.append(f"{name}: no Parameters section")
            elif missing:
                problems.append(f"{name}: arguments not in Parameters: {missing}")
            gives = returns not in (None, "None", inspect.Signature.empty)
            if gives and not {"Returns", "Yields"} & set(sections):
                problems.append(f"{name}: returns {returns} but has no Returns section")
    return problems


@pytest.mark.parametrize("module_name", MODULES)
def test_public_callables_are_annotated_and_documented(module_name):
    problems = _problems(module_name)
    assert not problems, f"{len(problems)} in {module_name}:\n" + "\n".join(problems)
