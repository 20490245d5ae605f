"""The relay on one general modal block: exact against exact.py, closed forms
and an independent event-driven integration (solve_ivp)."""

import math

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp

from workbench.errors import ArgumentError, DimensionError, ResourceLimitError
from workbench.laws.modal import relay_levels
from workbench.simulation import exact
from workbench.simulation.block_relay import (
    BRAKE_LOWER,
    BRAKE_UPPER,
    block_relay_segments,
    block_relay_settling,
    block_segment_metrics,
    evaluate_block_segments,
)

RIGID = np.array([[0.0, 1.0], [0.0, 0.0]])
OPTIONS = {"rtol": 1e-10, "atol": 1e-14, "method": "DOP853", "dense_output": True}


def oscillatory(sigma, omega):
    return np.array([[sigma, omega], [-omega, sigma]])


# --- an independent solution: solve_ivp piece by piece, events on the switching surfaces ---


def landing(sigma, omega, gain, deadband, xi, eta):
    """Filippov's rule for the regime of an oscillatory pair (restated here)."""
    if eta > deadband:
        return "above"
    if eta < -deadband:
        return "below"
    inward = -omega * xi + sigma * deadband  # eta' under u = 0 on the upper edge
    if eta == deadband and inward > 0:
        return "slide+" if inward - gain / omega < 0 else "above"
    inward = -omega * xi - sigma * deadband
    if eta == -deadband and inward < 0:
        return "slide-" if inward + gain / omega > 0 else "below"
    return "inside"


def _rotation_piece(sigma, omega, gain, deadband, mode, t, x, duration):
    u = {"above": -gain, "below": gain, "inside": 0.0}[mode]

    def upper(_, y):
        return y[1] - deadband

    def lower(_, y):
        return y[1] + deadband

    upper.terminal = lower.terminal = True
    upper.direction = -1 if mode == "above" else 1
    lower.direction = 1 if mode == "below" else -1
    events = {"above": [upper], "below": [lower], "inside": [upper, lower]}[mode]

    def rhs(_, y):
        return [sigma * y[0] + omega * y[1], -omega * y[0] + sigma * y[1] + u / omega]

    # steps of a hundredth of a period, so that a grazing crossing is not stepped over
    step = 0.02 * math.pi / omega
    solution = solve_ivp(rhs, (t, duration), x, events=events, max_step=step, **OPTIONS)
    hit = [i for i, times in enumerate(solution.t_events) if times.size]
    if not hit:
        return solution, None
    edge = deadband if events[hit[0]] is upper else -deadband
    state = [solution.y_events[hit[0]][0][0], edge]
    following = landing(sigma, omega, gain, deadband, *state)
    return solution, (solution.t_events[hit[0]][0], state, following)


def _slide_piece(sigma, omega, gain, deadband, mode, t, x, duration):
    edge = deadband if mode == "slide+" else -deadband
    saturation = -gain if mode == "slide+" else gain

    def released(_, y):
        return omega * (omega * y[0] - sigma * edge)

    def saturated(_, y):
        return omega * (omega * y[0] - sigma * edge) - saturation

    released.terminal = saturated.terminal = True
    solution = solve_ivp(
        lambda _, y: [sigma * y[0] + omega * edge],
        (t, duration),
        [x[0]],
        events=[released, saturated],
        **OPTIONS,
    )
    hit = [i for i, times in enumerate(solution.t_events) if times.size]
    if not hit:
        return solution, None
    following = "inside" if hit[0] == 0 else ("above" if mode == "slide+" else "below")
    state = [solution.y_events[hit[0]][0][0], edge]
    return solution, (solution.t_events[hit[0]][0], state, following)


def integrated_oscillatory(sigma, omega, gain, deadband, xi0, eta0, duration):
    """(start, mode, state function) of each piece, by solve_ivp with events."""
    t, x = 0.0, [xi0, eta0]
    mode = landing(sigma, omega, gain, deadband, *x)
    pieces = []
    while t < duration:
        if mode.startswith("slide"):
            solution, event = _slide_piece(sigma, omega, gain, deadband, mode, t, x, duration)
            edge = deadband if mode == "slide+" else -deadband

            def state(times, s=solution.sol, e=edge):
                return np.vstack([s(times)[0], np.full(times.size, e)])

        else:
            solution, event = _rotation_piece(sigma, omega, gain, deadband, mode, t, x, duration)
            state = solution.sol
        pieces.append((t, mode, state))
        if event is None:
            break
        t, x, mode = event
    return pieces


