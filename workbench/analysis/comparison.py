r"""Modal against coupled control on one plant, through the same actuators.

`comparison_designs` builds, from a design file's plant, laws, observer,
actuators and ``[comparison]`` settings, every design the file allows: the
modal laws realized through the actuators (`realize`), with and without the
modal observer, and the coupled comparators (`design_lqr`,
`design_pole_placement` at the modal law's poles, the same through a
coupled observer). `compare` runs each from the same initial state over the
same horizon (`ActuatedDesign.respond`) and measures them.

Linear loops are propagated exactly; relay laws run as digital relays,
computed every ``sample_time`` (the paper's ``Delta T``) and held, the plant
(and observer) exact between samples. Every metric is computed on the
solution itself, never on the output step (`workbench.numerics.metrics`).
"""

import math
import time
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..designs import ComparisonSpec, Design
from ..display import clip, fmt, html_grid, one_line, short_names
from ..errors import ArgumentError, ArgumentTypeError, DesignFileError, ResourceLimitError
from ..laws import (
    ObserverBasedDesign,
    design_coupled_observer,
    design_lqr,
    design_pole_placement,
    realization_table,
    realize,
)
from ..laws.poles import check_stable
from ..limits import check_memory
from ..numerics.metrics import MAX_STEPS, RESOLUTION
from ..progress import QUIET
from .spillover import REDUCED_COLUMNS, reduced_tables

__all__ = [
    "DESIGN_NAMES",
    "Comparison",
    "available_designs",
    "check_design",
    "check_size",
    "compare",
    "comparison_designs",
]

#: The columns of `Comparison.metrics`, in order.
METRIC_COLUMNS = [
    "kind",
    "law",
    "observer",
    "design time [s]",
    "settling time [s]",
    "peak amplitude",
    "final amplitude",
    "control energy",
    "fuel",
    "peak force",
    "peak force / limit",
    "switches",
    "max real part",
    "realization residual",
    "spillover",
]


def check_design(design):
    """Refuse a design that lacks what the comparison needs (one line naming it).

    The comparison needs ``[actuators]`` and ``[simulation]``; the laws, the
    observer and ``[comparison]`` (its settings have defaults) add designs.
    """
    if not isinstance(design, Design):
        raise ArgumentTypeError(
            f"design must be a Design (load_design); got {type(design).__name__}"
        )
    missing = [
        f"{article} [{table}] table"
        for article, table, value in (
            ("an", "actuators", design.actuators),
            ("a", "simulation", design.simulation),
        )
        if value is None
    ]
    if missing:
        raise DesignFileError(
            f"{design.path}: the comparison needs {' and '.join(missing)}; the design has none "
            "(docs/designs.md)"
        )


def settings(design, modes):
    """The design's ``[comparison]`` settings with its defaults resolved.

    ``band`` (unset): 2 % of the largest initial mode amplitude;
    ``sample_time`` (unset): the largest divisor of the output step not
    above 1 ms.
    """
    spec = design.comparison or ComparisonSpec()
    step = design.simulation.time_step
    band, sample_time = spec.band, spec.sample_time
    if band is None:
        w0 = modes.to_modal(design.simulation.initial_state)
        largest = float(np.hypot(w0[0::2], w0[1::2]).max())
        band = 0.02 * largest if largest > 0 else 1e-3
    if sample_time is None:
        sample_time = step / math.ceil(step / 1e-3 - 1e-9)
    return ComparisonSpec(
        band=band,
        state_weight=spec.state_weight,
        control_weight=spec.control_weight,
        spin_rate_errors=spec.spin_rate_errors,
        designed_modes=spec.designed_modes,
        sample_time=sample_time,
    )


def first_law(design, kind, modes):
    """The design's first law of `kind` and its key, or ``(None, None)``."""
    name = next((name for name, spec in design.laws.items() if spec.kind == kind), None)
    return (None, None) if name is None else (design.law(name, modes), f"laws.{name}")


#: Every design `comparison_designs` can build, in its order.
DESIGN_NAMES = (
    "modal_proportional",
    "modal_relay",
    "modal_proportional_observer",
    "modal_relay_observer",
    "lqr",
    "pole_placement",
    "pole_placement_observer",
)


def available_designs(design):
    """The names `comparison_designs` builds for `design`, read off its tables
    alone (its laws' kinds, ``[observer]``), in `DESIGN_NAMES` order."""
    kinds = {spec.kind for spec in design.laws.values()}
    pairs = (("modal_damping", "modal_proportional"), ("relay", "modal_relay"))
    laws = [name for kind, name in pairs if kind in kinds]
    names = {*laws, "lqr"}
    if design.observer is not None:
        names.update(f"{name}_observer" for name in laws)
    if "modal_damping" in kinds:
        names.add("pole_placement")
        if design.observer is not None:
            names.add("pole_placement_observer")
    return [name for name in DESIGN_NAMES if name in names]


