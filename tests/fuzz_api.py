"""Hostile API calls (issue 29, points 7 and 8): flags that are not bools,
poles that are not numbers, arguments of the wrong kind, and user text of
megabytes echoed in messages.

`objects` builds the small plants every call uses (designs/rotor.toml, the
same rotor with placement candidates, a 3-mass spinning chain); `cases`
lists the named cases, `flag_calls` one call per boolean flag of the
public API, `sweep_cases` every (function, argument, replacement) of the
argument sweep, and `long_text_files` design files that carry a 9 MB name.
"""

import dataclasses
import inspect
import os
import types
import typing
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace

import numpy as np

import workbench as wb
from workbench import errors
from workbench.plant.structures import spinning_chain

ROOT = Path(__file__).resolve().parents[1]
ROTOR = ROOT / "designs" / "rotor.toml"
RELAY_SWEEP = ROOT / "designs" / "studies" / "relay_sweep.toml"

#: The rotor with two placement candidates (the placement functions' design).
PLACED = (
    ROTOR.read_text()
    + """
[placement]
count = 1
criterion = "gramian"

[placement.candidates.Gx]
unit = "N"
influence = { x = 1.0 }

[placement.candidates.Gy]
unit = "N"
influence = { y = 1.0 }
"""
)

#: A name of 9 MiB: the message that echoes it must stay one short line.
BIG = "a" * (9 * 2**20)

#: How `quoted` shows `BIG`.
BIG_SHOWN = rf"'a+…' \({len(BIG)} characters\)"

#: Longest message a hostile call may give.
MAX_MESSAGE = 600


def objects(folder):
    """The plants, designs and results the calls take, built once: a namespace."""
    folder = Path(folder)
    placed_file = folder / "placed.toml"
    placed_file.write_text(PLACED)
    design = wb.load_design(ROTOR)
    modes = design.modes()
    system = modes.system
    actuators = design.actuators
    observer = wb.design_observer(modes, design.observer.sensors, design.observer.poles)
    law = design.law("damp", modes=modes)
    placed = wb.load_design(placed_file)
    return SimpleNamespace(
        folder=folder,
        design=design,
        modes=modes,
        system=system,
        actuators=actuators,
        sensors=design.observer.sensors,
        poles=design.observer.poles,
        observer=observer,
        law=law,
        loop=design.closed_loop("damp", modes=modes),
        realization=wb.realize(modes, actuators, law),
        lqr=wb.design_lqr(system, actuators),
        chain=spinning_chain(3),
        spacecraft=wb.DualSpinSpacecraft.paper_1979(),
        placed=placed,
        problem=wb.placement_problem(placed),
        times=np.linspace(0.0, 1.0, 11),
    )


# ---------------------------------------------------------------------------
# named cases


@dataclass(frozen=True)
class ApiCase:
    """A hostile call, the error it must raise and what its message must say."""

    name: str
    call: Callable[[SimpleNamespace], object]
    error: type[errors.WorkbenchError]
    match: str


def _string_poles(o):
    return [str(complex(pole)).strip("()") for pole in o.poles]


