"""Actuators, coupled comparators (LQR, pole placement, coupled observer) and
modal laws realized through the actuators."""

import warnings

import control
import numpy as np
import pytest
import scipy.integrate
import scipy.optimize
from conftest import PAPER_DESIGN, random_gyroscopic, random_spd

from workbench import (
    Actuators,
    DimensionError,
    GyroscopicSystem,
    ModalDamping,
    NonFiniteError,
    NotPositiveDefiniteError,
    NotSymmetricError,
    ObserverBasedDesign,
    UncontrollableError,
    UnobservableError,
    design_coupled_observer,
    design_lqr,
    design_observer,
    design_pole_placement,
    load_design,
    modal_analysis,
    realization_table,
    realize,
)
from workbench.laws import quadratic_cost
from workbench.laws.realizability import unrealizable_share


def assert_same_poles(actual, expected, atol):
    """Equal as multisets: matched by the assignment of least total distance."""
    actual, expected = np.asarray(actual), np.asarray(expected)
    assert actual.shape == expected.shape
    distance = np.abs(actual[:, None] - expected[None, :])
    rows, columns = scipy.optimize.linear_sum_assignment(distance)
    assert distance[rows, columns].max() <= atol, distance[rows, columns].max()


@pytest.fixture(scope="module")
def paper():
    design = load_design(PAPER_DESIGN)
    modes = design.modes()
    return design, modes, modes.system, design.actuators


def full_actuators(system):
    return Actuators([f"F_{q}" for q in system.coordinates], np.eye(system.n))


