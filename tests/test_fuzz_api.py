"""Hostile API calls (tests/fuzz_api.py): every one raises a `WorkbenchError`
naming the argument, what was expected and what came, in one short line;
no flag is read by its truth value, no pole parsed from a string, no
argument of the wrong kind reaches an ``AttributeError``, and no message
echoes more than a few dozen characters of what the user gave.

tests/test_fuzz.py's `_api_cases` holds the earlier API cases; these are
issue 29's (points 7 and 8) and the sweep over every public function.
"""

import contextlib
import io
import re

import fuzz_api
import numpy as np
import pytest

import workbench as wb
import workbench.commands as commands
from workbench import errors
from workbench.cli import main

#: Built-in errors that must never escape an API call bare.
BARE = (AttributeError, TypeError, KeyError, IndexError, ValueError)


@pytest.fixture(scope="module")
def o(tmp_path_factory):
    return fuzz_api.objects(tmp_path_factory.mktemp("fuzz_api"))


def _one_short_line(error):
    message = str(error)
    assert "\n" not in message, message[:200]
    assert len(message) <= fuzz_api.MAX_MESSAGE, f"{len(message)} characters: {message[:200]}"
    return message


# ---------------------------------------------------------------------------
# the named cases


CASES = fuzz_api.cases()


@pytest.mark.parametrize("case", CASES, ids=[case.name for case in CASES])
def test_api_case(case, o):
    with pytest.raises(case.error) as caught:
        case.call(o)
    assert isinstance(caught.value, errors.WorkbenchError)
    assert re.search(case.match, _one_short_line(caught.value)), str(caught.value)[:300]


def test_write_report_refuses_a_flag_before_writing(o):
    out = o.folder / "refused"
    with pytest.raises(errors.ArgumentTypeError, match="force"):
        wb.write_report(o.design, out, force="no")
    with pytest.raises(errors.ArgumentTypeError, match="design must be a Design or the path"):
        wb.write_report(None, out)
    assert not out.exists()
    assert not [path for path in o.folder.iterdir() if "refused" in path.name]


# ---------------------------------------------------------------------------
# flags: every bool-annotated parameter of the public API


def test_every_flag_of_the_public_api_has_a_call():
    """A new flag without a call here fails: no flag can be forgotten."""
    found = fuzz_api.public_flags()
    listed = set(fuzz_api.flag_calls())
    assert found == listed, (
        f"flags without a call in fuzz_api.flag_calls: {sorted(found - listed)}; "
        f"calls of no flag: {sorted(listed - found)}"
    )
    assert len(found) >= 12


FLAGS = sorted(fuzz_api.flag_calls())


@pytest.mark.parametrize("flag", FLAGS, ids=[f"{q}({p})" for q, p in FLAGS])
@pytest.mark.parametrize("value", ["no", "false", "", 0, 1, None, [True], np.array([True])])
def test_a_flag_that_is_not_a_bool_is_refused(flag, value, o):
    qualname, parameter = flag
    if value is None and _optional(qualname, parameter):
        pytest.skip("None means the default here")
    call = fuzz_api.flag_calls()[flag]
    with pytest.raises(errors.ArgumentTypeError) as caught:
        call(o, value)
    message = _one_short_line(caught.value)
    assert message.startswith(f"{parameter} must be True or False (a bool); got "), message


def _optional(qualname, parameter):
    function = dict(fuzz_api.public_callables())[qualname]
    return fuzz_api.type_hints(function)[parameter] is not bool


@pytest.mark.parametrize(
    "flag",
    [flag for flag in FLAGS if flag not in fuzz_api.HEAVY_FLAGS],
    ids=[f"{q}({p})" for q, p in FLAGS if (q, p) not in fuzz_api.HEAVY_FLAGS],
)
def test_numpy_bools_are_flags(flag, o):
    call = fuzz_api.flag_calls()[flag]
    call(o, np.bool_(False))
    call(o, False)


def test_string_flags_no_longer_give_unstable_designs(o):
    """The issue's cases: 'no' and 'false' placed poles at +1."""
    right = -o.poles.conj()  # the mirror images: real parts +2
    for call in (
        lambda flag: wb.design_observer(o.modes, o.sensors, right, allow_unstable=flag).achieved,
        lambda flag: (
            wb.design_pole_placement(o.system, o.actuators, right, allow_unstable=flag).poles
        ),
    ):
        for text in ("no", "false", "False", "0"):
            with pytest.raises(errors.ArgumentTypeError, match="allow_unstable"):
                call(text)
        with pytest.raises(errors.UnstableDesignError):
            call(False)
        assert call(True).real.max() > 0  # asked for, and given