def cases():
    """The named hostile API cases: the issue's examples and their neighbours."""
    flag = errors.ArgumentTypeError
    return [
        # point 7: flags that are not bools
        ApiCase(
            "design_observer allow_unstable='no'",
            lambda o: wb.design_observer(o.modes, o.sensors, -o.poles.conj(), allow_unstable="no"),
            flag,
            r"allow_unstable must be True or False \(a bool\); got 'no'",
        ),
        ApiCase(
            "design_pole_placement allow_unstable='false'",
            lambda o: wb.design_pole_placement(
                o.system, o.actuators, -o.poles.conj(), allow_unstable="false"
            ),
            flag,
            r"allow_unstable must be True or False \(a bool\); got 'false'",
        ),
        ApiCase(
            "design_coupled_observer allow_unstable=0",
            lambda o: wb.design_coupled_observer(
                o.system, o.actuators, o.sensors, o.poles, allow_unstable=0
            ),
            flag,
            "allow_unstable must be True or False .*; got int 0",
        ),
        ApiCase(
            "write_report force='yes'",
            lambda o: wb.write_report(o.design, o.folder / "forced", force="yes"),
            flag,
            "force must be True or False",
        ),
        # point 7: poles that are not numbers
        ApiCase(
            "design_observer string poles",
            lambda o: wb.design_observer(o.modes, o.sensors, _string_poles(o)),
            flag,
            r"poles must be an array of numbers; got strings \(",
        ),
        ApiCase(
            "design_observer poles '1+2j'",
            lambda o: wb.design_observer(o.modes, o.sensors, "1+2j"),
            flag,
            "poles must be an array of numbers; got '1\\+2j'",
        ),
        ApiCase(
            "design_observer poles bytes",
            lambda o: wb.design_observer(o.modes, o.sensors, b"-1+2j"),
            flag,
            "poles must be an array of numbers; got bytes",
        ),
        ApiCase(
            "design_observer poles None",
            lambda o: wb.design_observer(o.modes, o.sensors, None),
            flag,
            "poles must be an array of numbers; got None",
        ),
        ApiCase(
            "design_observer poles holding None",
            lambda o: wb.design_observer(o.modes, o.sensors, [None, *o.poles[1:]]),
            flag,
            "poles must be an array of numbers; it holds None",
        ),
        ApiCase(
            "design_observer poles holding an object",
            lambda o: wb.design_observer(o.modes, o.sensors, [object(), *o.poles[1:]]),
            flag,
            "poles must be an array of numbers; it holds object",
        ),
        ApiCase(
            "design_observer boolean poles",
            lambda o: wb.design_observer(o.modes, o.sensors, [True] * 4),
            flag,
            "poles must be an array of numbers; got booleans",
        ),
        ApiCase(
            "design_pole_placement string poles",
            lambda o: wb.design_pole_placement(o.system, o.actuators, _string_poles(o)),
            flag,
            "poles must be an array of numbers",
        ),
        ApiCase(
            "design_coupled_observer string poles",
            lambda o: wb.design_coupled_observer(
                o.system, o.actuators, o.sensors, np.array(_string_poles(o))
            ),
            flag,
            "poles must be an array of numbers",
        ),
        ApiCase(
            "design_observer poles 1e400",
            lambda o: wb.design_observer(o.modes, o.sensors, [10**400, *o.poles[1:]]),
            errors.NonFiniteError,
            "poles holds a number too large",
        ),
        # point 8: the raw Python errors
        ApiCase(
            "design_observer(modes, None, poles)",
            lambda o: wb.design_observer(o.modes, None, o.poles),
            flag,
            r"sensors must be a sequence of coordinate names \(a list of str\); got None",
        ),
        ApiCase(
            "compare(design, modes=<a GyroscopicSystem>)",
            lambda o: wb.compare(o.design, modes=o.system),
            flag,
            "modes must be a ModalBasis .*; got GyroscopicSystem",
        ),
        ApiCase(
            "compare(design, progress=None)",
            lambda o: wb.compare(o.design, progress=None),
            flag,
            r"progress must be a workbench.progress.Progress \(or QUIET for none\); got None",
        ),
        ApiCase(
            "design.closed_loop(modes=<a GyroscopicSystem>)",
            lambda o: o.design.closed_loop("damp", modes=o.system),
            flag,
            "modes must be a ModalBasis .*; got GyroscopicSystem",
        ),
        ApiCase(
            "design.law(['damp'])",
            lambda o: o.design.law(["damp"]),
            flag,
            r"name must be a str \(a name of \[laws\]\); got list",
        ),
        ApiCase(
            "realize(observer='x')",
            lambda o: wb.realize(o.modes, o.actuators, o.law, observer="x"),
            flag,
            "observer must be an ObserverDesign or None; got 'x'",
        ),
        ApiCase(
            "frequency_responses pairs of one name",
            lambda o: wb.frequency_responses(o.system, o.actuators, [("Fx",)]),
            errors.ArgumentError,
            r"pairs\[0\] must be an \(input, output\) pair; got 1 names",
        ),
        ApiCase(
            "comparison value with an unhashable key",
            lambda o: wb.compare(o.design, o.modes, only=["modal_proportional"]).value(
                "modal_proportional", ["fuel"]
            ),
            errors.ArgumentError,
            r"no metric \"\['fuel'\]\"",
        ),
        # point 8: user text of 9 MB, quoted shortened
        ApiCase(
            "design_observer with a 9 MB sensor",
            lambda o: wb.design_observer(o.modes, [BIG], o.poles),
            errors.ArgumentError,
            "sensors name unknown coordinate.s. " + BIG_SHOWN,
        ),
        ApiCase(
            "design.law with a 9 MB name",
            lambda o: o.design.law(BIG),
            errors.DesignFileError,
            "no law " + BIG_SHOWN,
        ),
        ApiCase(
            "GyroscopicSystem with a 9 MB coordinate",
            lambda o: wb.GyroscopicSystem(
                np.eye(1), np.zeros((1, 1)), np.eye(1), coordinates=[BIG + "-"]
            ),
            errors.ArgumentError,
            r"coordinates must be identifiers .*; got 'a+…' \(9437185 characters\)",
        ),
        ApiCase(
            "Actuators on a 9 MB coordinate",
            lambda o: wb.Actuators.from_columns(o.system, {"F": {BIG: 1.0}}),
            errors.ArgumentError,
            "actuator 'F' acts on unknown coordinate " + BIG_SHOWN,
        ),
        ApiCase(
            "simulation signal with a 9 MB name",
            lambda o: wb.simulate(
                o.loop, o.design.simulation.initial_state, o.times, band=0.01
            ).signal(BIG),
            errors.ArgumentError,
            "no signal " + BIG_SHOWN,
        ),
        ApiCase(
            "design_observer method of 9 MB",
            lambda o: wb.design_observer(o.modes, o.sensors, o.poles, method=BIG),
            errors.ArgumentError,
            "method must be one of .*; got " + BIG_SHOWN,
        ),
    ]


