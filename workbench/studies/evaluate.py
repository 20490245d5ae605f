"""One study case, computed: what a worker runs.

`evaluate_batch` is the task a Dask worker (or the serial loop) runs on a
batch of cases. A `Plan` carries all a worker needs -- the base design's
data, not its file, so that workers on other machines need no shared files.
What does not change from case to case is computed once per process and
kept (`_base`): the base design's modal analysis when no parameter touches
the plant, and, for robustness studies, the base design's controllers.

A case that raises is returned as failed with its error text; the others
of the batch go on. Metrics are plain JSON values: a number that is not
finite (say, the settling time of a run that does not settle) is ``None``.

Setting the environment variable ``WORKBENCH_STUDY_TRACE`` to a file name
makes every process append ``start <key> <pid> <time>`` and ``end <key>
<pid> <time>`` lines to it around each case (Unix time; a diagnostic: it
counts the computations of a run spread over processes and machines, and
the gaps between a worker's cases are the run's per-case overhead).
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import NumericalError
from ..numerics.threads import blas_threads_for
from ..runs import DesignFacts, finite_or_none, metric
from .spec import apply_case, marked

if TYPE_CHECKING:  # the designs and analyses are imported where a case needs them
    from ..designs import Design
    from ..laws import ActuatedDesign
    from ..plant import ModalBasis
    from ..schema import ComparisonSettings

__all__ = ["Plan", "evaluate_batch", "evaluate_case"]


@dataclass(frozen=True)
class Plan:
    """What a worker needs to compute a study's cases (small, picklable).

    Attributes
    ----------
    fingerprint : str
        The study's (`StudySpec.fingerprint`): the key of the per-process cache.
    design_data : dict
        The base design's data.
    design_path : str
        The base design file's name (for messages; not read).
    compute : dict
        `StudySpec.compute`.
    relative : tuple of str
        The keys whose values multiply the base design's.
    plant_fixed : bool
        No parameter changes the plant or its modal analysis: the base
        design's modes serve every case.
    """

    fingerprint: str
    design_data: dict[str, Any]
    design_path: str
    compute: dict[str, Any]
    relative: tuple[str, ...] = ()
    plant_fixed: bool = False


@dataclass(frozen=True, eq=False)
class _Base:
    design: Design
    modes: ModalBasis
    robust: dict[str, ActuatedDesign] | None  # for robustness studies
    settings: ComparisonSettings | None  # the comparison's, for robustness studies


#: Per process: a study's fingerprint to what its cases share.
_BASES: dict[str, _Base] = {}


def _base(plan: Plan) -> _Base:
    """The base design and what every case shares, once per process."""
    base = _BASES.get(plan.fingerprint)
    if base is not None:
        return base
    from ..analysis.comparison import build_designs, plan_comparison
    from ..designs import design_from_data

    design = design_from_data(plan.design_data, plan.design_path)
    modes = design.modes()
    robust = spec = None
    if "robustness" in plan.compute:
        only = plan.compute["robustness"].get("designs")
        comparison_plan = plan_comparison(design, modes, only)
        robust, _ = build_designs(comparison_plan)
        spec = comparison_plan.spec
    base = _Base(design=design, modes=modes, robust=robust, settings=spec)
    if len(_BASES) >= 4:
        _BASES.clear()
    _BASES[plan.fingerprint] = base
    return base


def _plain(value: object) -> object:
    """A JSON value of the store: finite numbers (bools as 0/1), strings; None for
    NaN and inf."""
    if isinstance(value, (bool, np.bool_)):
        return float(value)
    return finite_or_none(value)


def _comparison(
    design: Design, modes: ModalBasis | None, entry: Mapping[str, Any]
) -> dict[str, object]:
    from ..analysis.comparison import compare

    comparison = compare(design, modes, only=entry.get("designs"))
    names = entry.get("designs") or list(comparison.metrics.index)
    metrics: dict[str, object] = {}
    for name in names:
        if name not in comparison.metrics.index:
            raise NumericalError(f"the design has no {name} (its laws or tables do not make one)")
        row = comparison.metrics.loc[name]
        for key in entry["metrics"]:
            metrics[f"{name}.{key}"] = _plain(row[metric(key).label])
    return metrics


def _robustness(base: _Base, design: Design, entry: Mapping[str, Any]) -> dict[str, object]:
    """The base design's controllers on the case's plant."""
    true = design.system()
    simulation, spec, robust = base.design.simulation, base.settings, base.robust
    assert simulation is not None and spec is not None and robust is not None  # robustness study
    x0 = np.asarray(simulation.initial_state, dtype=float)
    timepts = simulation.timepts()
    metrics: dict[str, object] = {}
    for name, item in robust.items():
        max_real = None
        if item.is_linear:
            max_real = float(np.linalg.eigvals(item.closed_loop_matrix_on(true)).real.max())
        run = None
        if max_real is None or max_real < 0:
            try:
                run = item.respond(x0, timepts, spec.sample_time, spec.band, plant=true)
            except NumericalError:  # the response overflows: not stable, not settled
                run = None
        facts = DesignFacts(
            max_real_part=math.nan if max_real is None else max_real,
            force_limits=item.actuators.limits,
        )
        for key in entry["metrics"]:
            value = metric(key).value(run, facts)
            metrics[f"{name}.{key}"] = _plain(value)
    return metrics


def _simulation(design: Design, entry: Mapping[str, Any]) -> dict[str, object]:
    from ..simulation import simulate

    result = simulate(design, law=entry["law"])
    return {f"simulation.{key}": _plain(result.value(key)) for key in entry["metrics"]}


def _placement(design: Design, entry: Mapping[str, Any]) -> dict[str, object]:
    from ..analysis.placement import place_actuators

    placement = place_actuators(design)
    found: dict[str, object] = {
        "score": placement.score,
        "actuators": ", ".join(placement.actuators),
        "tried": placement.tried,
    }
    return {f"placement.{metric}": _plain(found[metric]) for metric in entry["metrics"]}


def evaluate_case(plan: Plan, parameters: Mapping[str, object]) -> dict[str, object]:
    """The metrics of one case; raises what the case raises.

    Parameters
    ----------
    plan : Plan
        The study's.
    parameters : mapping
        The case: parameter key to value (relative ones as factors).

    Returns
    -------
    dict
        Metric name (``"frequency.1"``, ``"lqr.settling_time"``,
        ``"simulation.fuel"``, ...) to a JSON value (None: not finite).
    """
    from ..designs import design_from_data

    base = _base(plan)
    case = marked(parameters, plan.relative)
    design = design_from_data(
        apply_case(plan.design_data, case, plan.design_path), plan.design_path
    )
    compute = plan.compute
    modes = None
    if "modes" in compute or "comparison" in compute:  # what takes a modal analysis
        modes = base.modes if plan.plant_fixed else design.modes()
    metrics: dict[str, object] = {}
    if "modes" in compute:
        assert modes is not None  # analysed above
        for r, frequency in enumerate(modes.frequencies, start=1):
            metrics[f"frequency.{r}"] = _plain(frequency)
    if "comparison" in compute:
        metrics.update(_comparison(design, modes, compute["comparison"]))
    if "robustness" in compute:
        metrics.update(_robustness(base, design, compute["robustness"]))
    if "simulation" in compute:
        metrics.update(_simulation(design, compute["simulation"]))
    if "placement" in compute:
        metrics.update(_placement(design, compute["placement"]))
    return metrics


def _trace(event: str, key: str) -> None:
    path = os.environ.get("WORKBENCH_STUDY_TRACE")
    if path:
        descriptor = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        try:
            os.write(descriptor, f"{event} {key} {os.getpid()} {time.time():.6f}\n".encode())
        finally:
            os.close(descriptor)


def evaluate_batch(
    plan: Plan, cases: Sequence[tuple[str, Mapping[str, object]]]
) -> list[tuple[str, Mapping[str, object], dict[str, object] | None, str | None, float]]:
    """Compute `cases` (``[(key, parameters), ...]``) under `plan`.

    Parameters
    ----------
    plan : Plan
        The study's.
    cases : sequence of (str, mapping)
        Each case's key and its parameters (as `evaluate_case` takes them).

    Returns
    -------
    list of tuple
        ``(key, parameters, metrics, error, seconds)`` per case: metrics a
        dict and error None, or metrics None and the error's text.
    """
    results: list[
        tuple[str, Mapping[str, object], dict[str, object] | None, str | None, float]
    ] = []
    for key, parameters in cases:
        _trace("start", key)
        started = time.perf_counter()
        metrics: dict[str, object] | None
        error: str | None
        try:
            # a case's loops are small: one BLAS thread, the cores left to the other workers
            with blas_threads_for(4 * _base(plan).modes.n):
                metrics, error = evaluate_case(plan, parameters), None
        except Exception as raised:  # a failing case is recorded; the study goes on
            metrics, error = None, f"{type(raised).__name__}: {raised}"
        seconds = time.perf_counter() - started
        _trace("end", key)
        results.append((key, parameters, metrics, error, seconds))
    return results