def integrated_rigid(gain, deadband, xi0, eta0, duration):
    """The rigid block by solve_ivp: relay levels with events on s = +-d, braking
    (the level just outside the edge) with an event on eta = 0, then rest."""

    def switching(y):
        return y[0] + y[1] * abs(y[1]) / (2 * gain)

    def piece(u, events, t, x):
        for event in events:
            event.terminal = True
        return solve_ivp(lambda _, y: [y[1], u], (t, duration), x, events=events, **OPTIONS)

    def falls_to(level):
        def event(_, y):
            return switching(y) - level

        event.direction = -1
        return event

    def rises_to(level):
        def event(_, y):
            return switching(y) - level

        event.direction = 1
        return event

    def stops(_, y):
        return y[1]

    s0 = switching([xi0, eta0])
    mode = "minus" if s0 > deadband else "plus" if s0 < -deadband else "zero"
    t, x, pieces = 0.0, [xi0, eta0], []
    while t < duration:
        if mode == "rest":
            pieces.append((t, mode, lambda times, x=x: np.outer(x, np.ones(times.size))))
            break
        u, events = {
            "minus": (-gain, [falls_to(deadband)]),
            "plus": (gain, [rises_to(-deadband)]),
            "zero": (0.0, [rises_to(deadband), falls_to(-deadband)]),
            "brake-minus": (-gain, [stops]),
            "brake-plus": (gain, [stops]),
        }[mode]
        solution = piece(u, events, t, x)
        pieces.append((t, mode, solution.sol))
        hit = [i for i, times in enumerate(solution.t_events) if times.size]
        if not hit:
            break
        t, x = solution.t_events[hit[0]][0], list(solution.y_events[hit[0]][0])
        if mode.startswith("brake"):
            mode = "rest"
        elif mode == "zero" or deadband == 0.0:  # (no band to coast through)
            mode = "brake-minus" if x[1] > 0 else "brake-plus"
        else:
            mode = "zero"
    return pieces


def evaluated_pieces(pieces, times):
    state = np.empty((2, times.size))
    starts = np.array([p[0] for p in pieces])
    index = np.searchsorted(starts, times, side="right") - 1
    for number, (_, _, function) in enumerate(pieces):
        chosen = index == number
        if chosen.any():
            state[:, chosen] = function(times[chosen])
    return state


# --- sigma = 0: exact.py's solution ------------------------------------------------------------

UNDAMPED = [
    (0.3, 0.1, 0.4, 0.01),  # excursions, then a slide
    (-0.002, 0.001, 0.5, 0.001),  # on the upper edge, sliding at once
    (0.0, 0.001, 0.5, 0.001),  # on the upper edge with xi = 0: stays inside
    (0.3, -0.4, 0.5, 0.0),  # no deadband: slides into a Filippov equilibrium
    (0.5, 0.5, 0.05, 0.001),  # weak relay: 60 pieces
    (1.0, -2.0, 3.0, 0.05),  # below, then above, then a slide
    (-0.25, 0.5, 1.0, 0.0),  # d = 0, to the equilibrium at the relay's centre
]


