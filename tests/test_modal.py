"""Meirovitch's modal analysis: residuals, closed forms, degeneracy, routes."""

import control
import numpy as np
import pytest
import scipy.linalg
from conftest import (
    block_diagonal,
    congruence,
    random_gyroscopic,
    random_skew,
    random_spd,
    rotor_block,
    rotor_frequencies,
)

from workbench import GyroscopicSystem, ModalBasis, modal_analysis

RESIDUAL_TOL = 1e-10


def state_frequencies(system):
    """Reference route: eigenvalues of the 2n state matrix."""
    eigenvalues = scipy.linalg.eigvals(system.state_matrices()[0])
    return np.sort(np.abs(eigenvalues.imag))[::2]


def assert_modal_relations(modes, tol=RESIDUAL_TOL, plain=True):
    """Eq. (10) by the definitions, and A exactly block diagonal (Eq. 11).

    With ``plain=False`` the orthonormality is measured scaled by the
    rounding in evaluating ``P^T M P`` (for ill-conditioned M, where the
    evaluation alone leaves about ``eps cond(M)``).
    """
    system, p = modes.system, modes.P
    n = system.n
    scale = modes.frequencies.max()
    gram, gyro = p.T @ system.M @ p, p.T @ system.G @ p
    gram_scale = np.sqrt(np.diag(np.abs(p).T @ np.abs(system.M) @ np.abs(p)))
    assert np.max(np.abs(gram - np.eye(2 * n)) / np.outer(gram_scale, gram_scale)) <= tol
    residuals = modes.residuals()
    assert residuals.orthonormality_scaled <= tol
    np.testing.assert_allclose(gyro, -modes.A, rtol=0, atol=tol * scale)
    assert residuals.decoupling <= tol
    if plain:
        np.testing.assert_allclose(gram, np.eye(2 * n), rtol=0, atol=tol)
        assert residuals.worst <= tol
    a = modes.A
    blocks = scipy.linalg.block_diag(*[a[2 * r : 2 * r + 2, 2 * r : 2 * r + 2] for r in range(n)])
    np.testing.assert_array_equal(a, blocks)
    np.testing.assert_array_equal(np.diag(a, 1)[::2], modes.frequencies)
    assert np.all(np.diff(modes.frequencies) >= 0)


@pytest.mark.parametrize("n", [1, 2, 7, 40, 200])
@pytest.mark.parametrize("gyroscopic_scale", [0.1, 1.0, 10.0])
def test_random_systems_satisfy_eq10(n, gyroscopic_scale):
    rng = np.random.default_rng(n)
    system = GyroscopicSystem(*random_gyroscopic(rng, n, gyroscopic_scale))
    modes = modal_analysis(system)
    assert modes.route == ("gyroscopic" if n > 1 else "nongyroscopic")  # 1x1 skew g is 0
    assert_modal_relations(modes)
    reference = state_frequencies(system)
    np.testing.assert_allclose(modes.frequencies, reference, rtol=1e-9)


def test_strongly_gyroscopic_system_with_slow_and_fast_modes():
    """||g||^2 >> ||m|| ||k||: precession modes w ~ k/g cluster near 0."""
    rng = np.random.default_rng(5)
    system = GyroscopicSystem(*random_gyroscopic(rng, 60, gyroscopic_scale=300.0))
    modes = modal_analysis(system)
    assert modes.frequencies.max() / modes.frequencies.min() > 1e4
    assert_modal_relations(modes)


def stable_rotor_frequencies(inertia, momentum, stiffness):
    """`rotor_frequencies` without the cancellation of its lower root."""
    root = np.sqrt(momentum**2 + 4.0 * inertia * stiffness)
    return np.array(
        [2.0 * stiffness / (root + abs(momentum)), (root + abs(momentum)) / (2 * inertia)]
    )