def test_numeric_poles_are_accepted(o):
    as_list = [complex(pole) for pole in o.poles]
    pairs = [value for pole in o.poles[::2] for value in (pole, np.conj(pole))]
    for poles in (o.poles, as_list, np.array(as_list, dtype=np.complex64), pairs, tuple(as_list)):
        observer = wb.design_observer(o.modes, o.sensors, poles)
        assert observer.max_pole_error < 1e-6
    real = np.array([-1.0, -2.0, -3.0, -4.0])
    assert wb.design_pole_placement(o.system, o.actuators, real).max_pole_error < 1e-6
    assert wb.design_pole_placement(o.system, o.actuators, [-1, -2, -3, -4]).max_pole_error < 1e-6


# ---------------------------------------------------------------------------
# the sweep: every argument of every public function, replaced


def test_the_sweep_covers_every_public_function():
    assert set(fuzz_api.SWEEP_CALLS) == set(fuzz_api.public_functions())
    swept = {(function, argument) for function, argument, _ in SWEEP}
    assert len(swept) > 100


SWEEP = fuzz_api.sweep_cases()


@pytest.mark.parametrize(
    ("function", "argument", "replacement"),
    SWEEP,
    ids=[f"{f}({a}={r})" for f, a, r in SWEEP],
)
def test_sweep(function, argument, replacement, o, tmp_path):
    arguments = fuzz_api.SWEEP_CALLS[function](o)
    if function == "write_report":
        arguments["out"] = tmp_path / "report"
    arguments[argument] = fuzz_api.replacement_value(o, function, argument, replacement)
    try:
        getattr(wb, function)(**arguments)
    except errors.WorkbenchError as error:
        message = _one_short_line(error)
        if replacement != "str" and not isinstance(error, errors.DesignFileError):
            assert argument in message, message
    except BARE as error:
        pytest.fail(f"bare {type(error).__name__}: {error}")
    else:
        if replacement != "str":  # None and foreign objects are never a valid argument here
            pytest.fail("accepted")
    if function == "write_report":
        assert not (tmp_path / "report").exists()


# ---------------------------------------------------------------------------
# 9 MB of user text, through a design file


LONG = fuzz_api.long_text_files()


@pytest.mark.parametrize(("name", "text", "key"), LONG, ids=[name for name, _, _ in LONG])
def test_a_9_mb_name_gives_a_short_line(name, text, key, tmp_path):
    path = tmp_path / "long.toml"
    path.write_text(text)
    before = sorted(tmp_path.iterdir())
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        status = main(["modes", str(path)])
    lines = err.getvalue().splitlines()
    assert status == 2
    assert len(lines) == 1 and lines[0].startswith("workbench: error: "), lines[:3]
    assert len(lines[0]) < 400, lines[0][:400]
    assert re.search(key, lines[0]), lines[0]
    assert sorted(tmp_path.iterdir()) == before


def test_the_cli_bounds_any_message(capsys, monkeypatch):
    """The last resort: a message that quotes user text unshortened."""

    def refuse(args):
        raise errors.ArgumentError("x" * 100_000)

    monkeypatch.setattr(commands, "modes", refuse)
    status = main(["modes", "anything.toml"])
    line = capsys.readouterr().err.strip()
    assert status == 2
    assert len(line) <= 2100 and line.endswith("(100000 characters)"), line[-80:]


def test_the_quoting_helpers():
    from workbench.display import listed, quoted, shortened

    assert quoted("x") == "'x'" and shortened("x") == "x"
    assert quoted("a" * 81) == f"'{'a' * 79}…' (81 characters)"
    assert shortened("a" * 81) == f"{'a' * 79}… (81 characters)"
    assert len(quoted(fuzz_api.BIG)) < 110 and len(shortened(fuzz_api.BIG, 40)) < 70
    assert shortened("a\nb\x1b") == "a\\nb\\x1b" and quoted("a\nb") == "'a\\nb'"
    assert listed(["x", "y"]) == "x, y" and listed(["x"], quote=True) == "'x'"
    assert listed(map(str, range(20))) == "0, 1, 2, 3, 4, 5, 6, 7, ... and 12 more"