@pytest.mark.parametrize("xi0, eta0, gain, deadband", UNDAMPED)
def test_an_undamped_block_is_exact_py(xi0, eta0, gain, deadband):
    omega, duration = 2.0, 60.0
    block = oscillatory(0.0, omega)
    ours = block_relay_segments(block, "oscillatory", gain, deadband, xi0, eta0, duration)
    theirs = exact.relay_segments(omega, gain, deadband, xi0, eta0, duration)
    # exact.py may open with an empty piece where its first regime is left at once
    theirs_kept = [s for s in theirs if s.stop > s.start]
    assert [s.regime for s in ours] == [s.regime for s in theirs_kept]
    scale = max(abs(xi0), abs(eta0))
    for mine, reference in zip(ours, theirs_kept, strict=True):
        assert mine.start == pytest.approx(reference.start, rel=1e-12, abs=1e-12)
        assert mine.stop == pytest.approx(reference.stop, rel=1e-12, abs=1e-12)
        assert mine.xi == pytest.approx(reference.xi, rel=1e-12, abs=1e-12 * scale)
        assert mine.eta == pytest.approx(reference.eta, rel=1e-12, abs=1e-12 * scale)
    times = np.linspace(0.0, duration, 6001)
    for mine, reference in zip(
        evaluate_block_segments(block, "oscillatory", gain, deadband, ours, times),
        exact.evaluate_segments(omega, gain, deadband, theirs, times),
        strict=True,
    ):
        np.testing.assert_allclose(mine, reference, rtol=0, atol=1e-12 * max(scale, gain))
    np.testing.assert_allclose(
        block_segment_metrics(block, "oscillatory", gain, deadband, ours),
        exact.segment_metrics(omega, gain, deadband, theirs),
        rtol=1e-12,
    )
    for band in (deadband, 2 * deadband, 0.05, 0.2):
        mine = block_relay_settling(block, "oscillatory", gain, deadband, ours, band)
        reference = exact.relay_settling(omega, gain, deadband, theirs, band)
        if math.isnan(reference):
            assert math.isnan(mine)
        else:
            assert mine == pytest.approx(reference, rel=1e-12, abs=1e-12)


# --- damped and unstable oscillatory blocks ----------------------------------------------------

GENERAL = [
    (-0.1, 2.0, 0.5, 0.01, 0.3, 0.1, 30.0),  # damped: excursions, a slide, inside for good
    (-0.3, 2.0, 0.5, 0.01, 1.0, -0.5, 30.0),  # heavily damped, sliding on the lower edge
    (-0.05, 3.0, 2.0, 0.02, 0.6, 0.6, 20.0),
    (-0.1, 2.0, 0.5, 0.0, 0.3, 0.1, 20.0),  # no deadband: xi decays along eta = 0 for ever
    (0.05, 2.0, 1.0, 0.01, 0.3, 0.1, 30.0),  # unstable, strong relay: slides on both edges
    (0.3, 2.0, 2.0, 0.02, 0.5, 0.0, 20.0),  # unstable: slides that end saturated, below
    (0.1, 2.0, 2.0, 0.0, 0.3, 0.1, 20.0),  # unstable, no deadband
]


@pytest.mark.parametrize("sigma, omega, gain, deadband, xi0, eta0, duration", GENERAL)
def test_a_general_block_agrees_with_an_integration(
    sigma, omega, gain, deadband, xi0, eta0, duration
):
    block = oscillatory(sigma, omega)
    segments = block_relay_segments(block, "oscillatory", gain, deadband, xi0, eta0, duration)
    pieces = integrated_oscillatory(sigma, omega, gain, deadband, xi0, eta0, duration)
    assert [s.regime for s in segments] == [p[1] for p in pieces]
    starts = np.array([s.start for s in segments])
    np.testing.assert_allclose(starts, [p[0] for p in pieces], rtol=0, atol=1e-7)
    times = np.linspace(0.0, duration, 3001)
    xi, eta, _ = evaluate_block_segments(block, "oscillatory", gain, deadband, segments, times)
    reference = evaluated_pieces(pieces, times)
    size = np.abs(reference).max()
    np.testing.assert_allclose(np.vstack([xi, eta]), reference, rtol=0, atol=1e-7 * size)


@pytest.mark.parametrize("sigma, omega, gain, deadband, xi0, eta0, duration", GENERAL)
def test_switchings_are_on_the_edges_and_pieces_join(
    sigma, omega, gain, deadband, xi0, eta0, duration
):
    block = oscillatory(sigma, omega)
    segments = block_relay_segments(block, "oscillatory", gain, deadband, xi0, eta0, duration)
    assert segments[0].start == 0.0 and segments[-1].stop == duration
    for before, after in zip(segments, segments[1:], strict=False):
        assert before.stop == after.start
        xi, eta, _ = evaluate_block_segments(
            block, "oscillatory", gain, deadband, [before], np.array([after.start])
        )
        scale = max(deadband, math.hypot(before.xi, before.eta))
        assert abs(abs(eta[0]) - deadband) <= 1e-12 * scale
        assert abs(after.eta) == deadband
        assert xi[0] == pytest.approx(after.xi, rel=1e-12, abs=1e-14 * scale)


