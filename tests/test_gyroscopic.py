"""GyroscopicSystem: validation at the boundary, Eq. (3), the StateSpace."""

import control
import numpy as np
import pytest
import scipy.linalg
import scipy.sparse
from conftest import random_gyroscopic

from workbench import (
    ArgumentTypeError,
    DimensionError,
    GyroscopicSystem,
    NonFiniteError,
    NotPositiveDefiniteError,
    NotSymmetricError,
    SingularStiffnessError,
    WorkbenchError,
)


@pytest.fixture
def matrices(rng):
    return random_gyroscopic(rng, 5)


def test_stores_copies_read_only_and_leaves_inputs_alone(matrices):
    m, g, k = matrices
    originals = [a.copy() for a in matrices]
    system = GyroscopicSystem(m, g, k)
    for original, given in zip(originals, matrices, strict=False):
        np.testing.assert_array_equal(given, original)
    for stored in (system.m, system.g, system.k, system.M, system.G, system.M_factor):
        assert not stored.flags.writeable
        with pytest.raises(ValueError):
            stored[0, 0] = 1.0
    m[0, 0] += 1.0
    assert system.m[0, 0] == pytest.approx(originals[0][0, 0])


def test_eq3_block_matrices(matrices):
    m, g, k = matrices
    system = GyroscopicSystem(m, g, k)
    zero = np.zeros_like(m)
    np.testing.assert_allclose(system.M, np.block([[m, zero], [zero, k]]), rtol=0, atol=1e-15)
    np.testing.assert_allclose(system.G, np.block([[g, k], [-k, zero]]), rtol=0, atol=1e-15)
    assert system.n == 5
    assert system.coordinates == ("q1", "q2", "q3", "q4", "q5")
    factor = system.M_factor  # M = L L^T, L lower triangular with a positive diagonal
    np.testing.assert_array_equal(factor, np.tril(factor))
    assert np.all(np.diag(factor) > 0)
    np.testing.assert_allclose(factor @ factor.T, system.M, rtol=0, atol=1e-14)


def test_a_sparse_system_names_where_its_dense_factor_is(matrices):
    import scipy.sparse

    system = GyroscopicSystem(*(scipy.sparse.csr_array(a) for a in matrices))
    with pytest.raises(ArgumentTypeError, match=r"stored sparse: use system.dense\(\).M_factor"):
        _ = system.M_factor
    np.testing.assert_allclose(system.dense().M_factor, GyroscopicSystem(*matrices).M_factor)


def test_near_symmetric_input_is_symmetrized(matrices):
    m, g, k = matrices
    noise = 1e-12 * np.triu(np.ones_like(m), 1)
    system = GyroscopicSystem(m + noise, g + noise, k + noise)
    np.testing.assert_array_equal(system.m, system.m.T)
    np.testing.assert_array_equal(system.k, system.k.T)
    np.testing.assert_array_equal(system.g, -system.g.T)
    np.testing.assert_allclose(system.m, m, atol=1e-12)


@pytest.mark.parametrize(
    "change, error, message",
    [
        (
            lambda m, g, k: (m[:, :4], g, k),
            DimensionError,
            r"m has shape \(5, 4\); expected a square",
        ),
        (
            lambda m, g, k: (m, g[:4, :4], k),
            DimensionError,
            r"g has shape \(4, 4\); expected \(5, 5\) to match m",
        ),
        (lambda m, g, k: (m, g, k[0]), DimensionError, r"k has 1 dimension"),
        (
            lambda m, g, k: (np.where(np.eye(5) > 0, np.nan, m), g, k),
            NonFiniteError,
            r"m contains non-finite entries \(nan at \[0, 0\]\)",
        ),
        (
            lambda m, g, k: (m, g, k + np.diag([np.inf, 0, 0, 0, 0])),
            NonFiniteError,
            r"k contains non-finite",
        ),
        (
            lambda m, g, k: (m + np.triu(m, 1), g, k),
            NotSymmetricError,
            r"m is not symmetric \(relative defect",
        ),
        (lambda m, g, k: (m, g + np.eye(5), k), NotSymmetricError, r"g is not skew-symmetric"),
        (
            lambda m, g, k: (-m, g, k),
            NotPositiveDefiniteError,
            r"m is not positive definite \(smallest eigenvalue -",
        ),
        (
            lambda m, g, k: (m, g, k - 2 * np.abs(np.linalg.eigvalsh(k)).max() * np.eye(5)),
            NotPositiveDefiniteError,
            r"k is not positive definite \(smallest eigenvalue -.*needs k positive definite",
        ),
    ],
)
def test_bad_matrices_are_rejected_with_named_messages(matrices, change, error, message):
    with pytest.raises(error, match=message):
        GyroscopicSystem(*change(*[a.copy() for a in matrices]))


