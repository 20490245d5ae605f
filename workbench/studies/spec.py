"""Study files: a base design, the parameters to vary and what to compute.

A study file is TOML data, read and checked like a design file
(`workbench.io.reader`): nothing in it is executed, every error names the
file and the key. Schema (docs/studies.md)::

    name = "dual_spin_monte_carlo"
    design = "../dual_spin_1979.toml"     # the base design, relative to this file
    samples = 1000                        # random draws (with random parameters)
    seed = 1979

    [parameters."plant.inertia[0]"]       # a key path into the design's data
    distribution = "uniform"              # grid, list, uniform, normal, log_uniform
    low = 0.9
    high = 1.1
    relative = true                       # the value multiplies the base design's

    [compute]
    robustness = { designs = ["lqr"], metrics = ["stable", "settling_time"] }

The cases are the Cartesian product of the grid and list parameters (in the
file's order), times `samples` draws of the random ones (drawn once, in the
file's order, from ``numpy.random.default_rng(seed)``): the same file gives
the same cases on every machine.
"""

import hashlib
import itertools
import json
import math
import os
import re
from collections.abc import Collection, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from ..display import clip, one_line
from ..errors import DesignFileError
from ..io.reader import MAX_FILE_BYTES, Reader, kind_of, read_toml
from ..types import FloatArray

if TYPE_CHECKING:
    from ..designs import Design

__all__ = [
    "COMPUTE_METRICS",
    "DISTRIBUTIONS",
    "MAX_CASES",
    "Parameter",
    "StudySpec",
    "apply_case",
    "case_values",
    "marked",
    "read_study",
]

#: The distributions a parameter may follow.
DISTRIBUTIONS = ("grid", "list", "uniform", "normal", "log_uniform")

#: A study holds at most this many cases (its cases and keys are held in
#: memory: 600 MB for 10^6, docs/studies.md).
MAX_CASES = 1_000_000

#: What ``[compute]`` may ask for, and the metrics of each.
COMPARISON_METRICS = (
    "settling_time",
    "peak_amplitude",
    "final_amplitude",
    "control_energy",
    "fuel",
    "peak_force",
    "peak_force_ratio",
    "switches",
    "max_real_part",
    "realization_residual",
    "spillover",
)
ROBUSTNESS_METRICS = (
    "stable",
    "settled",
    "max_real_part",
    "settling_time",
    "peak_amplitude",
    "final_amplitude",
    "control_energy",
    "fuel",
    "switches",
)
SIMULATION_METRICS = ("settling_time", "fuel", "energy", "switches", "peak")
PLACEMENT_METRICS = ("score", "actuators", "tried")
COMPUTE_METRICS = {
    "comparison": COMPARISON_METRICS,
    "robustness": ROBUSTNESS_METRICS,
    "simulation": SIMULATION_METRICS,
    "placement": PLACEMENT_METRICS,
}

_PATH = re.compile(r"[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*(\[\d+\])*")


