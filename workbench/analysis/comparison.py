r"""Modal against coupled control on one plant, through the same actuators.

`comparison_designs` builds, from a design file's plant, laws, observer,
actuators and ``[comparison]`` settings, the modal laws realized through
the actuators (`realize`) and the coupled comparators (`design_lqr`,
`design_pole_placement`, a coupled observer); `compare` runs each from the
same initial state over the same horizon and measures them.

Linear loops are propagated exactly, ``x_{k+1} = e^{A_cl h} x_k``. Relay
laws run as digital relays: computed every ``sample_time`` (the paper's
``Delta T``) and held, the plant (and observer) exact between samples
(`ModalRealization.sampled_response`; python-control's discrete
interconnection `sampled_closed_loop` gives the same samples). A
continuous relay realized through coupled actuators chatters on its
deadband edges, and an adaptive integrator crawls through that (90 s for
this horizon with RK45).
"""

import math
import time
from dataclasses import dataclass, field

import control
import numpy as np
import pandas as pd
import scipy.linalg

from .._limits import check_memory
from ..designs import Design, whole_steps
from ..errors import (
    ArgumentTypeError,
    DesignFileError,
    NumericalError,
    ResourceLimitError,
)
from ..laws import (
    ObserverBasedDesign,
    RelayControl,
    design_coupled_observer,
    design_lqr,
    design_pole_placement,
    place,
    realization_table,
    realize,
)
from ..laws.gains import weight_matrix
from ..laws.poles import check_stable
from ..simulation.metrics import MAX_STEPS, RESOLUTION, held_run, linear_run

__all__ = ["Comparison", "Response", "check_design", "check_size", "compare", "comparison_designs"]


@dataclass(frozen=True, eq=False)
class Response:
    """One design's run: physical state, modal state, forces, relay switches.

    Attributes
    ----------
    time : ndarray, shape (N,)
    x : ndarray, shape (2n, N)
        Physical state ``[q'; q]``.
    w : ndarray, shape (2n, N)
        Modal state ``P^T M x``.
    forces : ndarray, shape (p, N)
        Actuator forces.
    switches : int
        Relay level changes, all modes together (0 for linear laws).
    intended : ndarray or None
        The modal law's forces (before realization), shape (2n, N).
    switch_points : pandas.DataFrame
        Every relay level change: time, mode, the new level and the plant's
        ``xi_r, eta_r`` there (empty for linear laws).
    """

    time: np.ndarray
    x: np.ndarray
    w: np.ndarray
    forces: np.ndarray
    switches: int = 0
    intended: np.ndarray = field(default=None, repr=False)
    switch_points: pd.DataFrame = field(default=None, repr=False)


def check_design(design):
    """Refuse a design that lacks what the comparison needs (one line naming it)."""
    if not isinstance(design, Design):
        raise ArgumentTypeError(
            f"design must be a Design (load_design); got {type(design).__name__}"
        )
    missing = [
        f"{article} [{table}] table"
        for article, table, value in (
            ("an", "actuators", design.actuators),
            ("a", "simulation", design.simulation),
            ("a", "comparison", design.comparison),
        )
        if value is None
    ]
    laws = {spec.kind for spec in design.laws.values()}
    missing += [
        f"a {kind} law in [laws]" for kind in ("modal_damping", "relay") if kind not in laws
    ]
    if missing:
        raise DesignFileError(
            f"{design.path}: the comparison needs {', '.join(missing)}; the "
            "design has none (docs/designs.md, [comparison])"
        )


def _law(design, kind, modes):
    """The design's first law of `kind`, and its key in the design file."""
    name = next(name for name, spec in design.laws.items() if spec.kind == kind)
    return design.law(name, modes), f"laws.{name}"