@pytest.mark.parametrize("sigma, omega, gain, deadband, xi0, eta0, duration", GENERAL[::2])
def test_levels_follow_the_relay_rule_and_filippov(
    sigma, omega, gain, deadband, xi0, eta0, duration
):
    block = oscillatory(sigma, omega)
    segments = block_relay_segments(block, "oscillatory", gain, deadband, xi0, eta0, duration)
    for segment in segments:
        times = np.linspace(segment.start, segment.stop, 9)[1:-1]
        xi, eta, level = evaluate_block_segments(
            block, "oscillatory", gain, deadband, segments, times
        )
        if segment.regime.startswith("slide"):
            # the equivalent level holds eta' = 0 and lies between 0 and -+k
            rate = -omega * xi + sigma * eta + level / omega
            np.testing.assert_allclose(rate, 0.0, atol=1e-12 * gain)
            sign = -1.0 if segment.regime == "slide+" else 1.0
            assert np.all(sign * level >= -1e-12) and np.all(sign * level <= gain * (1 + 1e-12))
        else:
            expected = relay_levels(eta[None, :], np.array([gain]), np.array([deadband]))[0]
            np.testing.assert_array_equal(level, expected)


@pytest.mark.parametrize("case", [GENERAL[0], GENERAL[4], GENERAL[5]])
def test_block_metrics_are_exact_integrals(case):
    sigma, omega, gain, deadband, xi0, eta0, duration = case
    block = oscillatory(sigma, omega)
    segments = block_relay_segments(block, "oscillatory", gain, deadband, xi0, eta0, duration)
    fuel = energy = 0.0
    for segment in segments:

        def force(t, segment=segment):
            times = np.array([segment.start + t])
            return (
                abs(
                    evaluate_block_segments(block, "oscillatory", gain, deadband, [segment], times)[
                        2
                    ][0]
                )
                / omega
            )

        span = segment.stop - segment.start
        value = quad(force, 0.0, span, epsabs=1e-15, epsrel=1e-13)[0]
        fuel += value
        # chattering at full force k / omega for the fraction |Z_eq| / (k / omega)
        energy += value * (gain / omega if segment.regime != "inside" else 0.0)
    np.testing.assert_allclose(
        block_segment_metrics(block, "oscillatory", gain, deadband, segments),
        [fuel, energy, gain / omega],
        rtol=1e-11,
    )


def _grid_settling(xi, eta, times, band):
    outside = np.flatnonzero(np.hypot(xi, eta) > band * (1 + 1e-9))
    if outside.size == 0:
        return 0.0
    return math.nan if outside[-1] == times.size - 1 else times[outside[-1]]


@pytest.mark.parametrize(
    "block, kind, gain, deadband, xi0, eta0, duration, bands",
    [
        (oscillatory(-0.1, 2.0), "oscillatory", 0.5, 0.01, 0.3, 0.1, 30.0, [0.01, 0.02, 0.05, 0.2]),
        (oscillatory(0.05, 2.0), "oscillatory", 1.0, 0.01, 0.3, 0.1, 30.0, [0.01, 0.05, 0.2, 0.5]),
        (oscillatory(0.3, 2.0), "oscillatory", 2.0, 0.02, 0.5, 0.0, 20.0, [0.3, 0.6]),
        (RIGID, "rigid", 0.2, 0.05, 0.3, 0.4, 20.0, [0.05, 0.1, 0.3]),
        (RIGID, "rigid", 0.2, 0.05, 2.0, -1.0, 20.0, [0.05, 0.5, 1.5]),
    ],
)
def test_block_settling_against_a_fine_grid(
    block, kind, gain, deadband, xi0, eta0, duration, bands
):
    segments = block_relay_segments(block, kind, gain, deadband, xi0, eta0, duration)
    times = np.linspace(0.0, duration, 1_000_001)
    xi, eta, _ = evaluate_block_segments(block, kind, gain, deadband, segments, times)
    for band in bands:
        settled = block_relay_settling(block, kind, gain, deadband, segments, band)
        on_grid = _grid_settling(xi, eta, times, band)
        if math.isnan(on_grid):
            assert math.isnan(settled)
        else:  # the last grid point outside is at most one step before the crossing
            assert on_grid <= settled <= on_grid + times[1] * (1 + 1e-9)