@dataclass(frozen=True)
class Parameter:
    """One varied parameter of a study (``[parameters."<key>"]``).

    Attributes
    ----------
    key : str
        Its path in the design's data: tables by dots, list items by
        ``[i]`` (``"plant.inertia[0]"``, ``"laws.relay.deadbands"``); the
        key ``"actuators"`` takes lists of actuator names, chosen from the
        base design's ``[actuators]`` and ``[placement.candidates]``.
    distribution : str
        One of `DISTRIBUTIONS`.
    values : tuple
        The values of a grid or a list (empty for random parameters).
    low, high : float or None
        Bounds of a random parameter (a normal one is truncated to them).
    mean, std : float or None
        A normal parameter's.
    relative : bool
        The value multiplies the base design's value (every number of it).
    log : bool
        Spaced on a log scale (a log grid, a log-uniform draw): drawn so.
    """

    key: str
    distribution: str
    values: tuple[Any, ...] = ()
    low: float | None = None
    high: float | None = None
    mean: float | None = None
    std: float | None = None
    relative: bool = False
    log: bool = False

    @property
    def is_random(self) -> bool:
        """Whether it is drawn (uniform, normal, log_uniform), not listed."""
        return self.distribution in ("uniform", "normal", "log_uniform")

    def draw(self, rng: np.random.Generator, count: int) -> FloatArray:
        """`count` values of a random parameter from `rng`.

        Parameters
        ----------
        rng : numpy.random.Generator
            The study's generator (drawn in the file's order).
        count : int
            How many values.

        Returns
        -------
        ndarray, shape (count,)
        """
        if self.distribution in ("uniform", "log_uniform"):
            low, high = cast(float, self.low), cast(float, self.high)  # both set (read_study)
            if self.distribution == "uniform":
                return rng.uniform(low, high, count)
            return np.exp(rng.uniform(math.log(low), math.log(high), count))
        import scipy.stats

        mean, std = cast(float, self.mean), cast(float, self.std)  # a normal one has both
        low = -np.inf if self.low is None else (self.low - mean) / std
        high = np.inf if self.high is None else (self.high - mean) / std
        return scipy.stats.truncnorm.rvs(
            low, high, loc=self.mean, scale=self.std, size=count, random_state=rng
        )

    def describe(self) -> str:
        """The parameter's settings in a few words (for tables)."""
        scale = " (× base)" if self.relative else ""
        if self.distribution == "grid" or self.distribution == "list":
            shown = ", ".join(_short(v) for v in self.values[:6])
            more = f", ... ({len(self.values)} values)" if len(self.values) > 6 else ""
            return f"{self.distribution}: {shown}{more}{scale}"
        if self.distribution == "normal":
            bounds = "" if self.low is None else f" in [{self.low:g}, {self.high:g}]"
            return f"normal: mean {self.mean:g}, std {self.std:g}{bounds}{scale}"
        return f"{self.distribution} in [{self.low:g}, {self.high:g}]{scale}"


def _short(value: object) -> str:
    text = f"{value:g}" if isinstance(value, float) else json.dumps(value)
    return text if len(text) <= 24 else text[:21] + "..."


@dataclass(frozen=True, eq=False)
class StudySpec:
    """A study file, read and checked (`read_study`).

    Attributes
    ----------
    name, description : str
    path : pathlib.Path
        The study file.
    design_path : pathlib.Path
        The base design file.
    design_data : dict
        The base design's data, as parsed (each case sets its values in a
        copy).
    parameters : tuple of Parameter
    samples : int
        Random draws (1 without random parameters).
    seed : int or None
    compute : dict
        What to compute per case: ``{"modes": True, "comparison":
        {"designs": [...], "metrics": [...]}, ...}``.
    batch : int or None
        Cases per task (None: chosen by the run).
    report : dict
        ``[report]`` settings of the study report (``pareto``).
    fingerprint : str
        SHA-256 of the base design's data and ``[compute]``: a case's key
        changes with them, so an edited base design is recomputed.
    """

    name: str
    description: str
    path: Path
    design_path: Path
    design_data: dict[str, Any] = field(repr=False)
    parameters: tuple[Parameter, ...]
    samples: int
    seed: int | None
    compute: dict[str, Any]
    batch: int | None
    report: dict[str, Any]
    fingerprint: str

    def cases(self) -> list[dict[str, Any]]:
        """Every case, in order: a list of ``{key: value}`` dicts."""
        fixed = [p for p in self.parameters if not p.is_random]
        random = [p for p in self.parameters if p.is_random]
        draws: dict[str, FloatArray] = {}
        if random:
            rng = np.random.default_rng(self.seed)
            draws = {p.key: p.draw(rng, self.samples) for p in random}
        cases = []
        for point in itertools.product(*(p.values for p in fixed)):
            for sample in range(self.samples if random else 1):
                case = {p.key: value for p, value in zip(fixed, point, strict=True)}
                case.update({key: float(values[sample]) for key, values in draws.items()})
                cases.append({p.key: case[p.key] for p in self.parameters})
        return cases

    def __repr__(self) -> str:
        keys = ", ".join(clip(p.key, 24) for p in self.parameters[:3])
        more = f" +{len(self.parameters) - 3}" if len(self.parameters) > 3 else ""
        return one_line(
            "StudySpec",
            [
                f"{clip(self.name, 40)!r}: {self.count:,} cases of "
                + clip(self.design_path.name, 32),
                f"varies {keys}{more}",
                "computes " + ", ".join(self.compute),
            ],
        )

    @property
    def relative(self) -> tuple[str, ...]:
        """The keys of the relative parameters, in the file's order."""
        return tuple(p.key for p in self.parameters if p.relative)

    @property
    def count(self) -> int:
        """The number of cases."""
        count = self.samples if any(p.is_random for p in self.parameters) else 1
        for p in self.parameters:
            if not p.is_random:
                count *= len(p.values)
        return count