def test_errors_are_value_errors_and_workbench_errors(matrices):
    m, g, k = matrices
    with pytest.raises(ValueError):
        GyroscopicSystem(m[:2], g, k)
    with pytest.raises(WorkbenchError):
        GyroscopicSystem(m[:2], g, k)


def test_non_numeric_and_complex_input_are_type_errors(matrices):
    m, g, k = matrices
    with pytest.raises(TypeError, match="m must be an array of real numbers"):
        GyroscopicSystem("mass", g, k)
    with pytest.raises(TypeError, match="g must be real"):
        GyroscopicSystem(m, g + 0j, k)


def test_singular_stiffness_is_a_plant_with_rigid_body_modes(matrices):
    m, g, _ = matrices
    free_free = np.array([[1.0, -1.0], [-1.0, 1.0]])
    for k in (np.diag([2.0, 1.0, 1.0, 3.0, 0.0]), scipy.linalg.block_diag(np.eye(3), free_free)):
        system = GyroscopicSystem(m, g, k)
        assert not system.is_conservative
        assert system.rigid_body_directions == 1
        assert "rigid-body modes" in repr(system)
        with pytest.raises(TypeError, match="conservative plant.*rigid-body modes"):
            system.M  # noqa: B018 - Eq. (3)'s M needs k positive definite
    # singular to working precision, not rigid: k r = 2e-30 r is not zero componentwise
    with pytest.raises(SingularStiffnessError, match="k is singular.*not rigid-body modes"):
        GyroscopicSystem(m, g, np.diag([2.0, 1.0, 1.0, 3.0, 2e-30]))
    # a sparse plant still needs k positive definite
    with pytest.raises(SingularStiffnessError, match="k is singular.*rigid-body"):
        GyroscopicSystem(
            scipy.sparse.csr_array(m), g, scipy.sparse.diags([2.0, 1.0, 1.0, 3.0, 0.0])
        )


def test_indefinite_stiffness_and_damping_are_refused(matrices):
    m, g, _ = matrices
    with pytest.raises(NotPositiveDefiniteError, match="k is not positive definite"):
        GyroscopicSystem(m, g, np.diag([2.0, 1.0, 1.0, 3.0, -1.0]))
    with pytest.raises(NotPositiveDefiniteError, match="c .damping. must be positive semidefinite"):
        GyroscopicSystem(m, g, np.eye(5), c=np.diag([1.0, 1.0, 1.0, 1.0, -0.5]))
    with pytest.raises(NotSymmetricError, match="h"):
        GyroscopicSystem(m, g, np.eye(5), h=np.eye(5))