def test_a_growing_spiral_leaves_the_band_at_its_first_crossing():
    """From 1e-8 the envelope needs 440 half-turns to reach d = 0.01: the
    skipped ones stay inside, and the crossing is the first."""
    block, deadband = oscillatory(0.01, 2.0), 0.01
    segments = block_relay_segments(block, "oscillatory", 0.5, deadband, 1e-8, 0.0, 2000.0)
    first = segments[0]
    assert first.regime == "inside"
    assert first.stop == pytest.approx(math.log(deadband / 1e-8) / 0.01, abs=math.pi / 2.0)
    times = np.linspace(0.0, first.stop, 2_000_001)
    _, eta, _ = evaluate_block_segments(block, "oscillatory", 0.5, deadband, [first], times)
    assert np.abs(eta[:-1]).max() < deadband
    assert abs(abs(eta[-1]) - deadband) <= 1e-12 * deadband


def test_an_unstable_block_under_a_weak_relay_hits_the_segment_limit():
    block = oscillatory(0.01, 2.0)
    with pytest.raises(ResourceLimitError, match="more than 100 relay segments"):
        block_relay_segments(block, "oscillatory", 1e-4, 0.001, 1.0, 0.0, 1e3, max_segments=100)


# --- the rigid block ---------------------------------------------------------------------------


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_rigid_switching_instants_in_closed_form(sign):
    gain, deadband, start = 0.2, 0.05, 0.5
    segments = block_relay_segments(RIGID, "rigid", gain, deadband, sign * start, 0.0, 20.0)
    accelerate = math.sqrt((start - deadband) / gain)
    coast = accelerate + 2 * deadband / (gain * accelerate)
    rest = coast + accelerate
    brake = BRAKE_LOWER if sign > 0 else BRAKE_UPPER
    assert [s.regime for s in segments] == [
        "above" if sign > 0 else "below",
        "inside",
        brake,
        "inside",
    ]
    np.testing.assert_allclose(
        [s.stop for s in segments[:3]], [accelerate, coast, rest], rtol=1e-10
    )
    xi, eta, level = evaluate_block_segments(
        RIGID, "rigid", gain, deadband, segments, np.array([accelerate, coast, rest, 20.0])
    )
    speed = gain * accelerate
    np.testing.assert_allclose(eta, -sign * np.array([speed, speed, 0.0, 0.0]), atol=1e-10)
    np.testing.assert_allclose(
        xi,
        sign
        * np.array(
            [(start + deadband) / 2, -deadband + (start - deadband) / 2, -deadband, -deadband]
        ),
        atol=1e-10,
    )
    assert (segments[-1].xi, segments[-1].eta) == (-sign * deadband, 0.0)
    assert level[-1] == 0.0
    fuel, energy, peak = block_segment_metrics(RIGID, "rigid", gain, deadband, segments)
    np.testing.assert_allclose(
        [fuel, energy, peak], [2 * gain * accelerate, 2 * gain**2 * accelerate, gain]
    )


@pytest.mark.parametrize(
    "xi0, eta0, deadband",
    [
        (0.3, 0.4, 0.05),
        (-0.2, 0.5, 0.05),
        (0.01, -0.3, 0.05),
        (2.0, -1.0, 0.05),
        (0.04, 0.06, 0.05),
        (0.3, 0.1, 0.0),
    ],
)
def test_a_rigid_block_agrees_with_an_integration(xi0, eta0, deadband):
    gain, duration = 0.2, 30.0
    segments = block_relay_segments(RIGID, "rigid", gain, deadband, xi0, eta0, duration)
    pieces = integrated_rigid(gain, deadband, xi0, eta0, duration)
    names = {"minus": "above", "plus": "below", "zero": "inside", "rest": "inside"}
    names |= {"brake-minus": BRAKE_UPPER, "brake-plus": BRAKE_LOWER}
    kept = [p for p, q in zip(pieces, pieces[1:] + [None], strict=True) if q is None or q[0] > p[0]]
    assert [s.regime for s in segments] == [names[p[1]] for p in kept]
    np.testing.assert_allclose([s.start for s in segments], [p[0] for p in kept], rtol=0, atol=1e-8)
    times = np.linspace(0.0, duration, 3001)
    xi, eta, level = evaluate_block_segments(RIGID, "rigid", gain, deadband, segments, times)
    reference = evaluated_pieces(kept, times)
    np.testing.assert_allclose(np.vstack([xi, eta]), reference, rtol=0, atol=1e-8)
    final = segments[-1]
    assert final.regime == "inside" and final.eta == 0.0 and abs(final.xi) == deadband
    # the switching rule holds off the edges; on a braking arc s stays on its edge
    switching = xi + eta * np.abs(eta) / (2 * gain)
    starts = np.array([s.start for s in segments])
    regime = np.array([s.regime for s in segments])[np.searchsorted(starts, times, "right") - 1]
    braking = (regime == BRAKE_UPPER) | (regime == BRAKE_LOWER)
    np.testing.assert_allclose(np.abs(switching[braking]), deadband, atol=1e-12)
    np.testing.assert_array_equal(level[braking], np.where(eta[braking] > 0, -gain, gain))
    off_edges = ~braking & (np.abs(np.abs(switching) - deadband) > 1e-9)
    expected = relay_levels(switching[None, off_edges], np.array([gain]), np.array([deadband]))[0]
    np.testing.assert_array_equal(level[off_edges], expected)