def _read_parameter(reader: Reader, key: str, table: dict[str, Any]) -> Parameter:
    """``[parameters."<key>"]``, checked: a `Parameter`."""
    where = f'parameters."{key}"'
    if not _PATH.fullmatch(key):
        raise reader.error(
            where,
            "a parameter's key is a path into the design's data: names joined by dots, "
            'list items as [i] (say "plant.inertia[0]" or "laws.relay.deadbands")',
        )
    reader.table(
        table,
        where,
        required=("distribution",),
        optional=("values", "start", "stop", "count", "spacing", "low", "high", "mean", "std")
        + ("relative",),
    )
    distribution = reader.string(table["distribution"], f"{where}.distribution")
    if distribution not in DISTRIBUTIONS:
        raise reader.error(
            f"{where}.distribution",
            f"unknown distribution {distribution!r} (known: {', '.join(DISTRIBUTIONS)})",
        )
    allowed = {
        "grid": {"start", "stop", "count", "spacing"},
        "list": {"values"},
        "uniform": {"low", "high"},
        "log_uniform": {"low", "high"},
        "normal": {"mean", "std", "low", "high"},
    }[distribution] | {"distribution", "relative"}
    extra = sorted(set(table) - allowed)
    if extra:
        raise reader.error(
            where,
            f"{', '.join(extra)} not used by a {distribution} parameter "
            f"(it takes {', '.join(sorted(allowed - {'distribution'}))})",
        )
    relative = reader.boolean(table.get("relative", False), f"{where}.relative")
    if distribution == "grid":
        return _grid_parameter(reader, key, table, relative)
    if distribution == "list":
        return _list_parameter(reader, key, table, relative)
    if distribution == "normal":
        return _normal_parameter(reader, key, table, relative)
    return _uniform_parameter(reader, key, distribution, table, relative)


def _grid_parameter(reader: Reader, key: str, table: dict[str, Any], relative: bool) -> Parameter:
    """A grid parameter: `count` values from `start` to `stop`, linear or log."""
    where = f'parameters."{key}"'
    number = reader.number
    reader.table(
        table,
        where,
        required=("distribution", "start", "stop", "count"),
        optional=("spacing", "relative"),
    )
    start = number(table["start"], f"{where}.start")
    stop = number(table["stop"], f"{where}.stop")
    count = reader.integer(table["count"], f"{where}.count", 1, 100_000)
    spacing = reader.string(table.get("spacing", "linear"), f"{where}.spacing")
    if spacing not in ("linear", "log"):
        raise reader.error(f"{where}.spacing", f"expected linear or log; got {spacing!r}")
    if spacing == "log" and (start <= 0 or stop <= 0):
        raise reader.error(where, "a log grid needs start and stop > 0")
    if count > 1 and start == stop:
        raise reader.error(where, f"start and stop are equal ({start:g}): the grid repeats")
    if count == 1:
        raise reader.error(
            f"{where}.count", "a grid of one value; give it as a list (values = [...])"
        )
    grid = np.geomspace if spacing == "log" else np.linspace
    values: tuple[float | int, ...] = tuple(float(v) for v in grid(start, stop, count))
    integers = all(
        isinstance(table[end], int) and not isinstance(table[end], bool)
        for end in ("start", "stop")
    )
    if integers and spacing == "linear" and all(v == round(v) for v in values):
        values = tuple(int(round(v)) for v in values)  # an integer key: 1, 2, 3
    if len(set(values)) != len(values):
        raise reader.error(where, f"the grid's {count} values repeat: each case must differ")
    return Parameter(key, "grid", values=values, relative=relative, log=spacing == "log")