# ---------------------------------------------------------------------------
# flags


def flag_calls():
    """``{(qualified name, flag): call(objects, value)}``: one call per boolean
    flag of the public API (`public_flags` must find no other)."""
    return {
        ("Actuators.to_statespace", "input_disturbances"): lambda o, v: o.actuators.to_statespace(
            o.system, input_disturbances=v
        ),
        ("ActuatedDesign.closed_loop_on", "input_disturbances"): lambda o, v: o.lqr.closed_loop_on(
            o.system, input_disturbances=v
        ),
        ("Design.__init__", "allow_unstable"): lambda o, v: dataclasses.replace(
            o.design, allow_unstable=v
        ),
        ("Design.closed_loop", "observer"): lambda o, v: o.design.closed_loop(
            "damp", modes=o.modes, observer=v
        ),
        ("build_report", "timings"): lambda o, v: wb.build_report(o.design, timings=v),
        ("write_report", "force"): lambda o, v: wb.write_report(
            o.design, o.folder / "flagged", force=v
        ),
        ("write_report", "timings"): lambda o, v: wb.write_report(
            o.design, o.folder / "flagged", timings=v
        ),
        ("design_observer", "allow_unstable"): lambda o, v: wb.design_observer(
            o.modes, o.sensors, o.poles, allow_unstable=v
        ),
        ("design_pole_placement", "allow_unstable"): lambda o, v: wb.design_pole_placement(
            o.system, o.actuators, o.poles, allow_unstable=v
        ),
        ("design_coupled_observer", "allow_unstable"): lambda o, v: wb.design_coupled_observer(
            o.system, o.actuators, o.sensors, o.poles, allow_unstable=v
        ),
        ("place_actuators", "reach_all"): lambda o, v: wb.place_actuators(o.placed, reach_all=v),
        ("placement_curve", "reach_all"): lambda o, v: wb.placement_curve(
            o.placed, [1], reach_all=v
        ),
        ("Study.store", "read_only"): lambda o, v: wb.Study.from_file(
            RELAY_SWEEP, store=o.folder / "flag.sqlite"
        ).store(read_only=v),
    }


#: Flags whose calls compute a whole report when accepted: the sweep only
#: checks that they refuse (accepting costs seconds).
HEAVY_FLAGS = {("build_report", "timings"), ("write_report", "force"), ("write_report", "timings")}


class _AnyAttribute(type):
    def __getattr__(cls, name):
        return object


class _TypeCheckingOnly(metaclass=_AnyAttribute):
    """A name only imported for type checking: a type, and a module whose
    every attribute (``control.StateSpace``) is `object`."""


def type_hints(function):
    """`typing.get_type_hints` of `function`, names only imported for type
    checking (``Client``, ``Figure``, ``control``) taken as `_TypeCheckingOnly`."""
    missing = {}
    for _ in range(10):
        try:
            return typing.get_type_hints(function, localns=missing)
        except NameError as error:
            missing[error.name] = _TypeCheckingOnly
    raise AssertionError(f"cannot resolve the annotations of {function.__qualname__}")


def _allows(hint, *kinds):
    """Whether the annotation `hint` admits one of `kinds` (unions looked into)."""
    if hint in kinds:
        return True
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        return any(_allows(arg, *kinds) for arg in typing.get_args(hint))
    return isinstance(origin, type) and origin in kinds


def _is_flag(hint):
    """``bool`` or ``bool | None``."""
    if hint is bool:
        return True
    args = typing.get_args(hint)
    return bool in args and set(args) <= {bool, type(None)}