def test_actuated_plant_is_the_coupled_plant_with_b_q(rng):
    system = GyroscopicSystem(*random_gyroscopic(rng, 4))
    b_q = rng.standard_normal((4, 2))
    actuators = Actuators(["u1", "u2"], b_q, limits=[1.0, np.inf])
    plant = actuators.to_statespace(system)
    a = -np.linalg.solve(system.M, system.G)
    b = np.linalg.solve(system.M, np.vstack([b_q, np.zeros((4, 2))]))
    np.testing.assert_allclose(plant.A, a, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(plant.B, b, rtol=1e-12, atol=1e-12)
    assert plant.input_labels == ["u1", "u2"]
    # the modal influence is P^T [B_q; 0]: w' = A w + B_w F
    modes = modal_analysis(system)
    to_modal = modes.P.T @ system.M
    np.testing.assert_allclose(to_modal @ b, actuators.modal_influence(modes), atol=1e-12)


@pytest.mark.parametrize(
    "kwargs, error, match",
    [
        ({"names": ["a"], "influence": np.ones((3, 2))}, DimensionError, "expected \\(n, 1\\)"),
        ({"names": ["a", "a"], "influence": np.ones((3, 2))}, ValueError, "repeated: a"),
        ({"names": ["1a"], "influence": np.ones((3, 1))}, ValueError, "identifiers"),
        ({"names": ["a"], "influence": np.ones((3, 1)), "limits": [0.0]}, ValueError, "positive"),
        (
            {"names": ["a"], "influence": np.ones((3, 1)), "limits": [1.0, 2.0]},
            DimensionError,
            "limits has 2 entries",
        ),
        ({"names": "ab", "influence": np.ones((3, 1))}, TypeError, "string"),
    ],
)
def test_actuators_reject_bad_input(kwargs, error, match):
    with pytest.raises(error, match=match):
        Actuators(**kwargs)


def test_full_actuation_loses_exactly_the_unrealizable_share(paper):
    """Two routes: the least-squares residual of a unit Z_r with one actuator
    per coordinate equals the unrealizable share of laws/realizability.py."""
    _, modes, system, _ = paper
    table = realization_table(modes, full_actuators(system))
    np.testing.assert_allclose(table["lost"], unrealizable_share(modes), atol=1e-7)
    # what is kept lands on the mode itself or on others: |Pi e|^2 = 1 - lost^2
    kept = table["Y_r"] ** 2 + table["Z_r"] ** 2 + table["other modes"] ** 2
    np.testing.assert_allclose(kept, 1 - table["lost"] ** 2, atol=1e-12)
    assert table["lost"].max() > 0.5  # the gyroscopic coupling: modes 3-5 lose over half


def test_nongyroscopic_plant_is_realized_exactly(rng):
    """With as many actuators as coordinates and g = 0 the modal law is exact:
    no residual, no spillover, the intended poles obtained."""
    system = GyroscopicSystem(random_spd(rng, 5), np.zeros((5, 5)), random_spd(rng, 5))
    modes = modal_analysis(system)
    actuators = Actuators([f"u{i}" for i in range(5)], random_spd(rng, 5))
    table = realization_table(modes, actuators)
    assert table["lost"].max() < 1e-10 and table["other modes"].max() < 1e-10
    realized = realize(modes, actuators, ModalDamping(0.3))
    assert realized.residual < 1e-10 and realized.spillover < 1e-10
    np.testing.assert_allclose(realized.poles, realized.intended_poles, atol=1e-10)


def test_realized_poles_by_two_routes(paper):
    """The interconnected loop's poles equal eig(A + Pi K_m) in modal coordinates."""
    design, modes, _, actuators = paper
    realized = realize(modes, actuators, design.law("proportional", modes))
    direct = np.linalg.eigvals(modes.A + realized.projector @ realized.modal_gain)
    assert_same_poles(realized.poles, direct, atol=1e-9)
    assert realized.poles.real.max() < 0  # stable, though not at the intended poles
    assert np.abs(realized.poles - realized.intended_poles).max() > 1e-3


def test_lqr_cost_is_the_riccati_cost_and_is_not_beaten(paper, rng):
    design, modes, system, actuators = paper
    lqr = design_lqr(system, actuators)
    assert lqr.poles.real.max() < 0
    x0 = design.simulation.initial_state
    a, _ = system.state_matrices("Q")
    b = actuators.input_matrix(system)
    # route 1: Riccati, x0^T S x0; route 2: simulate the interconnected loop
    times = np.linspace(0, 40, 40001)
    response = control.initial_response(lqr.closed_loop, times, x0)
    x, forces = response.outputs[:16], response.outputs[16:]
    integrand = np.einsum("it,ij,jt->t", x, lqr.state_weight, x) + (forces**2).sum(axis=0)
    simulated = scipy.integrate.trapezoid(integrand, times)
    riccati = float(x0 @ lqr.riccati @ x0)
    assert simulated == pytest.approx(riccati, rel=1e-4)
    assert lqr.cost(x0) == pytest.approx(riccati, rel=1e-9)
    # no other stabilizing linear state feedback does better on LQR's own cost
    others = [
        design_pole_placement(
            system, actuators, design.law("proportional", modes).poles(modes.frequencies)
        ).gain,
        realize(modes, actuators, design.law("proportional", modes)).gain,
    ]
    for _ in range(20):
        others.append(lqr.gain * (1 + 0.3 * rng.standard_normal(lqr.gain.shape)))
    tried = 0
    for gain in others:
        cost = quadratic_cost(a, b, gain, lqr.state_weight, lqr.control_weight)
        if not np.isfinite(cost).all():
            continue  # not stabilizing: infinite cost
        tried += 1
        gap = np.linalg.eigvalsh((cost + cost.T) / 2 - lqr.riccati)
        assert gap.min() >= -1e-8 * np.abs(lqr.riccati).max()
    assert tried >= 15


def test_pole_placement_places_the_modal_poles(paper):
    design, modes, system, actuators = paper
    poles = design.law("proportional", modes).poles(modes.frequencies)
    placed = design_pole_placement(system, actuators, poles)
    np.testing.assert_allclose(placed.poles, poles, atol=1e-8)
    # the interconnection has them too (python-control's route)
    assert_same_poles(placed.closed_loop.poles(), poles, atol=1e-7)
    # the energy coordinates keep the gain moderate (docs/comparison.md)
    assert np.abs(placed.gain).max() < 1e5


def test_coupled_observer_and_separation(paper):
    design, modes, system, actuators = paper
    observer = design_coupled_observer(
        system, actuators, design.observer.sensors, design.observer.poles
    )
    assert observer.max_pole_error < 1e-8
    feedback = design_pole_placement(
        system, actuators, design.law("proportional", modes).poles(modes.frequencies)
    )
    combined = ObserverBasedDesign(feedback, observer)
    expected = np.concatenate([feedback.poles, observer.achieved])
    np.testing.assert_allclose(combined.poles, expected, atol=1e-6)
    assert combined.controller.nstates == 16


def test_realized_law_through_modal_observer_separates(paper):
    design, modes, _, actuators = paper
    observer = design.design_observer(modes)
    law = design.law("proportional", modes)
    through = realize(modes, actuators, law, observer=observer)
    direct = realize(modes, actuators, law)
    expected = np.concatenate([direct.poles, observer.achieved])
    assert_same_poles(through.closed_loop.poles(), expected, atol=1e-6)


def uncontrollable_plant():
    """Two decoupled rotors; the actuator pushes the first one only."""
    m = np.eye(4)
    g = np.zeros((4, 4))
    g[0, 1], g[1, 0] = 1.0, -1.0
    k = np.diag([4.0, 4.0, 9.0, 9.0])
    return GyroscopicSystem(m, g, k), Actuators(["u"], [[1.0], [0.0], [0.0], [0.0]])


def test_uncontrollable_actuators_are_named():
    system, actuators = uncontrollable_plant()
    with pytest.raises(UncontrollableError, match=r"leave uncontrollable: mode 3 \(3 rad/s\)"):
        design_lqr(system, actuators)
    with pytest.raises(UncontrollableError, match="uncontrollable"):
        realize(modal_analysis(system), actuators, ModalDamping(0.1))


def test_pole_multiplicity_beyond_the_actuators(paper):
    _, _, system, _ = paper
    actuators = Actuators(["T1", "T2"], np.eye(8)[:, :2])
    poles = [-1.0] * 3 + [-2.0] * 3 + [complex(-1, s * w) for w in range(1, 6) for s in (1, -1)]
    with pytest.raises(ValueError, match="requested 3 times; 2 actuator"):
        design_pole_placement(system, actuators, poles)


@pytest.mark.parametrize(
    "kwargs, error, match",
    [
        (
            {"control_weight": -1.0},
            NotPositiveDefiniteError,
            "control_weight is not positive definite",
        ),
        ({"control_weight": np.zeros(8)}, NotPositiveDefiniteError, "control_weight"),
        (
            {"state_weight": -np.eye(16)},
            NotPositiveDefiniteError,
            "state_weight is not positive semidefinite",
        ),
        ({"state_weight": np.triu(np.ones((16, 16)))}, NotSymmetricError, "state_weight"),
        ({"control_weight": np.eye(3)}, DimensionError, r"expected \(8, 8\)"),
    ],
)
def test_lqr_rejects_bad_weights(paper, kwargs, error, match):
    _, _, system, actuators = paper
    with pytest.raises(error, match=match):
        design_lqr(system, actuators, **kwargs)


def test_coupled_observer_rejects_blind_sensors():
    system, _ = uncontrollable_plant()
    actuators = Actuators(["u"], np.ones((4, 1)))
    poles = [complex(-1, s * w) for w in (1, 2, 3, 4) for s in (1, -1)]
    with pytest.raises(UnobservableError, match="unobservable"):
        design_coupled_observer(system, actuators, ["q1"], poles)


def test_actuator_names_must_not_clash_with_states(paper):
    """Nor with the other signals of the loops: the modal coordinates and the
    estimates (an actuator named eta1 would be hidden behind the modal eta1)."""
    _, _, system, _ = paper
    with pytest.raises(ValueError, match="differ from the state names.*got theta1, theta2"):
        design_lqr(system, Actuators(system.coordinates, np.eye(8)))
    for names in (["eta1"], ["xi8"], ["theta1_dot_hat"], ["xi2_hat"]):
        with pytest.raises(ValueError, match=f"actuator names must differ.*got {names[0]}$"):
            design_lqr(system, Actuators(names, np.eye(8)[:, :1]))


def test_closed_loop_matrix_matches_the_interconnection(paper):
    """The sweep route against control.interconnect, on another spin rate."""
    design, modes, system, actuators = paper
    other = design.system(spin_rate=design.spin_rate * 1.1)
    law = design.law("proportional", modes)
    observer = design.design_observer(modes)
    feedback = design_pole_placement(system, actuators, law.poles(modes.frequencies))
    coupled_observer = design_coupled_observer(
        system, actuators, design.observer.sensors, design.observer.poles
    )
    for item in (
        design_lqr(system, actuators),
        realize(modes, actuators, law),
        realize(modes, actuators, law, observer=observer),
        ObserverBasedDesign(feedback, coupled_observer),
    ):
        matrix = item.closed_loop_matrix_on(other)
        assert_same_poles(np.linalg.eigvals(matrix), item.closed_loop_on(other).poles(), atol=1e-7)


@pytest.mark.parametrize("designed", [0, 9, 2.5, "2", True])
def test_realize_rejects_bad_designed_modes(paper, designed):
    design, modes, _, actuators = paper
    with pytest.raises(DimensionError, match=r"designed_modes must be an integer in 1..8"):
        realize(modes, actuators, design.law("proportional", modes), designed_modes=designed)


def test_actuators_reject_non_finite_influence():
    with pytest.raises(NonFiniteError, match="influence contains non-finite"):
        Actuators(["a"], [[np.nan]])


# -- the placement of the coupled comparators: modal by default, YT as an option ------------


def relative_errors(achieved, requested):
    return np.abs(np.asarray(achieved) - np.asarray(requested)) / np.abs(requested)


def test_coupled_placements_two_methods_checked_by_eigvals(paper):
    design, modes, system, actuators = paper
    a, _ = system.state_matrices("Q")
    b = actuators.input_matrix(system)
    poles = design.law("proportional", modes).poles(modes.frequencies)
    gains = {}
    for method in ("modal", "place"):
        placed = design_pole_placement(system, actuators, poles, modes=modes, method=method)
        again = scipy.optimize.linear_sum_assignment(
            np.abs(placed.requested[:, None] - np.linalg.eigvals(a - b @ placed.gain)[None, :])
        )
        eigenvalues = np.linalg.eigvals(a - b @ placed.gain)[again[1]]
        assert relative_errors(eigenvalues, placed.requested).max() <= 1e-12
        assert relative_errors(placed.poles, placed.requested).max() <= 1e-12
        gains[method] = np.abs(placed.gain).max()
        observer = design_coupled_observer(
            system, actuators, design.observer.sensors, design.observer.poles, method=method
        )
        achieved = np.linalg.eigvals(a - observer.L @ observer.C)
        assert_same_poles(achieved, observer.requested, atol=1e-12 * 20)
        assert relative_errors(observer.achieved, observer.requested).max() <= 1e-12
    # the modal route's eigenvectors stay near the modes: a far smaller gain
    # than YT's for the same poles (32 against 1.1e4 on the paper's case)
    assert gains["modal"] < 1e-2 * gains["place"]


def test_coupled_observer_is_the_modal_observer_in_physical_coordinates(paper):
    """``eig(A - L C_y) = eig(A_w - (P^{-1} L)(C A))``: L = P B0."""
    design, modes, system, actuators = paper
    coupled = design_coupled_observer(
        system,
        actuators,
        design.observer.sensors,
        design.observer.poles,
        modes=modes,
        method="modal",
    )
    modal = design_observer(modes, design.observer.sensors, design.observer.poles, method="modal")
    np.testing.assert_allclose(coupled.L, modes.P @ modal.B0, rtol=0, atol=1e-9)


def test_coupled_placement_with_dependent_actuators_and_a_truncated_basis(paper):
    _, modes, system, _ = paper
    poles = [complex(-0.3, s * w) for w in modes.frequencies for s in (1, -1)]
    # one actuator per coordinate and a second on theta1: dependent columns
    full = Actuators(
        [f"F_{q}" for q in system.coordinates] + ["F_extra"],
        np.hstack([np.eye(8), np.eye(8)[:, :1]]),
    )
    placed = design_pole_placement(system, full, poles, modes=modes, method="modal")
    assert relative_errors(placed.poles, placed.requested).max() <= 1e-12
    # a truncated basis cannot carry the modal route: YT places the poles
    truncated = modal_analysis(system, count=4)
    placed = design_pole_placement(system, full, poles, modes=truncated, method="modal")
    assert relative_errors(placed.poles, placed.requested).max() <= 1e-8
    with pytest.raises(ValueError, match="method must be one of 'auto', 'modal', 'place'"):
        design_pole_placement(system, full, poles, method="ackermann")
    with pytest.raises(ValueError, match="method must be one of 'auto', 'modal', 'place'"):
        design_coupled_observer(system, full, ["theta1"], poles, method="varga")


def test_no_library_warning_in_the_comparison_designs():
    """The shipped chain (n = 30, three actuators, five sensors): every
    design of the comparison, with warnings as errors."""
    from workbench.analysis.comparison import comparison_designs

    design = load_design(PAPER_DESIGN.parent / "spinning_chain.toml")
    modes = design.modes()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        designs, _ = comparison_designs(design, modes)
    placed = designs["pole_placement"]
    assert relative_errors(placed.poles, placed.requested).max() <= 1e-12
    observer = designs["pole_placement_observer"].observer
    assert relative_errors(observer.achieved, observer.requested).max() <= 1e-12
    assert (
        relative_errors(
            designs["pole_placement_observer"].poles,
            np.concatenate([placed.poles, observer.achieved]),
        ).max()
        <= 1e-8
    )


def test_yt_warning_is_silenced_and_its_poles_checked():
    """YT does not converge on this chain's coupled observer ('Convergence
    was not reached'); the warning does not reach the user."""
    from workbench.plant.structures import spinning_chain

    system = spinning_chain(masses=8)
    modes = modal_analysis(system)
    actuators = Actuators(["F_x3", "F_y5"], np.eye(16)[:, [4, 9]])
    poles = [complex(-1.0, s * 1.05 * w) for w in modes.frequencies for s in (1, -1)]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for method in ("auto", "modal", "place"):
            observer = design_coupled_observer(
                system, actuators, ["x2", "y3"], poles, modes=modes, method=method
            )
            assert relative_errors(observer.achieved, observer.requested).max() <= 1e-8


@pytest.mark.parametrize("name", ["dual_spin_1979", "shear_building", "spinning_chain"])
def test_lqr_solves_its_riccati_equation_to_rounding(name):
    """The Riccati matrix and gain satisfy the CARE and K = R^-1 B^T X to
    rounding, measured in the energy coordinates where every term has the
    size of the modal frequencies (the route solves it there: in x = [q'; q]
    control.lqr leaves residuals of 1e-10 on the paper's plant, 1e-7 on the
    building, docs/comparison.md); the poles are those of A - B K."""
    from conftest import ROOT

    from workbench.laws.gains import energy_coordinates

    design = load_design(ROOT / "designs" / f"{name}.toml")
    system = design.system()
    lqr = design_lqr(system, design.actuators)
    to_energy, from_energy = energy_coordinates(system)
    a, _ = system.state_matrices("Q")
    a, b = to_energy @ a @ from_energy, to_energy @ design.actuators.input_matrix(system)
    x = from_energy.T @ lqr.riccati @ from_energy  # X~ = L^-1 X L^-T
    q = from_energy.T @ lqr.state_weight @ from_energy
    r = lqr.control_weight
    residual = a.T @ x + x @ a - x @ b @ np.linalg.solve(r, b.T @ x) + q
    scale = max(np.abs(a.T @ x).max(), np.abs(q).max())
    assert np.abs(residual).max() <= 1e-12 * scale
    gain = lqr.gain @ from_energy  # K~ = K L^-T
    np.testing.assert_allclose(
        gain, np.linalg.solve(r, b.T @ x), rtol=0, atol=1e-12 * np.abs(gain).max()
    )
    closed = np.sort_complex(np.linalg.eigvals(a - b @ gain))
    np.testing.assert_allclose(np.sort_complex(lqr.poles), closed, rtol=1e-9)


def test_a_design_without_requested_poles_is_refused_on_the_axis():
    """LQR's check: a pole undamped to rounding (real part above -1e-9 |pole|)
    is refused as such, not as a missed placement."""
    from workbench.errors import NumericalError
    from workbench.laws.poles import check_placed

    stable = np.array([-1.0 + 2.0j, -1.0 - 2.0j, -1e-8 + 4e5j, -1e-8 - 4e5j])
    with pytest.raises(NumericalError, match=r"lqr: the closed loop has .*4e\+05j.* to rounding"):
        check_placed(None, stable, "lqr")
    assert check_placed(None, stable[:2], "lqr").size == 2


def test_coupled_designs_name_a_sparse_plant(paper):
    """A plant stored sparse gets one clear error from each coupled design
    (its dense form passes)."""
    import scipy.sparse

    _, _, system, actuators = paper
    sparse = GyroscopicSystem(
        *(scipy.sparse.csr_array(matrix) for matrix in (system.m, system.g, system.k)),
        coordinates=system.coordinates,
    )
    for design in (
        lambda plant: design_lqr(plant, actuators),
        lambda plant: design_pole_placement(plant, actuators, []),
        lambda plant: design_coupled_observer(plant, actuators, ["theta1"], []),
    ):
        with pytest.raises(ValueError, match=r"stored sparse \(n = 8\).*system.dense\(\)"):
            design(sparse)
    assert design_lqr(sparse.dense(), actuators).poles.real.max() < 0