def _list_parameter(reader: Reader, key: str, table: dict[str, Any], relative: bool) -> Parameter:
    """A list parameter: its `values`, distinct (an ``actuators`` key: sets of names)."""
    where = f'parameters."{key}"'
    reader.table(table, where, required=("distribution", "values"), optional=("relative",))
    values = table["values"]
    if not isinstance(values, list) or not values:
        raise reader.error(f"{where}.values", f"expected a nonempty array; got {kind_of(values)}")
    for i, value in enumerate(values):
        _check_value(reader, value, f"{where}.values[{i}]", relative)
        if key == "actuators":
            _check_actuator_set(reader, value, f"{where}.values[{i}]")
    texts = [_same_value(v) for v in values]
    if len(set(texts)) != len(texts):
        raise reader.error(f"{where}.values", "values repeat: each case must differ")
    return Parameter(key, "list", values=tuple(values), relative=relative)


def _normal_parameter(reader: Reader, key: str, table: dict[str, Any], relative: bool) -> Parameter:
    """A normal parameter: `mean`, `std`, and bounds (both or neither)."""
    where = f'parameters."{key}"'
    number = reader.number
    reader.table(
        table,
        where,
        required=("distribution", "mean", "std"),
        optional=("low", "high", "relative"),
    )
    mean = number(table["mean"], f"{where}.mean")
    std = number(table["std"], f"{where}.std", positive=True)
    if ("low" in table) != ("high" in table):
        raise reader.error(where, "give both low and high, or neither")
    low = high = None
    if "low" in table:
        low, high = number(table["low"], f"{where}.low"), number(table["high"], f"{where}.high")
        if not low < mean < high:
            raise reader.error(
                where, f"expected low < mean < high; got {low:g}, {mean:g}, {high:g}"
            )
    return Parameter(key, "normal", low=low, high=high, mean=mean, std=std, relative=relative)


def _uniform_parameter(
    reader: Reader, key: str, distribution: str, table: dict[str, Any], relative: bool
) -> Parameter:
    """A uniform or log_uniform parameter: `low` < `high` (> 0 for log_uniform)."""
    where = f'parameters."{key}"'
    number = reader.number
    reader.table(table, where, required=("distribution", "low", "high"), optional=("relative",))
    low, high = number(table["low"], f"{where}.low"), number(table["high"], f"{where}.high")
    if not low < high:
        raise reader.error(where, f"expected low < high; got {low:g} and {high:g}")
    if distribution == "log_uniform" and low <= 0:
        raise reader.error(f"{where}.low", f"a log_uniform parameter needs low > 0; got {low:g}")
    return Parameter(
        key, distribution, low=low, high=high, relative=relative, log=distribution == "log_uniform"
    )


def _same_value(value: object) -> str:
    """Canonical text of a value, numbers as floats (1 and 1.0 are one value)."""

    def plain(item: object) -> object:
        if isinstance(item, bool):
            return item
        if isinstance(item, (int, float)):
            return float(item)
        if isinstance(item, list):
            return [plain(v) for v in item]
        if isinstance(item, dict):
            return {k: plain(v) for k, v in item.items()}
        return item

    return json.dumps(plain(value), sort_keys=True, default=str)


def _check_actuator_set(reader: Reader, value: object, key: str) -> None:
    """A value of the ``actuators`` key: a nonempty list of distinct names."""
    if not isinstance(value, list) or not value or not all(isinstance(v, str) for v in value):
        raise reader.error(
            key, f"expected a nonempty array of actuator names; got {kind_of(value)}"
        )
    if len(set(value)) != len(value):
        raise reader.error(key, "an actuator is named twice")


def _check_value(reader: Reader, value: object, key: str, relative: bool) -> None:
    """A list value: TOML data; a number if `relative`."""
    if relative and (isinstance(value, bool) or not isinstance(value, (int, float))):
        raise reader.error(key, f"a relative parameter's values are numbers; got {kind_of(value)}")
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        reader.number(value, key)