def comparison_designs(design, modes=None, only=None):
    """The designs compared, by name, all through the design's actuators.

    ``modal_proportional`` and ``modal_relay`` (the design's first
    modal-damping and relay laws, realized by least squares),
    ``modal_proportional_observer`` and ``modal_relay_observer`` (through the
    modal observer, if the design has one), ``lqr``, ``pole_placement`` (at
    the modal damping law's poles) and ``pole_placement_observer`` (through
    a coupled observer at the modal observer's poles): those the design has
    the laws and tables for. Every linear design must be asymptotically
    stable unless the design allows unstable ones. With `only` (names), the
    others are not built (nor the observers only they need).

    Returns
    -------
    designs : dict
        Name to `ActuatedDesign`.
    design_times : dict
        Name to the seconds its design took (for modal designs: the modal
        analysis, the allocation and, if used, the observer).
    """
    check_design(design)
    wanted = set(DESIGN_NAMES if only is None else only)
    unknown = sorted(wanted - set(DESIGN_NAMES))
    if unknown:
        raise ArgumentError(
            f"only must name designs among {', '.join(DESIGN_NAMES)}; got {', '.join(unknown)}"
        )
    start = time.perf_counter()
    modes = design.modes() if modes is None else modes
    analysis_time = time.perf_counter() - start
    system, actuators, spec = modes.system, design.actuators, settings(design, modes)
    proportional, proportional_key = first_law(design, "modal_damping", modes)
    relay, relay_key = first_law(design, "relay", modes)
    laws = [
        (law, key)
        for law, key in ((proportional, proportional_key), (relay, relay_key))
        if law is not None
    ]
    designs, observer, observer_time = {}, None, 0.0
    for law, key in laws:
        if f"modal_{law.name}" in wanted:
            with design.keyed(f"{key} (through [actuators])"):
                designs[f"modal_{law.name}"] = realize(modes, actuators, law)
    observed = [law for law, _ in laws if f"modal_{law.name}_observer" in wanted]
    if design.observer is not None and observed:
        start = time.perf_counter()
        observer = design.design_observer(modes)
        observer_time = time.perf_counter() - start
        for law in observed:
            designs[f"modal_{law.name}_observer"] = realize(
                modes, actuators, law, observer=observer
            )
    unstable = design.allow_unstable
    if "lqr" in wanted:
        with design.keyed("comparison.state_weight, comparison.control_weight"):
            designs["lqr"] = design_lqr(
                system, actuators, spec.state_weight, spec.control_weight, modes=modes
            )
    placed = wanted & {"pole_placement", "pole_placement_observer"}
    if proportional is not None and placed:
        with design.keyed(f"{proportional_key} (pole_placement at its poles)"):
            placement = design_pole_placement(
                system,
                actuators,
                proportional.poles(modes.frequencies),
                allow_unstable=unstable,
                modes=modes,
            )
        if "pole_placement" in wanted:
            designs["pole_placement"] = placement
        if design.observer is not None and "pole_placement_observer" in wanted:
            with design.keyed("observer.poles (coupled observer)"):
                coupled = design_coupled_observer(
                    system,
                    actuators,
                    design.observer.sensors,
                    design.observer.poles,
                    allow_unstable=unstable,
                    modes=modes,
                )
            designs["pole_placement_observer"] = ObserverBasedDesign(placement, coupled)
    for name, item in designs.items():
        if item.is_linear:
            with design.keyed(name):
                check_stable(
                    np.linalg.eigvals(item.closed_loop_matrix_on(system)),
                    "closed-loop poles",
                    unstable,
                )
    times = {}
    for name, item in designs.items():
        seconds = item.design_time
        if item.kind == "modal":
            seconds += analysis_time + (observer_time if item.uses_observer else 0.0)
        times[name] = seconds
    return designs, times