def two_route_frequencies(system):
    """Independent reference for wide spectra: ``eig`` of the state matrix
    above the geometric middle of the frequencies, and below it ``1 / |mu|``
    for the eigenvalues ``mu`` of the inverse state matrix ``-G^{-1} M``,
    which ``eig`` resolves relative to the low frequencies themselves."""
    direct = state_frequencies(system)
    inverse_state = -scipy.linalg.solve(system.G, system.M)
    inverse = np.sort(1.0 / np.abs(scipy.linalg.eigvals(inverse_state).imag))[::2]
    return np.where(direct < np.sqrt(direct[0] * direct[-1]), inverse, direct)


@pytest.mark.parametrize(("ratio", "spread"), [(10.0, 1e3), (1000.0, 1e7)])
def test_strong_dense_gyroscopic_coupling_matches_two_state_routes(ratio, spread):
    """A dense skew g of ``ratio`` times ``||m||, ||k||``: precession modes
    far below the nutation modes, every one relatively accurate."""
    n = 40
    rng = np.random.default_rng(n)
    m, k = random_spd(rng, n), random_spd(rng, n)
    g = random_skew(rng, n)
    g *= ratio * max(np.linalg.norm(m, 2), np.linalg.norm(k, 2)) / np.linalg.norm(g, 2)
    system = GyroscopicSystem(m, g, k)
    modes = modal_analysis(system)
    assert modes.frequencies[-1] / modes.frequencies[0] > spread
    assert_modal_relations(modes, tol=1e-12)
    np.testing.assert_allclose(modes.frequencies, two_route_frequencies(system), rtol=1e-12)


@pytest.mark.parametrize("momentum", [1e3, 1e4])
def test_precession_frequencies_are_relatively_accurate(momentum):
    """Strongly spinning rotors (closed form), hidden by an orthogonal
    congruence: the precession frequencies ``~ kappa / h``, 1e6 to 1e8 below
    the nutation ones, to a few ulps (``eig`` of the state matrix resolves
    them only to about ``eps w_max / w``)."""
    count = 12
    inertia, stiffness = np.linspace(1.0, 1.5, count), np.linspace(1.0, 3.0, count)
    spin = momentum * np.linspace(1.0, 2.0, count)
    blocks = [rotor_block(*values) for values in zip(inertia, spin, stiffness, strict=True)]
    expected = np.sort(
        np.concatenate(
            [
                stable_rotor_frequencies(*values)
                for values in zip(inertia, spin, stiffness, strict=True)
            ]
        )
    )
    q, _ = np.linalg.qr(np.random.default_rng(4).standard_normal((2 * count, 2 * count)))
    modes = modal_analysis(GyroscopicSystem(*congruence(block_diagonal(blocks), q)))
    assert expected[-1] / expected[0] > momentum**2
    assert_modal_relations(modes, tol=1e-13)
    np.testing.assert_allclose(modes.frequencies, expected, rtol=1e-14)


def test_250_fold_repeated_frequencies():
    """250 identical rotors (n = 500): each rotor frequency 250-fold, resolved
    without an eigensolver (probe ``K^T K = w^2 I``, pivoted pairing)."""
    copies = 250
    q, _ = np.linalg.qr(np.random.default_rng(1).standard_normal((2 * copies, 2 * copies)))
    system = GyroscopicSystem(*congruence(block_diagonal([rotor_block(2.0, 1.0, 3.0)] * copies), q))
    modes = modal_analysis(system)
    expected = np.repeat(stable_rotor_frequencies(2.0, 1.0, 3.0), copies)
    np.testing.assert_allclose(modes.frequencies, expected, rtol=1e-14)
    assert_modal_relations(modes, tol=1e-13)


def test_repeated_precession_frequency_of_identical_spinning_rotors():
    """20 identical strongly spinning rotors: a 20-fold frequency 1e6 below
    a 20-fold nutation frequency (the low one from the inverse)."""
    copies = 20
    q, _ = np.linalg.qr(np.random.default_rng(2).standard_normal((2 * copies, 2 * copies)))
    blocks = [rotor_block(2.0, 1e3, 3.0)] * copies
    modes = modal_analysis(GyroscopicSystem(*congruence(block_diagonal(blocks), q)))
    expected = np.repeat(stable_rotor_frequencies(2.0, 1e3, 3.0), copies)
    np.testing.assert_allclose(modes.frequencies, expected, rtol=1e-14)
    assert_modal_relations(modes, tol=1e-13)