def _names(reader: Reader, value: object, key: str, known: Sequence[str], what: str) -> list[str]:
    """A nonempty list of names among `known`, without repeats, in order."""
    names = reader.strings(value, key)
    unknown = sorted(set(names) - set(known))
    if unknown or not names:
        raise reader.error(
            key,
            f"unknown {what}(s) {', '.join(unknown) or '(none given)'}; known: " + ", ".join(known),
        )
    return list(dict.fromkeys(names))


def _read_compute(reader: Reader, table: dict[str, Any], has_placement: bool) -> dict[str, Any]:
    reader.table(table, "compute", optional=("modes", *COMPUTE_METRICS))
    if not table:
        raise reader.error(
            "compute", f"asks for nothing; give one or more of modes, {', '.join(COMPUTE_METRICS)}"
        )
    compute: dict[str, Any] = {}
    if "modes" in table:
        if reader.boolean(table["modes"], "compute.modes"):
            compute["modes"] = True
    for kind, metrics in COMPUTE_METRICS.items():
        if kind not in table:
            continue
        where = f"compute.{kind}"
        required = {"simulation": ("law",)}.get(kind, ())
        optional = ("metrics",) + (("designs",) if kind in ("comparison", "robustness") else ())
        entry = reader.table(table[kind], where, required=required, optional=optional)
        value: dict[str, Any] = {
            "metrics": _names(
                reader, entry.get("metrics", list(metrics)), f"{where}.metrics", metrics, "metric"
            )
        }
        if "designs" in entry:
            from ..analysis.comparison import DESIGN_NAMES

            value["designs"] = _names(
                reader, entry["designs"], f"{where}.designs", DESIGN_NAMES, "design"
            )
        if kind == "simulation":
            value["law"] = reader.string(entry["law"], f"{where}.law")
        if kind == "placement" and not has_placement:
            raise reader.error(where, "the base design has no [placement] table to search")
        compute[kind] = value
    if not compute:
        raise reader.error("compute", "asks for nothing (modes = false and no other table)")
    return compute


def _fingerprint(design_data: dict[str, Any], compute: dict[str, Any]) -> str:
    text = json.dumps(
        {"design": design_data, "compute": compute},
        sort_keys=True,
        separators=(",", ":"),
        default=str,
    )
    return hashlib.sha256(text.encode()).hexdigest()


def _check_distinct(reader: Reader, parameters: Sequence[Parameter]) -> None:
    """Refuse two keys for one value (``k[0][0]`` and ``k[0][00]``) or one
    inside another (``plant.k`` and ``plant.k[0][0]``)."""
    paths: dict[tuple[str | int, ...], str] = {}
    for parameter in parameters:
        path = tuple(_split(parameter.key))
        for other, key in paths.items():
            shorter, longer = sorted((path, other), key=len)
            if longer[: len(shorter)] == shorter:
                raise reader.error(
                    f'parameters."{parameter.key}"',
                    f'sets the same value as parameters."{key}"'
                    if len(path) == len(other)
                    else f'overlaps parameters."{key}" (one is inside the other)',
                )
        paths[path] = parameter.key


def _split(key: str) -> list[str | int]:
    """``"plant.inertia[0]"`` -> ``["plant", "inertia", 0]``."""
    parts: list[str | int] = []
    for name in key.split("."):
        base, *indices = name.split("[")
        parts.append(base)
        parts.extend(int(index.rstrip("]")) for index in indices)
    return parts


def _scaled(base: object, factor: float, key: str) -> object:
    """Every number of `base` (a number or nested lists) times `factor`."""
    if isinstance(base, bool):
        raise DesignFileError(f"{key}: a relative parameter scales numbers; the base is a boolean")
    if isinstance(base, (int, float)):
        return base * factor
    if isinstance(base, list):
        return [_scaled(item, factor, key) for item in base]
    raise DesignFileError(
        f"{key}: a relative parameter scales numbers; the base design holds {kind_of(base)}"
    )