def check_size(design, modes, count):
    """Refuse a comparison of `count` designs whose trajectories would exceed
    the design's ``max_memory``, or whose relays would take more internal
    steps than the limit (`ResourceLimitError`, before any run)."""
    check_design(design)
    simulation, spec = design.simulation, settings(design, modes)
    n, p = modes.n, design.actuators.p
    points = simulation.duration / simulation.time_step + 1
    check_memory(
        points * count,
        4 * n + p,
        design.max_memory,
        f"{design.path}: simulation.duration {simulation.duration:g} s at "
        f"simulation.time_step {simulation.time_step:g} s for {count} designs",
        "[limits] memory_mb",
    )
    if not any(law.kind == "relay" for law in design.laws.values()):
        return
    fine = simulation.duration / spec.sample_time + 1
    check_memory(
        fine,
        10 * n + p,
        design.max_memory,
        f"{design.path}: simulation.duration {simulation.duration:g} s at "
        f"comparison.sample_time {spec.sample_time:g} s (the relays' samples)",
        "[limits] memory_mb",
    )
    samples = simulation.duration / spec.sample_time
    substeps = max(1, math.ceil(spec.sample_time * modes.frequencies.max() / RESOLUTION))
    if samples * substeps > MAX_STEPS:
        raise ResourceLimitError(
            f"{design.path}: simulation.duration {simulation.duration:g} s at "
            f"comparison.sample_time {spec.sample_time:g} s: the relays' {samples:.3g} samples, "
            f"each searched in {substeps:.3g} steps for the fastest mode "
            f"({modes.frequencies.max():.3g} rad/s), make {samples * substeps:.3g} internal "
            f"steps; the limit is {MAX_STEPS:.3g} (shorten the duration)"
        )


def metrics_row(item, trajectory, actuators, design_time):
    metrics = trajectory.metrics
    max_real = (
        float(np.linalg.eigvals(item.closed_loop_matrix_on(item.system)).real.max())
        if item.is_linear
        else np.nan
    )
    return {
        "kind": item.kind,
        "law": "linear" if item.is_linear else "relay",
        "observer": item.uses_observer,
        "design time [s]": design_time,
        "settling time [s]": trajectory.settling_time,
        "peak amplitude": metrics.peak_amplitude,
        "final amplitude": metrics.final_amplitude,
        "control energy": metrics.energy,
        "fuel": float(metrics.fuel.sum()),
        "peak force": float(metrics.peak_force.max()),
        "peak force / limit": float((metrics.peak_force / actuators.limits).max()),
        "switches": trajectory.switches,
        "max real part": max_real,
        "realization residual": trajectory.realization_residual,
        "spillover": trajectory.spillover,
    }


@dataclass(frozen=True, eq=False)
class Comparison:
    """Modal against coupled designs on one plant (returned by `compare`).

    Attributes
    ----------
    designs : dict
        Name to `ActuatedDesign` (`ModalRealization`, `StateFeedbackDesign`,
        `ObserverBasedDesign`).
    responses : dict
        Name to `Trajectory`, all from the same initial state and horizon.
    metrics : pandas.DataFrame
        One row per design: design time, settling, peaks, energy, fuel,
        switches, largest real part of the poles, realization residual and
        spillover ("not settled": NaN).
    robustness : pandas.DataFrame
        Tidy: design, relative spin-rate error, largest real part of the
        closed-loop poles at ``Omega_0 (1 + delta)`` (linear designs).
    reduced : pandas.DataFrame
        Designs on the lowest r modes evaluated on the full plant
        (`reduced_study`).
    realization : pandas.DataFrame
        `realization_table` of the actuators.
    spec : ComparisonSpec
        The settings used, defaults resolved (`settings`).
    spillover : pandas.DataFrame or None
        Per mode, the closed-loop real part under the designs on the lowest
        r modes (`spillover_by_mode`); None without ``designed_modes``.
    """

    designs: dict
    responses: dict
    metrics: pd.DataFrame
    robustness: pd.DataFrame
    reduced: pd.DataFrame
    realization: pd.DataFrame
    spec: ComparisonSpec | None = None
    spillover: pd.DataFrame | None = None

    def to_pandas(self):
        """All of it in one tidy table, one row per design."""
        table = self.metrics.copy()
        if not self.robustness.empty:
            wide = self.robustness.pivot(
                index="design", columns="spin rate error", values="max real part"
            )
            wide.columns = [f"max Re, spin rate error {delta:+g}" for delta in wide.columns]
            table = table.join(wide)
        if not self.reduced.empty:
            table = table.join(self.reduced.set_index("design").drop(columns="designed modes"))
        return table

    def pole_tables(self):
        """Closed-loop pole table of each linear design."""
        return {name: item.pole_table() for name, item in self.designs.items() if item.is_linear}

    def _best(self, column, unit=""):
        """``"lqr (2.011 s)"``: the design with the least `column`, and its value."""
        values = self.metrics[column]
        if not values.notna().any():
            return "none"
        best = values.idxmin()
        return f"{clip(best, 32)} ({fmt(values[best])}{unit})"

    def _headline(self):
        return [
            f"fastest to settle: {self._best('settling time [s]', ' s')}",
            f"least fuel: {self._best('fuel')}",
        ]

    def __repr__(self):
        listed = short_names(self.designs, limit=4, width=28, count=False)
        return one_line("Comparison", [f"{len(self.designs)} designs: {listed}", *self._headline()])

    def _repr_html_(self):
        columns = {
            "settling time [s]": "settling [s]",
            "control energy": "energy",
            "fuel": "fuel",
            "peak force / limit": "peak force / limit",
            "max real part": "max real part",
        }
        metrics = self.metrics
        missing = {"settling time [s]": "not settled", "max real part": "n/a (relay)"}

        def cell(name, column):
            value = float(metrics.at[name, column])
            return missing.get(column, "nan") if np.isnan(value) else value

        rows = [
            [clip(name, 40), *(cell(name, column) for column in columns)] for name in metrics.index
        ]
        band = (
            "" if self.spec is None or self.spec.band is None else f"; band {fmt(self.spec.band)}"
        )
        caption = f"Comparison of {len(self.designs)} designs: {'; '.join(self._headline())}{band}"
        return html_grid(["design", *columns.values()], rows, caption=caption)


