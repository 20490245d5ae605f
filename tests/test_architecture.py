"""The package's shape: layers that import one way, no cycles, no private
names across modules, and the rooms that hold what docs/architecture.md says."""

import ast
import re
from collections import defaultdict
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "workbench"

#: docs/architecture.md's table, lowest first: a module may import from its
#: own layer and those before it, never from a later one.
LAYERS = [
    (
        "foundations",
        [
            "types",
            "runs",
            "errors",
            "checks",
            "display",
            "drawing",
            "lazy",
            "limits",
            "progress",
            "_version",
            "numerics",
            "io",
        ],
    ),
    ("plant", ["plant"]),
    ("control laws", ["laws"]),
    ("loops, simulation", ["loops", "simulation"]),
    ("design files", ["schema", "designs"]),
    ("analyses", ["analysis"]),
    ("studies", ["studies"]),
    ("report", ["report"]),
    ("command line", ["cli", "commands", "__main__"]),
]


def _modules():
    """Dotted name -> path of every module of the package."""
    found = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        found[".".join(parts)] = path
    return found


MODULES = _modules()


def _layer(module):
    """The index of `module`'s layer (None for the package itself)."""
    parts = module.split(".")
    if len(parts) == 1:
        return None
    for index, (_, rooms) in enumerate(LAYERS):
        if parts[1] in rooms:
            return index
    raise AssertionError(f"{module} is in no layer of LAYERS: add it to docs/architecture.md")


def _imports(module):
    """(line, imported module, imported names) for every workbench import in
    `module`, at any depth (imports inside functions count)."""
    path = MODULES[module]
    package = module if path.name == "__init__.py" else module.rsplit(".", 1)[0]
    found = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            elif (node.module or "").split(".")[0] == "workbench":
                target = node.module
            else:
                continue
            names = [alias.name for alias in node.names]
            submodules = [name for name in names if f"{target}.{name}" in MODULES]
            for name in submodules:  # "from .pkg import module" imports the module
                found.append((node.lineno, f"{target}.{name}", []))
            if len(submodules) < len(names):
                found.append((node.lineno, target, names))
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] == "workbench":
                    found.append((node.lineno, alias.name, []))
    return found


def test_every_module_has_a_layer():
    for module in MODULES:
        _layer(module)


def test_no_module_imports_from_a_layer_above_its_own():
    upward = []
    for module in MODULES:
        own = _layer(module)
        if own is None:
            continue
        for line, target, _ in _imports(module):
            theirs = _layer(target)
            if theirs is not None and theirs > own:
                upward.append(
                    f"{module}:{line} ({LAYERS[own][0]}) imports {target} ({LAYERS[theirs][0]})"
                )
    assert not upward, "\n".join(upward)


def test_no_import_cycles():
    graph = defaultdict(set)
    for module in MODULES:
        for _, target, _ in _imports(module):
            if target in MODULES and target != module:
                graph[module].add(target)
    state, cycles = {}, []

    def visit(node, stack):
        state[node] = "open"
        stack.append(node)
        for nxt in sorted(graph[node]):
            if state.get(nxt) == "open":
                cycles.append(" -> ".join(stack[stack.index(nxt) :] + [nxt]))
            elif nxt not in state:
                visit(nxt, stack)
        stack.pop()
        state[node] = "done"

    for module in sorted(MODULES):
        if module not in state:
            visit(module, [])
    assert not cycles, "\n".join(cycles)


def _private(name):
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def test_no_private_name_or_module_is_imported_across_modules():
    found = []
    for module, path in MODULES.items():
        for line, target, names in _imports(module):
            private_module = [part for part in target.split(".") if _private(part)]
            own_package = path.name == "__init__.py" and target.rsplit(".", 1)[0] == module
            if private_module and not own_package:
                found.append(f"{module}:{line} imports the private module {target}")
            found += [
                f"{module}:{line} imports {target}.{name}" for name in names if _private(name)
            ]
    assert not found, "\n".join(found)


@pytest.mark.parametrize(
    ("room", "expected"),
    [
        (
            "numerics/eigen",
            {
                "skew_modes",
                "general_modes",
                "strided_blas",
                "symmetric_eigen",
                "triangular",
                "quadratic_modes",
                "sparse_modes",
            },
        ),
        ("io", {"reader", "output", "matrix_files"}),
    ],
)
def test_rooms_hold_what_the_architecture_says(room, expected):
    held = {path.stem for path in (PACKAGE / room).glob("*.py")} - {"__init__"}
    assert held == expected


def test_kernels_and_readers_know_no_plant_or_law():
    """numerics/ and io/ are foundations: they import nothing above them."""
    for module in MODULES:
        if module.split(".")[1:2] in (["numerics"], ["io"]):
            for line, target, _ in _imports(module):
                assert _layer(target) in (None, 0), f"{module}:{line} imports {target}"


def test_no_eigensolver_or_reader_is_left_in_the_plant():
    for path in (PACKAGE / "plant").glob("*.py"):
        text = path.read_text()
        assert not re.search(r"cython_blas|\bdsytrd\b|zipfile|mmread", text), path.name