def _select_actuators(data: dict[str, Any], names: object, key: str) -> dict[str, Any]:
    pool = {**data.get("actuators", {}), **data.get("placement", {}).get("candidates", {})}
    if not isinstance(names, list) or not all(isinstance(name, str) for name in names):
        raise DesignFileError(f"{key}: expected a list of actuator names; got {kind_of(names)}")
    missing = [name for name in names if name not in pool]
    if missing:
        raise DesignFileError(
            f"{key}: no actuator or placement candidate {', '.join(missing)} in the base design"
        )
    return {name: pool[name] for name in names}


def apply_case(
    design_data: dict[str, Any],
    case: Mapping[str, Any],
    design_path: str | os.PathLike[str] = "design",
) -> dict[str, Any]:
    """A copy of `design_data` with the values of `case` set (``{key: value}``).

    Parameters
    ----------
    design_data : dict
        The base design's data (left as is).
    case : mapping
        Key path to value; a relative value as ``("relative", factor)``
        (`marked`).
    design_path : str or os.PathLike
        Names the design in messages.

    Returns
    -------
    dict
        The case's design data.

    Raises
    ------
    DesignFileError
        If a key's path does not lead to a value of the base design (naming
        the first part missing), or a relative value scales no number.
    """
    data = json.loads(json.dumps(design_data, default=str))  # a deep copy of plain data
    for key, value in case.items():
        where = f'{design_path}: parameters."{key}"'
        if key == "actuators":
            data["actuators"] = _select_actuators(data, value, where)
            continue
        parts = _split(key)
        node = data
        for depth, part in enumerate(parts[:-1]):
            node = _step(node, part, parts[: depth + 1], key, design_path)
        last = parts[-1]
        present = (isinstance(node, dict) and last in node) or (
            isinstance(node, list) and isinstance(last, int) and last < len(node)
        )
        if isinstance(value, tuple):  # a relative parameter: ("relative", factor)
            if not present:
                raise DesignFileError(
                    f"{where}: the base design has no {key} to scale (a relative parameter "
                    "multiplies the base design's value)"
                )
            node[last] = _scaled(node[last], value[1], where)
        elif isinstance(node, dict) and isinstance(last, str):
            node[last] = value
        elif present:
            node[last] = value
        elif not isinstance(node, (dict, list)):
            shown = ".".join(str(p) for p in parts[:-1])
            raise DesignFileError(f"{where}: {shown} is {kind_of(node)}, not a table or a list")
        else:
            raise DesignFileError(f"{where}: the base design has no item {last} to set")
    return data


def _step(
    node: object,
    part: str | int,
    path: list[str | int],
    key: str,
    design_path: str | os.PathLike[str],
) -> Any:
    shown = ".".join(str(p) for p in path)
    if isinstance(node, dict) and isinstance(part, str):
        if part not in node:
            raise DesignFileError(
                f'{design_path}: parameters."{key}": the base design has no {shown}'
                + (f" (it has: {', '.join(sorted(map(str, node)))})" if node else "")
            )
        return node[part]
    if isinstance(node, list) and isinstance(part, int):
        if part >= len(node):
            raise DesignFileError(
                f'{design_path}: parameters."{key}": {shown} is past the end ({len(node)} items)'
            )
        return node[part]
    raise DesignFileError(
        f'{design_path}: parameters."{key}": {shown} is not '
        + ("a table" if isinstance(part, str) else "a list")
    )


def marked(case: Mapping[str, Any], relative: Collection[str]) -> dict[str, Any]:
    """`case` with the values of the keys in `relative` marked for
    `apply_case` as factors (``("relative", f)``).

    Parameters
    ----------
    case : mapping
        Key to value.
    relative : collection of str
        The keys whose values multiply the base design's.

    Returns
    -------
    dict
    """
    return {key: ("relative", value) if key in relative else value for key, value in case.items()}