def _robustness(design, designs):
    rows = []
    if design.spin_rate is None:
        return pd.DataFrame(rows, columns=["design", "spin rate error", "max real part"])
    spec = design.comparison or ComparisonSpec()
    for delta in spec.spin_rate_errors:
        with design.keyed(f"comparison.spin_rate_errors ({delta:+g})"):
            perturbed = design.system(spin_rate=design.spin_rate * (1 + delta))
        for name, item in designs.items():
            if item.is_linear:
                poles = np.linalg.eigvals(item.closed_loop_matrix_on(perturbed))
                rows.append(
                    {
                        "design": name,
                        "spin rate error": float(delta),
                        "max real part": float(poles.real.max()),
                    }
                )
    return pd.DataFrame(rows, columns=["design", "spin rate error", "max real part"])


def compare(design, modes=None, progress=QUIET, *, only=None):
    """Run and measure every design of `comparison_designs`.

    Parameters
    ----------
    design : Design
        With ``[actuators]`` and ``[simulation]``; its laws, ``[observer]``
        and ``[comparison]`` decide which designs are compared.
    modes : ModalBasis, optional
        The design's modal analysis, if already computed.
    progress : Progress, optional
        Shows the stages (designs, runs, robustness, spillover) on a
        terminal (`workbench.progress.Progress`); quiet by default.
    only : iterable of str, optional
        Build and run only these designs (names of `DESIGN_NAMES`).

    Returns
    -------
    Comparison

    Examples
    --------
    >>> from workbench import compare, load_design
    >>> comparison = compare(load_design("designs/dual_spin_1979.toml"))  # doctest: +SKIP
    >>> comparison.metrics.loc["lqr", "settling time [s]"]  # doctest: +SKIP
    2.0107...
    """
    check_design(design)
    modes = design.modes() if modes is None else modes
    progress("comparison: designs")
    designs, times = comparison_designs(design, modes, only)
    spec = settings(design, modes)
    check_size(design, modes, len(designs))
    simulation, actuators = design.simulation, design.actuators
    x0 = np.asarray(simulation.initial_state, dtype=float)
    timepts = simulation.timepts()
    responses, rows = {}, []
    progress("comparison: runs", total=len(designs), unit="design")
    for name, item in designs.items():
        with design.keyed(name):
            responses[name] = item.respond(x0, timepts, spec.sample_time, spec.band)
        rows.append({"design": name, **metrics_row(item, responses[name], actuators, times[name])})
        progress.advance()
    metrics = pd.DataFrame(rows, columns=["design", *METRIC_COLUMNS]).set_index("design")
    reduced = pd.DataFrame(columns=REDUCED_COLUMNS)
    by_mode = None
    progress("comparison: robustness and spillover")
    if spec.designed_modes is not None and spec.designed_modes < modes.n:
        proportional, _ = first_law(design, "modal_damping", modes)
        with design.keyed("comparison.designed_modes"):
            reduced, by_mode = reduced_tables(modes, actuators, spec, proportional, design.observer)
    robustness = _robustness(design, designs)
    progress.close()
    return Comparison(
        designs=designs,
        responses=responses,
        metrics=metrics,
        robustness=robustness,
        reduced=reduced,
        realization=realization_table(modes, actuators),
        spec=spec,
        spillover=by_mode,
    )