def comparison_designs(design, modes=None):
    """The designs compared, by name, all through the design's actuators.

    ``modal_proportional``, ``modal_relay`` (the laws realized by least
    squares), ``modal_proportional_observer``, ``modal_relay_observer`` (through
    the modal observer, if the design has one), ``lqr``, ``pole_placement``
    (at the modal proportional law's poles) and ``pole_placement_observer``
    (through a coupled observer at the modal observer's poles).

    Returns
    -------
    designs : dict
        Name to design object; every one has ``closed_loop``,
        ``closed_loop_on(system)``, ``is_linear`` and ``uses_observer``.
    design_times : dict
        Name to the seconds its design took (for modal designs: the modal
        analysis, the allocation and, if used, the observer).
    """
    check_design(design)
    start = time.perf_counter()
    modes = design.modes() if modes is None else modes
    analysis_time = time.perf_counter() - start
    system, actuators, spec = modes.system, design.actuators, design.comparison
    proportional, proportional_key = _law(design, "modal_damping", modes)
    relay, relay_key = _law(design, "relay", modes)
    with design.keyed(f"{proportional_key} (through [actuators])"):
        designs = {"modal_proportional": realize(modes, actuators, proportional)}
    with design.keyed(f"{relay_key} (through [actuators])"):
        designs["modal_relay"] = realize(modes, actuators, relay)
    observer = coupled_observer = None
    unstable = design.allow_unstable
    if design.observer is not None:
        start = time.perf_counter()
        observer = design.design_observer(modes)
        observer_time = time.perf_counter() - start
        designs["modal_proportional_observer"] = realize(
            modes, actuators, proportional, observer=observer
        )
        designs["modal_relay_observer"] = realize(modes, actuators, relay, observer=observer)
    with design.keyed("comparison.state_weight, comparison.control_weight"):
        designs["lqr"] = design_lqr(system, actuators, spec.state_weight, spec.control_weight)
    with design.keyed(f"{proportional_key} (pole_placement at its poles)"):
        placement = design_pole_placement(
            system, actuators, proportional.poles(modes.frequencies), allow_unstable=unstable
        )
    designs["pole_placement"] = placement
    if observer is not None:
        with design.keyed("observer.poles (coupled observer)"):
            coupled_observer = design_coupled_observer(
                system,
                actuators,
                design.observer.sensors,
                design.observer.poles,
                allow_unstable=unstable,
            )
        designs["pole_placement_observer"] = ObserverBasedDesign(placement, coupled_observer)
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
        if name.startswith("modal"):
            seconds += analysis_time + (observer_time if item.uses_observer else 0.0)
        times[name] = seconds
    return designs, times


def _initial_loop_state(loop, x0):
    state = np.zeros(loop.nstates)
    state[: x0.size] = x0  # the plant's states come first in every loop
    return state


def _output_run(loop, state0, timepts):
    """The loop's outputs on the output grid, exactly: ``s_{k+1} = e^{A h} s_k``."""
    transition = scipy.linalg.expm(np.asarray(loop.A) * (timepts[1] - timepts[0]))
    states = np.empty((loop.nstates, timepts.size))
    states[:, 0] = state0
    with np.errstate(over="raise", invalid="raise"):
        try:
            for k in range(1, timepts.size):
                states[:, k] = transition @ states[:, k - 1]
        except FloatingPointError:
            raise NumericalError(
                "the response overflows within the horizon (an unstable design)"
            ) from None
    return states, np.asarray(loop.C) @ states


def _respond(name, item, modes, x0, timepts, spec, band):
    """One design's run: the trajectory on the output grid and the metrics
    on the solution itself (`workbench.simulation.metrics`)."""
    n, law = modes.n, getattr(item, "law", None)
    to_modal = modes.P.T @ modes.system.M
    duration = float(timepts[-1])
    if item.is_linear:
        loop = item.closed_loop
        state0 = _initial_loop_state(loop, x0)
        states, outputs = _output_run(loop, state0, timepts)
        x, forces = outputs[: 2 * n], outputs[2 * n :]
        c = np.asarray(loop.C)
        run = linear_run(
            np.asarray(loop.A),
            state0,
            to_modal @ c[: 2 * n],
            c[2 * n :],
            duration,
            band,
            what="its run",
        )
        seen = states[2 * n : 4 * n] if item.uses_observer and law is not None else None
        fine = None
    else:
        sample_time = spec.sample_time
        every = whole_steps(timepts[1] - timepts[0], sample_time)
        steps = (timepts.size - 1) * every
        fine_x, fine_forces, fine_seen = item.sampled_response(x0, sample_time, steps)
        system = modes.system
        a, _ = system.state_matrices("Q")
        run = held_run(
            a,
            item.actuators.input_matrix(system),
            fine_x,
            fine_forces,
            to_modal,
            sample_time,
            band,
            what="its run at comparison.sample_time",
        )
        x, forces, seen = fine_x[:, ::every], fine_forces[:, ::every], fine_seen[:, ::every]
        fine = {"seen": fine_seen, "dt": sample_time}
    w = to_modal @ x
    switches, intended = 0, None
    if law is not None:
        intended = law.forces(modes.frequencies, w if seen is None else seen)
    points = pd.DataFrame(columns=["time", "mode", "level", "xi", "eta"])
    if isinstance(law, RelayControl):
        levels = law.relay_levels(fine["seen"][1::2], n)
        modes_changed, steps_changed = np.nonzero(np.diff(levels, axis=1))
        switches = int(modes_changed.size)
        after = steps_changed + 1
        fine_w = to_modal @ fine_x[:, after]
        points = pd.DataFrame(
            {
                "time": after * fine["dt"],
                "mode": modes_changed + 1,
                "level": levels[modes_changed, after],
                "xi": fine_w[2 * modes_changed, np.arange(after.size)],
                "eta": fine_w[2 * modes_changed + 1, np.arange(after.size)],
            }
        ).sort_values(["time", "mode"], ignore_index=True)
    response = Response(
        time=timepts,
        x=x,
        w=w,
        forces=forces,
        switches=switches,
        intended=intended,
        switch_points=points,
    )
    return response, run, fine