# --- rest, no control, bad blocks --------------------------------------------------------------


@pytest.mark.parametrize(
    "block, kind, xi0, eta0",
    [
        (RIGID, "rigid", 0.05, 0.0),  # at rest on the edge of the closed band
        (RIGID, "rigid", -0.02, 0.0),
        (oscillatory(-0.2, 2.0), "oscillatory", 0.0, 0.05),  # on the edge, turning in
        (oscillatory(-0.2, 2.0), "oscillatory", 0.01, -0.02),
        (oscillatory(0.2, 2.0), "oscillatory", 0.0, 0.0),  # an unstable block at its equilibrium
    ],
)
def test_a_state_at_rest_in_the_band_stays(block, kind, xi0, eta0):
    segments = block_relay_segments(block, kind, 0.5, 0.05, xi0, eta0, 100.0)
    assert len(segments) == 1 and segments[0].regime == "inside"
    assert block_segment_metrics(block, kind, 0.5, 0.05, segments) == (0.0, 0.0, 0.0)
    assert block_relay_settling(block, kind, 0.5, 0.05, segments, 0.05) == 0.0


def test_without_gain_a_rigid_block_drifts_and_an_oscillatory_one_turns_freely():
    segments = block_relay_segments(RIGID, "rigid", 0.0, 0.01, 0.3, -0.1, 10.0)
    times = np.linspace(0.0, 10.0, 11)
    xi, eta, level = evaluate_block_segments(RIGID, "rigid", 0.0, 0.01, segments, times)
    np.testing.assert_allclose(xi, 0.3 - 0.1 * times, rtol=1e-15, atol=1e-15)
    assert np.all(eta == -0.1) and np.all(level == 0.0)
    block = oscillatory(-0.1, 2.0)
    segments = block_relay_segments(block, "oscillatory", 0.0, 0.01, 0.3, -0.1, 10.0)
    xi, eta, _ = evaluate_block_segments(block, "oscillatory", 0.0, 0.01, segments, times)
    free = exact.pair_response(block[None], np.array([0.3, -0.1]), times)
    np.testing.assert_allclose(np.vstack([xi, eta]), free, rtol=1e-13, atol=1e-15)


@pytest.mark.parametrize(
    "block, kind, error, message",
    [
        (np.diag([-1.0, -2.0]), "real", ArgumentError, "kind is 'real'"),
        (np.eye(3), "rigid", DimensionError, r"block has shape \(3, 3\)"),
        (np.array([[0.0, 2.0], [0.0, 0.0]]), "rigid", ArgumentError, "a rigid block"),
        (np.array([[0.0, -2.0], [2.0, 0.0]]), "oscillatory", ArgumentError, "omega > 0"),
        (np.array([[-0.1, 2.0], [-2.0, -0.2]]), "oscillatory", ArgumentError, "oscillatory"),
    ],
)
def test_bad_blocks_are_refused(block, kind, error, message):
    with pytest.raises(error, match=message):
        block_relay_segments(block, kind, 1.0, 0.01, 0.1, 0.0, 1.0)
