"""Frequency responses of the open and closed loops (python-control's).

`frequency_responses` evaluates `control.frequency_response` on the
interconnected systems: the actuated plant (from actuators and from
disturbance generalized forces ``Q_<q>``) and each linear design's closed
loop (`closed_loop_on(system, disturbances=..., input_disturbances=...)`:
from the ``Q_<q>`` and from disturbances ``d_<actuator>`` added at the
actuators), from chosen inputs to chosen outputs. `bode_figure` plots the
result with the modal frequencies marked.
"""

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

import control
import numpy as np
import pandas as pd

from ..checks import as_real_array, check_names, described, instance_of, read_only
from ..display import fmt, html_table, listed, one_line, quoted, short_names
from ..errors import ArgumentError, ArgumentTypeError
from ..laws import ActuatedDesign
from ..plant import Actuators, GyroscopicSystem
from ..types import ArrayLike, ComplexArray, FloatArray

__all__ = ["PHASE_TOLERANCE", "FrequencyResult", "frequency_responses", "wrapped_phase"]

#: Phases within this many degrees of +-180 are given as -180 (see `wrapped_phase`).
PHASE_TOLERANCE = 0.1

#: A response's key: (system name, input, output).
_Key = tuple[str, str, str]


@dataclass(frozen=True, eq=False)
class FrequencyResult:
    """Frequency responses of several systems, one input to one output each.

    Attributes
    ----------
    omega : ndarray, shape (N,)
        [rad/s].
    responses : dict
        ``(system name, input, output) -> complex ndarray (N,)``.
    modal_frequencies : ndarray
        The open-loop natural frequencies [rad/s], for marking.
    through_observer : frozenset
        Names of the systems that act through an observer.
    units : dict
        Output name to its unit (None where the plant gives none).
    """

    omega: FloatArray
    responses: dict[_Key, ComplexArray]
    modal_frequencies: FloatArray
    through_observer: frozenset[str] = frozenset()
    units: dict[str, str | None] = field(default_factory=dict)

    def magnitude(self, key: _Key) -> FloatArray:
        """The magnitude of one response.

        Parameters
        ----------
        key : (str, str, str)
            ``(system name, input, output)``, a key of `responses`.

        Returns
        -------
        ndarray, shape (N,)
        """
        return np.abs(self.responses[key])

    def _figures(self) -> dict[str, str | list[str]]:
        """Key figures as text: the grid, the systems and the input/output pairs."""
        systems = list(dict.fromkeys(name for name, _, _ in self.responses))
        pairs = list(dict.fromkeys(f"{source}->{target}" for _, source, target in self.responses))
        omega = self.omega
        return {
            "frequencies": f"{fmt(omega.min())} to {fmt(omega.max())} rad/s, {omega.size} points"
            if omega.size
            else "none",
            "systems": systems,
            "pairs": pairs,
        }

    def __repr__(self) -> str:
        figures = self._figures()
        systems, pairs = figures["systems"], figures["pairs"]
        return one_line(
            "FrequencyResult",
            [
                str(figures["frequencies"]),
                f"{len(systems)} systems: {short_names(systems, limit=3, width=24, count=False)}",
                f"{len(pairs)} pairs: {short_names(pairs, limit=3, width=28, count=False)}",
            ],
        )

    def _repr_html_(self) -> str:
        figures = self._figures()
        systems, pairs = figures["systems"], figures["pairs"]
        observed = sorted(self.through_observer)
        return html_table(
            [
                ("frequencies", figures["frequencies"]),
                ("systems", f"{len(systems)}: {short_names(systems, limit=10, width=32)}"),
                ("pairs", f"{len(pairs)}: {short_names(pairs, limit=10, width=40)}"),
                (
                    "through an observer",
                    short_names(observed, limit=10, width=32) if observed else "none",
                ),
                ("modal frequencies marked", self.modal_frequencies.size),
            ],
            caption="FrequencyResult",
        )

    def to_pandas(self) -> pd.DataFrame:
        """Tidy: omega, system, input, output, magnitude, phase [deg].

        The phase is `wrapped_phase`, in [-180, 180) as on `bode_figure`."""
        frames = []
        for (name, source, target), values in self.responses.items():
            frames.append(
                pd.DataFrame(
                    {
                        "omega [rad/s]": self.omega,
                        "system": name,
                        "input": source,
                        "output": target,
                        "magnitude": np.abs(values),
                        "phase [deg]": wrapped_phase(values),
                    }
                )
            )
        return pd.concat(frames, ignore_index=True)


def wrapped_phase(values: ComplexArray) -> FloatArray:
    """The phase of complex `values` in degrees, wrapped to [-180, 180).

    A phase within `PHASE_TOLERANCE` (0.1 degree, less than a line's width
    on the figures) of +-180 is drawn at -180: a lightly damped path whose
    phase settles on -180 from either side, or an undamped one whose
    response is real (0 or -180 by a rounding-size imaginary part), then
    stays on one side of the plot instead of flickering between its top
    and bottom. [-180, 180), as python-control's ``wrap_phase``: a lag of
    180 degrees, the usual one of mechanical paths, is -180.

    Parameters
    ----------
    values : ndarray of complex
        Frequency responses.

    Returns
    -------
    ndarray of float, the shape of `values`
        Their phases [deg], in [-180, 180).
    """
    degrees = np.degrees(np.angle(values))
    return np.where(np.abs(degrees) >= 180.0 - PHASE_TOLERANCE, -180.0, degrees)