def _metrics(response, run, actuators):
    settling = run.settling
    return {
        "settling time [s]": float(np.nan if np.isnan(settling).any() else settling.max()),
        "peak amplitude": run.peak_amplitude,
        "final amplitude": run.final_amplitude,
        "control energy": run.energy,
        "fuel": float(run.fuel.sum()),
        "peak force": float(run.peak_force.max()),
        "peak force / limit": float((run.peak_force / actuators.limits).max()),
        "switches": response.switches,
    }


def _realization(item, modes, fine):
    """Realization residual and spillover of a modal design (NaN for coupled ones).

    Linear laws: of the gain (`ModalRealization.residual`, `.spillover`);
    relays: of the whole force history, exact sums of the held forces.
    """
    if getattr(item, "law", None) is None:
        return np.nan, np.nan
    if item.is_linear:
        return item.residual, item.spillover
    intended = item.law.forces(modes.frequencies, fine["seen"][:, :-1])
    realized = item.projector @ intended
    total = (intended**2).sum()
    if total == 0:
        return 0.0, 0.0
    lost = ((intended - realized) ** 2).sum()
    n = modes.n
    owner = np.repeat(np.arange(n), 2)
    off = np.zeros_like(realized)
    for r in range(n):  # what the forces meant for mode r put on the others
        column = np.where(owner[:, None] == r, intended, 0.0)
        off += np.where(owner[:, None] == r, 0.0, item.projector @ column)
    spill = (off**2).sum()
    return float(np.sqrt(lost / total)), float(np.sqrt(spill / total))


def check_size(design, modes, count):
    """Refuse a comparison of `count` designs whose trajectories would exceed
    the design's ``max_memory`` (`ResourceLimitError`, before any run)."""
    simulation, spec = design.simulation, design.comparison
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


def _max_real(loop):
    return float(np.linalg.eigvals(np.asarray(loop.A)).real.max())


def _reduced_gains(modes, actuators, designed, spec, proportional):
    """Gains ``F = -K_r w_r`` designed on the lowest `designed` modes only.

    The reduced model is ``w_r' = A_r w_r + B_{w,r} F``: the modal law
    realized by ``B_{w,r}^+``, LQR with the energy weight ``q I`` and pole
    placement at the modal law's poles of those modes.
    """
    a_r = modes.A[: 2 * designed, : 2 * designed]
    b_r = actuators.modal_influence(modes)[: 2 * designed]
    r_weight = weight_matrix(
        spec.control_weight, "control_weight", np.eye(actuators.p), semidefinite=False
    )
    lqr_gain, _, _ = control.lqr(a_r, b_r, spec.state_weight * np.eye(2 * designed), r_weight)
    realized = realize(modes, actuators, proportional, designed_modes=designed)
    reduced = slice(0, 2 * designed)
    poles = proportional.poles(modes.frequencies)[reduced]
    return (
        a_r,
        b_r,
        {
            "modal_proportional": -realized.allocation[:, reduced]
            @ realized.modal_gain[reduced, reduced],
            "lqr": np.asarray(lqr_gain),
            "pole_placement": place(a_r, b_r, poles),
        },
    )


def _reduced_study(design, modes, actuators, spec):
    """Designs on the lowest r modes closed around the full plant.

    Two ways of reading ``w_r``: the modal filter ``P_r^T M x`` (it sees no
    other mode, so the left-out modes' poles cannot move: control spillover
    alone does not destabilize) and a reduced observer of the velocity
    sensors, ``w_r_hat' = A_r w_r_hat + B_r F + L_r (y - C_y P_r w_r_hat)``,
    whose measurement contains every mode (observation spillover).
    """
    r, n = spec.designed_modes, modes.n
    proportional, _ = _law(design, "modal_damping", modes)
    a_r, b_r, gains = _reduced_gains(modes, actuators, r, spec, proportional)
    system = modes.system
    a, _ = system.state_matrices("Q")
    b = actuators.input_matrix(system)
    p_r = modes.P[:, : 2 * r]
    observer_gain = None
    if design.observer is not None:
        rows = [system.coordinates.index(name) for name in design.observer.sensors]
        c_y = np.eye(2 * n)[rows]
        poles = design.observer.poles[: 2 * r]
        observer_gain = place(a_r.T, (c_y @ p_r).T, poles).T
    rows = []
    for name, gain in gains.items():
        filtered = np.linalg.eigvals(a - b @ gain @ p_r.T @ system.M)
        row = {
            "design": name,
            "designed modes": r,
            "max Re, designed modes": float(np.linalg.eigvals(a_r - b_r @ gain).real.max()),
            "max Re, reduced design": float(filtered.real.max()),
            "max Re, reduced design + reduced observer": np.nan,
        }
        if observer_gain is not None:
            loop = np.block(
                [
                    [a, -b @ gain],
                    [observer_gain @ c_y, a_r - b_r @ gain - observer_gain @ c_y @ p_r],
                ]
            )
            row["max Re, reduced design + reduced observer"] = float(
                np.linalg.eigvals(loop).real.max()
            )
        rows.append(row)
    return pd.DataFrame(rows)