def public_callables():
    """``[(qualified name, function)]``: the functions of `workbench.__all__`
    and the public methods (and constructors) of its classes, each once."""
    found, seen = [], set()
    for name in wb.__all__:
        if name == "__version__":
            continue
        value = getattr(wb, name)
        if isinstance(value, type) and issubclass(value, BaseException):
            continue
        if isinstance(value, type):
            members = []
            for attribute in dir(value):
                if attribute.startswith("_") and attribute != "__init__":
                    continue
                member = inspect.getattr_static(value, attribute)
                if isinstance(member, (staticmethod, classmethod)):
                    member = member.__func__
                if inspect.isfunction(member):
                    members.append(member)
        else:
            members = [value]
        for member in members:
            if member not in seen:
                seen.add(member)
                found.append((member.__qualname__, member))
    return found


def public_flags():
    """``{(qualified name, parameter)}``: every bool-annotated parameter of
    `public_callables`."""
    return {
        (qualname, parameter)
        for qualname, function in public_callables()
        for parameter, hint in type_hints(function).items()
        if parameter != "return" and _is_flag(hint)
    }


# ---------------------------------------------------------------------------
# the argument sweep


def _sweep_calls():
    """``{function: valid keyword arguments(objects)}``: a fast, valid call of
    every public function of `workbench.__all__`."""
    return {
        "build_report": lambda o: dict(design=o.design),
        "calibrate": lambda o: dict(model=o.spacecraft, targets=[1.0, 2.0], parameters="spin_rate"),
        "campbell_frequencies": lambda o: dict(
            m=o.system.m, g_unit=o.system.g, k=o.system.k, spin_rates=[0.0, 1.0]
        ),
        "campbell_locus": lambda o: dict(
            m=o.system.m, g_unit=o.system.g, k=o.system.k, spin_rates=[0.0, 1.0]
        ),
        "closed_loop": lambda o: dict(modes=o.modes, law=o.law, plant="modal"),
        "compare": lambda o: dict(design=o.design, modes=o.modes, only=["modal_proportional"]),
        "craig_bampton": lambda o: dict(system=o.chain, retained=["x1", "y1"], modes=2),
        "damping_gain_locus": lambda o: dict(
            modes=o.modes, rates=[0.1, 0.2], realization=o.realization
        ),
        "design_coupled_observer": lambda o: dict(
            system=o.system, actuators=o.actuators, sensors=o.sensors, poles=o.poles, modes=o.modes
        ),
        "design_lqr": lambda o: dict(
            system=o.system,
            actuators=o.actuators,
            state_weight=np.eye(4),
            control_weight=np.eye(2),
            modes=o.modes,
        ),
        "design_observer": lambda o: dict(modes=o.modes, sensors=o.sensors, poles=o.poles),
        "design_pole_placement": lambda o: dict(
            system=o.system, actuators=o.actuators, poles=o.poles, modes=o.modes
        ),
        "evaluate_placement": lambda o: dict(design=o.placed, names=["Gx"], problem=o.problem),
        "frequency_responses": lambda o: dict(
            system=o.system,
            actuators=o.actuators,
            pairs=[("Fx", "x")],
            designs=[o.lqr],
            omega=[1.0, 2.0],
            frequencies=o.modes.frequencies,
        ),
        "load_design": lambda o: dict(path=ROTOR),
        "modal_analysis": lambda o: dict(system=o.system, count=2),
        "observer_gain_locus": lambda o: dict(observer=o.observer, scales=[0.5, 1.0]),
        "parameter_locus": lambda o: dict(matrix=lambda p: np.diag([p, 2 * p]), values=[1.0, 2.0]),
        "place_actuators": lambda o: dict(
            design=o.placed,
            count=1,
            criterion="gramian",
            candidates=o.problem.candidates,
            designed_modes=2,
            exhaustive_limit=10,
            keep=2,
        ),
        "placement_curve": lambda o: dict(
            design=o.placed, counts=[1, 2], criterion="gramian", problem=o.problem
        ),
        "placement_problem": lambda o: dict(design=o.placed, designed_modes=2, modes=o.modes),
        "read_study": lambda o: dict(path=RELAY_SWEEP),
        "realizability_residual": lambda o: dict(
            modes=o.modes, forces=np.zeros((4, 11)), time=o.times
        ),
        "realization_table": lambda o: dict(modes=o.modes, actuators=o.actuators),
        "realize": lambda o: dict(
            modes=o.modes, actuators=o.actuators, law=o.law, observer=o.observer, designed_modes=2
        ),
        "simulate": lambda o: dict(
            loop=o.loop, x0=o.design.simulation.initial_state, timepts=o.times, band=0.01
        ),
        "spin_rate_locus": lambda o: dict(
            system_at=lambda rate: o.system, spin_rates=[0.0, 1.0], design=o.lqr
        ),
        "unrealizable_share": lambda o: dict(modes=o.modes),
        "write_report": lambda o: dict(design=o.design),
    }