def test_repeated_frequencies_inside_a_random_plant():
    """Ten identical rotors coupled by a congruence with a random plant."""
    rng = np.random.default_rng(9)
    plant = random_gyroscopic(rng, 20)
    blocks = [plant] + [rotor_block(2.0, 1.0, 3.0)] * 10
    q, _ = np.linalg.qr(rng.standard_normal((40, 40)))
    modes = modal_analysis(GyroscopicSystem(*congruence(block_diagonal(blocks), q)))
    rotors = np.repeat(stable_rotor_frequencies(2.0, 1.0, 3.0), 10)
    expected = np.sort(np.concatenate([state_frequencies(GyroscopicSystem(*plant)), rotors]))
    np.testing.assert_allclose(modes.frequencies, expected, rtol=1e-13)
    assert_modal_relations(modes, tol=1e-13)


@pytest.mark.parametrize("spread", [1e2, 1e4])
def test_wide_spread_of_frequencies_matches_closed_form(spread):
    """Rotor blocks with frequencies over `spread`, hidden by a congruence."""
    n_blocks = 10
    stiffness = np.geomspace(1.0, spread**2, n_blocks)
    momentum = np.linspace(0.2, 2.0, n_blocks) * np.sqrt(stiffness)
    blocks = [rotor_block(1.0, h, kappa) for h, kappa in zip(momentum, stiffness, strict=False)]
    expected = np.sort(
        np.concatenate(
            [rotor_frequencies(1.0, h, kappa) for h, kappa in zip(momentum, stiffness, strict=True)]
        )
    )
    q, _ = np.linalg.qr(np.random.default_rng(7).standard_normal((20, 20)))
    system = GyroscopicSystem(*congruence(block_diagonal(blocks), q))
    modes = modal_analysis(system)
    # cond(M) = spread^2: the plain residual is floored near eps * spread^2
    assert_modal_relations(modes, plain=spread <= 1e2)
    assert modes.residuals().orthonormality <= 100 * np.finfo(float).eps * spread**2
    # cond(k) = spread^2: the Cholesky factor of k (any route that factors it) perturbs the
    # lowest w^2 by up to about eps * spread^2 relative. Measured against a 40-digit reference
    # of the same rounded data: 5e-14 (spread 1e2) and 2.5e-10 (1e4, AMD EPYC; below 1e-10
    # on an Intel machine), while the data differ from the closed form by 1e-14 and 2e-11.
    np.testing.assert_allclose(modes.frequencies, expected, rtol=np.finfo(float).eps * spread**2)


def test_two_degree_of_freedom_closed_form():
    """m = diag(m1, m2), k = diag(k1, k2), g = h i: a quartic in w."""
    m1, m2, k1, k2, h = 2.0, 3.0, 5.0, 7.0, 1.5
    system = GyroscopicSystem(np.diag([m1, m2]), [[0.0, h], [-h, 0.0]], np.diag([k1, k2]))
    b = m1 * k2 + m2 * k1 + h**2
    squares = (b + np.array([-1.0, 1.0]) * np.sqrt(b**2 - 4 * m1 * m2 * k1 * k2)) / (2 * m1 * m2)
    modes = modal_analysis(system)
    np.testing.assert_allclose(modes.frequencies, np.sqrt(squares), rtol=1e-14)
    assert_modal_relations(modes, tol=1e-14)


def test_nongyroscopic_chain_takes_the_n_by_n_route():
    """Fixed-fixed spring chain: w_j = 2 sqrt(kappa/mu) sin(j pi / (2 (n + 1)))."""
    n, mu, kappa = 30, 2.0, 8.0
    k = kappa * (2 * np.eye(n) - np.eye(n, k=1) - np.eye(n, k=-1))
    system = GyroscopicSystem(mu * np.eye(n), np.zeros((n, n)), k)
    modes = modal_analysis(system)
    assert modes.route == "nongyroscopic"
    j = np.arange(1, n + 1)
    expected = 2 * np.sqrt(kappa / mu) * np.sin(j * np.pi / (2 * (n + 1)))
    np.testing.assert_allclose(modes.frequencies, expected, rtol=1e-13)
    assert_modal_relations(modes, tol=1e-13)