def case_values(spec: StudySpec, case: Mapping[str, Any]) -> dict[str, Any]:
    """`case` with each relative value of `spec` marked (`marked`).

    Parameters
    ----------
    spec : StudySpec
    case : mapping
        One of `StudySpec.cases`.

    Returns
    -------
    dict
    """
    return marked(case, spec.relative)


#: Values of one list parameter checked against the schema when the file is read.
CHECKED_VALUES = 1000


def _probes(parameter: Parameter) -> tuple[Any, ...]:
    """The values of `parameter` checked when the file is read: every value of
    a list (up to `CHECKED_VALUES`), a grid's ends, a random one's bounds (its
    mean if unbounded)."""
    if parameter.distribution == "list":
        return parameter.values[:CHECKED_VALUES]
    if parameter.distribution == "grid":
        return (parameter.values[0], parameter.values[-1])
    if parameter.low is not None:
        return (parameter.low, parameter.high)
    return (parameter.mean,)


def _check_values(spec: StudySpec, path: Path) -> None:
    """Set each parameter's `_probes`, the others at their first, into the
    base design and check it: a key that leads nowhere or a value the schema
    refuses is reported now, naming the key, not as every case's failure."""
    from ..designs import design_from_data

    first = {p.key: _probes(p)[0] for p in spec.parameters}
    for parameter in spec.parameters:
        for value in _probes(parameter):
            case = {**first, parameter.key: value}
            data = apply_case(spec.design_data, case_values(spec, case), path)
            try:
                design_from_data(data, spec.design_path)
            except DesignFileError as error:
                shown = _short(value) if not isinstance(value, str) else repr(value)
                raise DesignFileError(
                    f'{path}: parameters."{parameter.key}" = {shown} does not make a valid '
                    f"design: {error}"
                ) from None


def read_study(path: str | os.PathLike[str], *, max_bytes: int = MAX_FILE_BYTES) -> StudySpec:
    """Read and check a study file (see the module): a `StudySpec`.

    The base design is read and checked as `load_design` does, and each
    parameter's values (`_probes`: every value of a list, a grid's ends, a
    random parameter's bounds) are set into it and checked too, so that a
    key that leads nowhere or a value the schema refuses is reported now,
    naming the key, rather than as every case's failure.

    Parameters
    ----------
    path : str or os.PathLike
        The study file.
    max_bytes : int, optional
        The largest file read (the study file and the base design's).

    Returns
    -------
    StudySpec

    Raises
    ------
    DesignFileError
        Naming the file and the key.
    """
    from ..designs import load_design

    data, reader = read_toml(path, max_bytes, what="study file")
    path = Path(path)
    reader.table(
        data,
        None,
        required=("name", "design", "parameters", "compute"),
        optional=("description", "samples", "seed", "batch", "report"),
    )
    name = reader.string(data["name"], "name")
    if not re.match(r"^[A-Za-z0-9_.-]{1,80}$", name):
        raise reader.error("name", f"expected letters, digits, _ . - (up to 80); got {name!r:.40}")
    description = reader.string(data.get("description", ""), "description", text=True)
    design_name = reader.string(data["design"], "design")
    if not design_name.strip():
        raise reader.error("design", "expected the base design file's name; got an empty string")
    design_path = Path(os.path.normpath(path.parent / design_name))
    try:
        base = load_design(design_path)  # checked as a design file, errors naming it
        design_data, _ = read_toml(design_path)
    except DesignFileError as error:
        raise reader.error("design", f"the base design: {error}") from None
    parameters = _read_parameters(reader, data["parameters"])
    samples, seed = _read_samples(reader, data, parameters)
    batch = reader.integer(data["batch"], "batch", 1, 10_000) if "batch" in data else None
    compute = _read_compute(reader, data["compute"], base.placement is not None)
    _check_compute(reader, compute, base, parameters)
    report = _read_report(reader, data["report"], compute) if "report" in data else {}
    spec = StudySpec(
        name=name,
        description=description,
        path=path,
        design_path=design_path,
        design_data=design_data,
        parameters=parameters,
        samples=samples,
        seed=seed,
        compute=compute,
        batch=batch,
        report=report,
        fingerprint=_fingerprint(design_data, compute),
    )
    if spec.count > MAX_CASES:
        raise reader.error("parameters", f"make {spec.count:,} cases; the limit is {MAX_CASES:,}")
    _check_values(spec, path)
    return spec