def default_omega(frequencies: FloatArray, points: int = 2000) -> FloatArray:
    """A log grid from a fifth of the lowest to three times the highest mode.

    Rigid-body modes (frequency 0) are left out of the range: their
    ``1 / s^2`` shows at the grid's low end.

    Parameters
    ----------
    frequencies : ndarray
        The modal frequencies [rad/s].
    points : int
        The grid's size.

    Returns
    -------
    ndarray, shape (points,)
        [rad/s], increasing.
    """
    positive = np.asarray(frequencies)[np.asarray(frequencies) > 0]
    if positive.size == 0:  # rigid-body modes only: a decade either side of 1 rad/s
        return np.geomspace(0.1, 10.0, points)
    return np.geomspace(positive.min() / 5, positive.max() * 3, points)


def _response(
    system: control.InputOutputSystem, source: str, target: str, omega: FloatArray
) -> ComplexArray:
    response = control.frequency_response(system[target, source], omega)
    return np.asarray(response.complex).reshape(-1)


def _omega_grid(omega: ArrayLike | None, frequencies: FloatArray) -> FloatArray:
    """`omega` checked (positive frequencies), or `default_omega` of `frequencies`."""
    if omega is None:
        return default_omega(frequencies)
    grid: FloatArray = as_real_array(omega, "omega", ndim=1)
    if grid.size == 0 or (grid <= 0).any():
        raise ArgumentError(
            f"omega must be positive frequencies [rad/s]; got {grid.size} "
            f"value(s), smallest {grid.min() if grid.size else None}"
        )
    return grid


def _pairs(pairs: object) -> list[tuple[str, str]]:
    """`frequency_responses`' pairs checked: (input, output) names."""
    if isinstance(pairs, (str, bytes)) or not isinstance(pairs, Iterable):
        raise ArgumentTypeError(
            f"pairs must be a sequence of (input, output) name pairs; got {described(pairs)}"
        )
    checked = []
    for index, pair in enumerate(pairs):
        names = check_names(pair, f"pairs[{index}]", "names (input, output)")
        if len(names) != 2:
            raise ArgumentError(
                f"pairs[{index}] must be an (input, output) pair; got {len(names)} names"
            )
        checked.append((names[0], names[1]))
    return checked


def _designs(designs: object) -> list[tuple[str, ActuatedDesign]]:
    """`frequency_responses`' designs checked: ``[(name, design), ...]``."""
    if isinstance(designs, dict):
        items = list(designs.items())
    elif isinstance(designs, (str, bytes)) or not isinstance(designs, Iterable):
        raise ArgumentTypeError(
            "designs must be a dict of name -> linear design or a sequence of designs; "
            f"got {described(designs)}"
        )
    else:
        items = [(getattr(design, "name", None), design) for design in designs]
    for index, (name, design) in enumerate(items):
        instance_of(design, f"designs[{quoted(name) if name else index}]", ActuatedDesign)
        instance_of(name, f"the name of designs[{index}]", str)
    return items


def frequency_responses(
    system: GyroscopicSystem,
    actuators: Actuators,
    pairs: Iterable[Sequence[str]],
    *,
    designs: dict[str, ActuatedDesign] | Iterable[ActuatedDesign] = (),
    omega: ArrayLike | None = None,
    frequencies: ArrayLike | None = None,
) -> FrequencyResult:
    """python-control frequency responses of the open loop and closed loops.

    Parameters
    ----------
    system : GyroscopicSystem
    actuators : Actuators
    pairs : sequence of (input, output)
        Inputs: actuator names or ``Q_<q>`` disturbances; outputs: state
        names ``<q>``, ``<q>_dot``. From an actuator, the closed loops
        respond to a disturbance ``d_<actuator>`` added at that actuator.
    designs : mapping or sequence
        Linear designs through `actuators` (``name -> design`` or designs with
        a ``name``); their closed loops get the disturbance inputs.
    omega : array_like, optional
        Frequencies [rad/s]; default `default_omega`.
    frequencies : array_like, optional
        The modal frequencies to mark (default: from the plant's eigenvalues).

    Returns
    -------
    FrequencyResult
    """
    instance_of(system, "system", GyroscopicSystem)
    instance_of(actuators, "actuators", Actuators)
    pairs = _pairs(pairs)
    items = _designs(designs)
    if frequencies is None:
        eigenvalues = np.linalg.eigvals(system.state_matrices("Q")[0])
        frequencies = np.sort(eigenvalues.imag[eigenvalues.imag > 0])
    frequencies = as_real_array(frequencies, "frequencies", ndim=1)
    omega = _omega_grid(omega, frequencies)
    known_inputs = [*actuators.names, *system.force_names]
    for source, target in pairs:
        if source not in known_inputs or target not in system.state_names:
            raise ArgumentError(
                f"pairs: unknown input/output pair ({quoted(source)}, {quoted(target)}); "
                f"inputs: {listed(known_inputs, 8)}; outputs: "
                f"{listed(system.state_names, 8)}"
            )
    disturbances = sorted({source[2:] for source, _ in pairs if source.startswith("Q_")})
    open_loop = actuators.to_statespace(system, name="open_loop", disturbances=disturbances)
    responses = {("open loop", s, t): _response(open_loop, s, t, omega) for s, t in pairs}
    at_actuators = any(source in actuators.names for source, _ in pairs)
    observed: set[str] = set()
    for name, design in items:
        if not design.is_linear:
            continue
        if design.uses_observer:
            observed.add(name)
        loop = design.closed_loop_on(
            system, disturbances=disturbances, input_disturbances=at_actuators
        )
        for source, target in pairs:
            # from an actuator, in closed loop: a disturbance added at that actuator
            closed_source = source if source.startswith("Q_") else f"d_{source}"
            responses[(name, source, target)] = _response(loop, closed_source, target, omega)
    return FrequencyResult(
        omega=read_only(omega),
        responses=responses,
        modal_frequencies=read_only(frequencies),
        through_observer=frozenset(observed),
        units={target: system.unit_of(target) for _, target in pairs},
    )