@dataclass(frozen=True, eq=False)
class Comparison:
    """Modal against coupled designs on one plant (returned by `compare`).

    Attributes
    ----------
    designs : dict
        Name to design object (`ModalRealization`, `StateFeedbackDesign`,
        `ObserverBasedDesign`).
    responses : dict
        Name to `Response`, all from the same initial state and horizon.
    metrics : pandas.DataFrame
        One row per design: design time, settling, peaks, energy, fuel,
        switches, largest real part of the poles, realization residual and
        spillover.
    robustness : pandas.DataFrame
        Tidy: design, relative spin-rate error, largest real part of the
        closed-loop poles at ``Omega_0 (1 + delta)`` (linear designs).
    reduced : pandas.DataFrame
        Designs on the lowest r modes evaluated on the full plant (largest
        real part of the poles), reading the modes through the modal filter
        and through a reduced observer.
    realization : pandas.DataFrame
        `realization_table` of the actuators.
    """

    designs: dict
    responses: dict
    metrics: pd.DataFrame
    robustness: pd.DataFrame
    reduced: pd.DataFrame
    realization: pd.DataFrame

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


def compare(design, modes=None):
    """Run and measure every design of `comparison_designs`.

    Parameters
    ----------
    design : Design
        With ``[actuators]``, ``[simulation]``, ``[comparison]`` and a
        modal-damping and a relay law (``[observer]`` adds the observer
        designs).
    modes : ModalBasis, optional
        The design's modal analysis, if already computed.

    Returns
    -------
    Comparison
    """
    designs, times = comparison_designs(design, modes)
    modes = designs["modal_proportional"].modes
    actuators, spec, simulation = design.actuators, design.comparison, design.simulation
    x0 = np.asarray(simulation.initial_state, dtype=float)
    check_size(design, modes, len(designs))
    timepts = simulation.timepts()
    responses, rows = {}, []
    for name, item in designs.items():
        with design.keyed(name):
            response, run, fine = _respond(name, item, modes, x0, timepts, spec, spec.band)
        responses[name] = response
        residual, spillover = _realization(item, modes, fine)
        rows.append(
            {
                "design": name,
                "kind": "modal" if name.startswith("modal") else "coupled",
                "law": "linear" if item.is_linear else "relay",
                "observer": item.uses_observer,
                "design time [s]": times[name],
                **_metrics(response, run, actuators),
                "max real part": _max_real(item.closed_loop) if item.is_linear else np.nan,
                "realization residual": residual,
                "spillover": spillover,
            }
        )
    metrics = pd.DataFrame(rows).set_index("design")

    robustness = []
    if design.spin_rate is not None:
        for delta in spec.spin_rate_errors:
            with design.keyed(f"comparison.spin_rate_errors ({delta:+g})"):
                perturbed = design.system(spin_rate=design.spin_rate * (1 + delta))
            for name, item in designs.items():
                if item.is_linear:
                    poles = np.linalg.eigvals(item.closed_loop_matrix_on(perturbed))
                    robustness.append(
                        {
                            "design": name,
                            "spin rate error": float(delta),
                            "max real part": float(poles.real.max()),
                        }
                    )
    robustness = pd.DataFrame(robustness, columns=["design", "spin rate error", "max real part"])

    columns = [
        "design",
        "designed modes",
        "max Re, designed modes",
        "max Re, reduced design",
        "max Re, reduced design + reduced observer",
    ]
    reduced = pd.DataFrame(columns=columns)
    if spec.designed_modes is not None and spec.designed_modes < modes.n:
        reduced = _reduced_study(design, modes, actuators, spec)
    return Comparison(
        designs=designs,
        responses=responses,
        metrics=metrics,
        robustness=robustness,
        reduced=reduced,
        realization=realization_table(modes, actuators),
    )
