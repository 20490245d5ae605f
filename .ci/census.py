"""Counts of the code's shape: what issue closing notes quote.

    python .ci/census.py            # a table
    python .ci/census.py --list K   # the items behind count K

Counts, over workbench/:
- dispatch: lines testing a modal law's type (``isinstance(... ModalDamping |
  RelayControl ...)`` or ``hasattr(... law ...)``);
- functions, annotated: every def, and those with an annotation on any
  argument or the return;
- public callables: functions and methods whose name (and class) does not start
  with ``_`` and that take arguments besides self/cls; with Parameters: those
  whose docstring has a numpydoc Parameters section;
- long functions: defs of more than 80 lines;
- cross-module private imports: ``from X import _name`` or ``import _x`` where
  X is another workbench module (a package's ``__init__`` importing its own
  private ``_version`` is the package's own business, not counted).
"""

import ast
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1] / "workbench"
DISPATCH = re.compile(r"isinstance\(.*(ModalDamping|RelayControl)|hasattr\(.*law")


def _functions(tree):
    """(def node, enclosing class name or None) for every def."""
    found = []

    def visit(node, owner):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.ClassDef):
                visit(child, child.name)
            elif isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)):
                found.append((child, owner))
                visit(child, "<local>")
            else:
                visit(child, owner)

    visit(tree, None)
    return found


def _arguments(node):
    args = node.args
    names = [a.arg for a in [*args.posonlyargs, *args.args, *args.kwonlyargs]]
    if args.vararg:
        names.append(args.vararg.arg)
    if args.kwarg:
        names.append(args.kwarg.arg)
    return [name for name in names if name not in ("self", "cls")]


def _annotated(node):
    args = node.args
    every = [*args.posonlyargs, *args.args, *args.kwonlyargs, args.vararg, args.kwarg]
    return node.returns is not None or any(a is not None and a.annotation for a in every)


def census():
    items = {key: [] for key in ("dispatch", "functions", "annotated", "public",
                                 "parameters", "long", "private_imports")}
    for path in sorted(ROOT.rglob("*.py")):
        text = path.read_text()
        rel = path.relative_to(ROOT.parent)
        for number, line in enumerate(text.splitlines(), 1):
            if DISPATCH.search(line):
                items["dispatch"].append(f"{rel}:{number}: {line.strip()}")
        tree = ast.parse(text)
        for node, owner in _functions(tree):
            where = f"{rel}:{node.lineno} {owner + '.' if owner else ''}{node.name}"
            items["functions"].append(where)
            if _annotated(node):
                items["annotated"].append(where)
            length = (node.end_lineno or node.lineno) - node.lineno + 1
            if length > 80:
                items["long"].append(f"{where} ({length} lines)")
            public = not node.name.startswith("_") and owner != "<local>" and not (
                owner or "").startswith("_")
            if public and _arguments(node):
                items["public"].append(where)
                doc = ast.get_docstring(node) or ""
                if re.search(r"^\s*Parameters\n\s*-{3,}", doc, re.M):
                    items["parameters"].append(where)
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and (node.level or (node.module or "").startswith("workbench")):
                for alias in node.names:
                    if alias.name.startswith("_") and not alias.name.startswith("__"):
                        items["private_imports"].append(f"{rel}:{node.lineno} {alias.name}")
                parts = (node.module or "").split(".")
                own = str(rel).endswith("__init__.py") and node.level == 1 and parts == ["_version"]
                if not own and any(p.startswith("_") and not p.startswith("__") for p in parts):
                    items["private_imports"].append(f"{rel}:{node.lineno} from {node.module}")
    return items


def main(argv):
    items = census()
    if len(argv) == 2 and argv[0] == "--list":
        print("\n".join(items[argv[1]]))
        return
    rows = [
        ("law-type dispatch sites", len(items["dispatch"])),
        ("functions", len(items["functions"])),
        ("functions annotated", len(items["annotated"])),
        ("public callables with arguments", len(items["public"])),
        ("  with a Parameters section", len(items["parameters"])),
        ("functions over 80 lines", len(items["long"])),
        ("private names imported across modules", len(items["private_imports"])),
    ]
    width = max(len(name) for name, _ in rows)
    for name, value in rows:
        print(f"{name:<{width}}  {value:>5}")


if __name__ == "__main__":
    main(sys.argv[1:])