def _read_parameters(reader: Reader, value: object) -> tuple[Parameter, ...]:
    """``[parameters]``: at least one, each checked, no two setting one value."""
    table = reader.table(
        value,
        "parameters",
        optional=tuple(value) if isinstance(value, dict) else (),
    )
    if not table:
        raise reader.error("parameters", "varies nothing; give at least one parameter")
    parameters = tuple(_read_parameter(reader, key, value) for key, value in table.items())
    _check_distinct(reader, parameters)
    return parameters


def _read_samples(
    reader: Reader, data: dict[str, Any], parameters: Sequence[Parameter]
) -> tuple[int, int | None]:
    """``(samples, seed)``: required with random parameters, refused without."""
    if any(p.is_random for p in parameters):
        for required in ("samples", "seed"):
            if required not in data:
                raise reader.error(
                    required, "required with random parameters (uniform, normal, log_uniform)"
                )
        samples = reader.integer(data["samples"], "samples", 1, MAX_CASES)
        seed = reader.integer(data["seed"], "seed", 0, 2**63 - 1)
        return samples, seed
    for unused in ("samples", "seed"):
        if unused in data:
            raise reader.error(unused, "only used with random parameters; none is random")
    return 1, None


def _check_compute(
    reader: Reader, compute: dict[str, Any], base: "Design", parameters: Sequence[Parameter]
) -> None:
    """What ``[compute]`` asks of the base design and the parameters, checked."""
    if "robustness" in compute and "comparison" in compute:
        raise reader.error(
            "compute",
            "comparison (designs made on each case's plant) and robustness (the base "
            "design's, run on each case's plant) name their metrics alike; run them as two "
            "studies",
        )
    if "robustness" in compute:
        if base.actuators is None or base.simulation is None:
            raise reader.error(
                "compute.robustness",
                "needs a base design with [actuators] and [simulation] (its designs run)",
            )
        others = [p.key for p in parameters if not p.key.startswith("plant.")]
        if others:
            raise reader.error(
                "compute.robustness",
                "the designs are the base design's, run on each case's plant: only plant "
                f"parameters may vary (got {', '.join(others)})",
            )
    if "comparison" in compute and (base.actuators is None or base.simulation is None):
        raise reader.error(
            "compute.comparison", "needs a base design with [actuators] and [simulation]"
        )
    for kind in ("comparison", "robustness"):
        if kind in compute:
            from ..analysis.comparison import available_designs

            made = available_designs(base)
            missing = [name for name in compute[kind].get("designs", ()) if name not in made]
            if missing:
                raise reader.error(
                    f"compute.{kind}.designs",
                    f"the base design makes no {', '.join(missing)} (its laws and [observer] "
                    f"make {', '.join(made)})",
                )
    if "simulation" in compute:
        law = compute["simulation"]["law"]
        if law not in base.laws:
            raise reader.error(
                "compute.simulation.law",
                f"no law {law!r} in the base design (known: {', '.join(base.laws) or 'none'})",
            )
        if base.simulation is None:
            raise reader.error("compute.simulation", "needs a base design with [simulation]")


def _read_report(reader: Reader, table: object, compute: dict[str, Any]) -> dict[str, Any]:
    """``[report]``: ``pareto``, two different metrics of those computed."""
    report: dict[str, Any] = {}
    entry = reader.table(table, "report", optional=("pareto",))
    if "pareto" in entry:
        pareto = reader.strings(entry["pareto"], "report.pareto")
        if len(pareto) != 2 or pareto[0] == pareto[1]:
            raise reader.error("report.pareto", "expected two different metric names")
        known = sorted(
            {m for entry in compute.values() if isinstance(entry, dict) for m in entry["metrics"]}
        )
        if not set(pareto) <= set(known):
            raise reader.error(
                "report.pareto", f"expected two of the computed metrics ({', '.join(known)})"
            )
        report["pareto"] = list(pareto)
    return report