def test_coordinates_are_checked(matrices):
    m, g, k = matrices
    names = ("a", "b", "c", "d", "e")
    assert GyroscopicSystem(m, g, k, coordinates=names).coordinates == names
    with pytest.raises(DimensionError, match="coordinates has 2 names; expected 5"):
        GyroscopicSystem(m, g, k, coordinates=("a", "b"))
    with pytest.raises(ValueError, match="repeated: a"):
        GyroscopicSystem(m, g, k, coordinates=("a", "a", "c", "d", "e"))
    with pytest.raises(ValueError, match="identifiers"):
        GyroscopicSystem(m, g, k, coordinates=("a", "b c", "c", "d", "e"))
    with pytest.raises(TypeError, match="sequence of 5 names"):
        GyroscopicSystem(m, g, k, coordinates="abcde")
    # names the loops give other signals: modal coordinates, velocities, estimates
    for clash in (("eta2",), ("xi10",), ("xi1_hat",), ("a_dot", "a"), ("a_hat", "a")):
        names = (*clash, *"vwxyz")[:5]
        with pytest.raises(ValueError, match=f"coordinates must differ.*got {clash[0]}$"):
            GyroscopicSystem(m, g, k, coordinates=names)
    # a name that only looks derived is fine
    GyroscopicSystem(m, g, k, coordinates=("eta", "xi_1", "b_dot", "theta1", "e"))


def test_statespace_reproduces_eq1(matrices):
    """x' = A x + B Q with x = [q'; q] solves m q'' + g q' + k q = Q."""
    m, g, k = matrices
    system = GyroscopicSystem(m, g, k)
    plant = system.to_statespace()
    rng = np.random.default_rng(1)
    x, force = rng.standard_normal(10), rng.standard_normal(5)
    derivative = plant.A @ x + plant.B @ force
    q_ddot, q_dot, q = derivative[:5], x[:5], x[5:]
    np.testing.assert_allclose(m @ q_ddot + g @ q_dot + k @ q, force, atol=1e-12)
    np.testing.assert_allclose(derivative[5:], q_dot, atol=0)
    # Eq. (2): M x' + G x = X
    np.testing.assert_allclose(
        system.M @ derivative + system.G @ x, np.concatenate([force, np.zeros(5)]), atol=1e-12
    )


def test_statespace_signals_are_named(matrices):
    system = GyroscopicSystem(*matrices, coordinates=("a", "b", "c", "d", "e"))
    plant = system.to_statespace()
    assert isinstance(plant, control.StateSpace)
    assert plant.input_labels == ["Q_a", "Q_b", "Q_c", "Q_d", "Q_e"]
    assert plant.state_labels[:2] == ["a_dot", "b_dot"] and plant.state_labels[5] == "a"
    assert plant.output_labels == plant.state_labels
    sub = plant["a_dot", "Q_b"]
    assert sub.ninputs == 1 and sub.noutputs == 1


def test_generalized_input_u_of_eq14(matrices):
    """With inputs='U', x' = M^{-1} (U - G x), Eq. (14)."""
    system = GyroscopicSystem(*matrices)
    plant = system.to_statespace(inputs="U")
    assert plant.ninputs == 10 and plant.input_labels[0] == "U_q1_dot"
    rng = np.random.default_rng(2)
    x, u = rng.standard_normal(10), rng.standard_normal(10)
    expected = np.linalg.solve(system.M, u - system.G @ x)
    np.testing.assert_allclose(plant.A @ x + plant.B @ u, expected, rtol=1e-10, atol=1e-12)
    with pytest.raises(ValueError, match="inputs must be 'Q' or 'U'; got 'X'"):
        system.to_statespace(inputs="X")


def test_free_response_matches_matrix_exponential(matrices):
    """python-control's simulation of the plant against expm (two routes)."""
    system = GyroscopicSystem(*matrices)
    plant = system.to_statespace()
    x0 = np.random.default_rng(3).standard_normal(10)
    timepts = np.linspace(0.0, 3.0, 31)
    response = control.initial_response(plant, timepts, x0)
    exact = np.column_stack([scipy.linalg.expm(plant.A * t) @ x0 for t in timepts])
    np.testing.assert_allclose(response.outputs, exact, rtol=1e-8, atol=1e-8 * np.abs(x0).max())