def test_nongyroscopic_pairs_are_displacement_and_velocity_shapes(rng):
    """g = 0: y_r = [0; phi_r], z_r = [w_r phi_r; 0], k phi = w^2 m phi."""
    m, k = random_spd(rng, 6), random_spd(rng, 6)
    modes = modal_analysis(GyroscopicSystem(m, np.zeros((6, 6)), k))
    p, w = modes.P, modes.frequencies
    np.testing.assert_array_equal(p[:6, 0::2], 0.0)
    np.testing.assert_array_equal(p[6:, 1::2], 0.0)
    phi = p[6:, 0::2]
    np.testing.assert_allclose(p[:6, 1::2], phi * w, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(k @ phi, m @ phi * w**2, rtol=1e-12, atol=1e-12)


def test_repeated_frequencies_of_identical_rotors():
    """Identical substructures: each frequency four times (eight with g=0)."""
    blocks = [rotor_block(2.0, 1.0, 3.0)] * 3
    q, _ = np.linalg.qr(np.random.default_rng(11).standard_normal((6, 6)))
    system = GyroscopicSystem(*congruence(block_diagonal(blocks), q))
    modes = modal_analysis(system)
    expected = np.repeat(rotor_frequencies(2.0, 1.0, 3.0), 3)
    np.testing.assert_allclose(modes.frequencies, expected, rtol=1e-13)
    assert_modal_relations(modes, tol=1e-13)


def test_repeated_frequencies_without_gyroscopic_coupling(rng):
    """g = 0 with degenerate eigenvalues: k = m diag(1, 1, 4, 4, 4, 9)."""
    m = random_spd(rng, 6)
    lower = np.linalg.cholesky(m)
    q, _ = np.linalg.qr(rng.standard_normal((6, 6)))
    k = lower @ q @ np.diag([1.0, 1.0, 4.0, 4.0, 4.0, 9.0]) @ q.T @ lower.T
    modes = modal_analysis(GyroscopicSystem(m, np.zeros((6, 6)), k))
    np.testing.assert_allclose(modes.frequencies, [1, 1, 2, 2, 2, 3], rtol=1e-13)
    assert_modal_relations(modes, tol=1e-13)


def test_nearly_repeated_frequencies_are_resolved():
    """Two rotors whose frequencies differ by 1e-9 relative."""
    blocks = [rotor_block(1.0, 0.5, 4.0), rotor_block(1.0, 0.5, 4.0 * (1 + 2e-9))]
    q, _ = np.linalg.qr(np.random.default_rng(2).standard_normal((4, 4)))
    system = GyroscopicSystem(*congruence(block_diagonal(blocks), q))
    modes = modal_analysis(system)
    expected = np.sort(
        np.concatenate(
            [rotor_frequencies(1.0, 0.5, 4.0), rotor_frequencies(1.0, 0.5, 4.0 * (1 + 2e-9))]
        )
    )
    np.testing.assert_allclose(modes.frequencies, expected, rtol=1e-14)
    assert_modal_relations(modes, tol=1e-13)


def test_frequencies_are_invariant_under_congruence(rng):
    """q = T q' changes P but not the frequencies."""
    matrices = random_gyroscopic(rng, 12)
    transform = np.eye(12) + 0.3 * rng.standard_normal((12, 12))
    first = modal_analysis(GyroscopicSystem(*matrices)).frequencies
    second = modal_analysis(GyroscopicSystem(*congruence(matrices, transform))).frequencies
    np.testing.assert_allclose(second, first, rtol=1e-11)


def test_phase_convention_is_deterministic_and_documented(rng):
    system = GyroscopicSystem(*random_gyroscopic(rng, 10))
    first, second = modal_analysis(system), modal_analysis(system)
    np.testing.assert_allclose(first.P, second.P, rtol=0, atol=1e-13)
    n, p = system.n, first.P
    scale = np.sqrt(np.diag(system.k))[:, None]
    y_q, z_q = p[n:, 0::2], p[n:, 1::2]
    # y_r carries the largest potential energy among the rotations of the pair
    energy = lambda v: np.einsum("ij,ij->j", v, system.k @ v)  # noqa: E731
    for angle in np.linspace(0.1, np.pi, 7):
        rotated = np.cos(angle) * y_q + np.sin(angle) * z_q
        assert np.all(energy(rotated) <= energy(y_q) * (1 + 1e-12))
    # and its largest stiffness-scaled displacement is positive
    scaled = y_q * scale
    assert np.all(scaled[np.argmax(np.abs(scaled), axis=0), np.arange(n)] > 0)


def test_circular_modes_make_the_largest_displacement_real():
    """An isotropic rotor: potential energy independent of the rotation."""
    modes = modal_analysis(GyroscopicSystem(*rotor_block(1.0, 1.0, 2.0)))
    p = modes.P
    for r in range(2):
        amplitude = p[2:, 2 * r] + 1j * p[2:, 2 * r + 1]
        largest = np.argmax(np.abs(amplitude))
        assert abs(amplitude[largest].imag) < 1e-14 and amplitude[largest].real > 0
    assert_modal_relations(modes, tol=1e-14)


def test_to_modal_and_to_physical_are_inverse(rng):
    system = GyroscopicSystem(*random_gyroscopic(rng, 8))
    modes = modal_analysis(system)
    x = rng.standard_normal((16, 5))
    original = x.copy()
    w = modes.to_modal(x)
    np.testing.assert_array_equal(x, original)
    np.testing.assert_allclose(modes.to_physical(w), x, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(modes.to_modal(x[:, 0]), w[:, 0], rtol=1e-13, atol=1e-14)
    with pytest.raises(ValueError, match=r"x has shape \(15,\); expected \(16,\) or \(16, N\)"):
        modes.to_modal(np.zeros(15))


def test_modal_statespace_equals_coupled_plant(rng):
    """Same transfer from Q to x: the modal plant is a similarity transform."""
    system = GyroscopicSystem(*random_gyroscopic(rng, 5), coordinates=list("abcde"))
    modes = modal_analysis(system)
    coupled, modal = system.to_statespace(), modes.to_statespace()
    assert modal.state_labels[:4] == ["xi1", "eta1", "xi2", "eta2"]
    assert modal.input_labels == coupled.input_labels
    assert modal.output_labels == coupled.output_labels
    for s in (0.3j, 1.0 + 2.0j, 5.0j):
        np.testing.assert_allclose(modal(s), coupled(s), rtol=1e-9, atol=1e-12)
    # python-control simulation of both, from the same initial state
    x0 = rng.standard_normal(10)
    timepts = np.linspace(0, 4, 41)
    coupled_response = control.initial_response(coupled, timepts, x0)
    modal_response = control.initial_response(modal, timepts, modes.to_modal(x0))
    np.testing.assert_allclose(
        modal_response.outputs, coupled_response.outputs, rtol=1e-7, atol=1e-9
    )


def test_modal_free_response_is_a_rotation_of_each_pair(rng):
    """Eq. (12) with X = 0: each (xi_r, eta_r) rotates at w_r (closed form)."""
    system = GyroscopicSystem(*random_gyroscopic(rng, 4))
    modes = modal_analysis(system)
    plant = modes.to_statespace(outputs="w")
    w0 = rng.standard_normal(8)
    timepts = np.linspace(0, 3, 31)
    response = control.initial_response(plant, timepts, w0)
    wt = np.outer(modes.frequencies, timepts)
    xi0, eta0 = w0[0::2, None], w0[1::2, None]
    np.testing.assert_allclose(
        response.states[0::2], xi0 * np.cos(wt) + eta0 * np.sin(wt), rtol=1e-7, atol=1e-9
    )
    np.testing.assert_allclose(
        response.states[1::2], -xi0 * np.sin(wt) + eta0 * np.cos(wt), rtol=1e-7, atol=1e-9
    )


def test_generalized_input_and_modal_outputs(rng):
    system = GyroscopicSystem(*random_gyroscopic(rng, 3))
    modes = modal_analysis(system)
    plant = modes.to_statespace(inputs="U", outputs="w")
    np.testing.assert_array_equal(plant.B, modes.P.T)
    np.testing.assert_array_equal(plant.C, np.eye(6))
    assert plant.input_labels[0] == "U_q1_dot" and plant.output_labels[1] == "eta1"
    with pytest.raises(ValueError, match="outputs must be 'x' or 'w'"):
        modes.to_statespace(outputs="y")


def test_bad_arguments_are_rejected(rng):
    with pytest.raises(TypeError, match="system must be a GyroscopicSystem; got ndarray"):
        modal_analysis(np.eye(2))
    system = GyroscopicSystem(*random_gyroscopic(rng, 2))
    with pytest.raises(
        ValueError, match="phase must be one of 'realizable', 'largest'; got 'random'"
    ):
        modal_analysis(system, phase="random")


def test_repr_table_and_html(rng):
    system = GyroscopicSystem(*random_gyroscopic(rng, 3), coordinates=("u", "v", "w"))
    modes = modal_analysis(system)
    assert isinstance(modes, ModalBasis)
    assert repr(modes).startswith("ModalBasis(n=3, route='gyroscopic', phase='realizable'")
    table = modes.to_pandas()
    assert list(table.index) == [1, 2, 3]
    np.testing.assert_array_equal(table["frequency [rad/s]"], modes.frequencies)
    np.testing.assert_allclose(modes.energy_shares().sum(axis=0), 1.0, rtol=1e-14)
    assert set(table["dominant coordinate"]) <= {"u", "v", "w"}
    html = modes._repr_html_()
    assert html.startswith("<table") and "frequency [rad/s]" in html
    assert not modes.P.flags.writeable and not modes.frequencies.flags.writeable


def test_rotated_basis_keeps_eq10_and_turns_each_pair(rng):
    system = GyroscopicSystem(*random_gyroscopic(rng, 5))
    modes = modal_analysis(system)
    quarter = modes.rotated(np.pi / 2)
    assert quarter.phase == "rotated"
    assert_modal_relations(quarter)
    np.testing.assert_allclose(quarter.P[:, 0::2], modes.P[:, 1::2], atol=1e-15)  # y' = z
    np.testing.assert_allclose(quarter.P[:, 1::2], -modes.P[:, 0::2], atol=1e-15)  # z' = -y
    np.testing.assert_array_equal(modes.rotated(0.0).P, modes.P)
    with pytest.raises(ValueError, match="angles contains non-finite"):
        modes.rotated(np.nan)
    with pytest.raises(ValueError, match=r"angles has shape \(3,\); expected a scalar or \(5,\)"):
        modes.rotated([0.1, 0.2, 0.3])


@pytest.mark.parametrize("order", ["F", "C"])
def test_pair_rotation_in_both_layouts(rng, order):
    """``drot`` on F-ordered columns and the blocked products on C-ordered
    ones both give ``c' = sign exp(-i angle) c`` for each pair."""
    from workbench.plant.modal import _rotate_pairs

    p = np.asarray(rng.standard_normal((6, 8)), order=order)
    angles, signs = rng.uniform(-np.pi, np.pi, 4), np.array([1.0, -1.0, -1.0, 1.0])
    complex_modes = p[:, 0::2] + 1j * p[:, 1::2]
    expected = signs * np.exp(-1j * angles) * complex_modes
    rotated = _rotate_pairs(p, angles, signs, chunk=3)
    assert rotated is p
    np.testing.assert_allclose(p[:, 0::2] + 1j * p[:, 1::2], expected, rtol=0, atol=1e-15)
    frozen = np.asarray(rng.standard_normal((6, 8)), order=order)
    frozen.flags.writeable = False  # refused by either path, as numpy refuses any write
    with pytest.raises(ValueError, match="read-only"):
        _rotate_pairs(frozen, angles, signs)