SWEEP_CALLS = _sweep_calls()

#: Arguments left out of the sweep, and why: they accept any value of the
#: kind tried (a name, a label, a path) or are the sweep's own folder.
NOT_SWEPT = {
    ("write_report", "out"): "any path is a folder to write (the sweep writes none)",
    ("campbell_locus", "name"): "a label, any text",
    ("parameter_locus", "parameter"): "a label, any text",
    ("parameter_locus", "name"): "a label, any text",
    ("calibrate", "parameters"): "a str is one parameter's name (refused later, as unknown)",
}

#: The replacements tried for every argument.
REPLACEMENTS = ("None", "str", "wrong type")


def public_functions():
    """The names of the functions (not classes) of `workbench.__all__`."""
    return sorted(
        name
        for name in wb.__all__
        if name != "__version__" and inspect.isfunction(getattr(wb, name))
    )


def sweep_cases():
    """``[(function, argument, replacement)]``: every argument of every public
    function, replaced by None (unless None is accepted), by a str (unless a
    str or a path is) and by a workbench object of a wrong kind."""
    found = []
    for name in public_functions():
        function = getattr(wb, name)
        hints = type_hints(function)
        for parameter in inspect.signature(function).parameters.values():
            if (name, parameter.name) in NOT_SWEPT:
                continue
            hint = hints.get(parameter.name, object)
            for replacement in REPLACEMENTS:
                if replacement == "None" and (
                    parameter.default is None or _allows(hint, None, type(None))
                ):
                    continue
                if replacement == "str" and _allows(hint, os.PathLike):
                    continue
                found.append((name, parameter.name, replacement))
    return found


def replacement_value(o, function, argument, replacement):
    """The value `replacement` stands for, for `argument` of `function`."""
    if replacement == "None":
        return None
    if replacement == "str":
        return "x"
    hint = type_hints(getattr(wb, function)).get(argument, object)
    # a plant where anything else is expected; a modal basis where a plant is
    return o.modes if _allows(hint, wb.GyroscopicSystem) else o.system


# ---------------------------------------------------------------------------
# design files with a 9 MB name


def long_text_files():
    """``[(name, design text, key regex)]``: the rotor with a 9 MB name where
    the file's text is echoed in the refusal."""
    rotor = ROTOR.read_text()
    return [
        (
            "coordinate",
            rotor.replace('coordinates = ["x", "y"]', f'coordinates = ["{BIG}", "y"]'),
            r"observer\.sensors: expected distinct coordinates among aaa+… \(9437184 characters\)",
        ),
        (
            "unknown key",
            rotor.replace("[comparison]", f"[comparison]\n{BIG} = 1"),
            r"comparison: unknown key\(s\): aaa+… \(9437184 characters\); allowed: band",
        ),
        (
            "sensor",
            rotor.replace('sensors = ["x", "y"]', f'sensors = ["{BIG}", "y"]'),
            r"observer\.sensors: .*; got 'aaa+…' \(9437184 characters\), 'y'",
        ),
        (
            "influence key",
            rotor.replace("influence = { x = 1.0 }", f"influence = {{ {BIG} = 1.0 }}"),
            r"actuators\.Fx\.influence: unknown key\(s\): aaa+… \(9437184 characters\)",
        ),
        (
            "law kind",
            rotor.replace('kind = "modal_damping"', f'kind = "{BIG}"'),
            r"laws\.damp\.kind: unknown kind 'aaa+…' \(9437184 characters\)",
        ),
        (
            "law name in the key",
            rotor.replace("[laws.damp]", f"[laws.{BIG}]").replace("rates = 0.8", 'rates = "x"'),
            r"laws\.aaa+… \(9437184 characters\)\.rates: expected a number",
        ),
        (
            "bad coordinate",
            rotor.replace('coordinates = ["x", "y"]', f'coordinates = ["{BIG}-", "y"]'),
            r"plant: coordinates must be identifiers .*; got 'aaa+…' \(9437185 characters\)",
        ),
        (
            "phase",
            rotor.replace("band = 0.002\n\n#", f'band = 0.002\nphase = "{BIG}"\n\n#', 1),
            r"simulation\.phase: unknown phase convention 'aaa+…' \(9437184 characters\)",
        ),
    ]
