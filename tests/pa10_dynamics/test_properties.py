"""Structural properties of the model: SPD inertia, skew-symmetry, inverse/forward consistency, energy."""
import numpy as np
import pytest

from pa10_dynamics import BaseMotion, PA10Model

pytestmark = pytest.mark.parallel

rng = np.random.default_rng(3)


@pytest.fixture(scope="module")
def model():
    return PA10Model()


def test_mass_matrix_is_symmetric_positive_definite(model):
    for q in rng.uniform(-np.pi, np.pi, (50, 6)):
        mass = model.mass_matrix(q)
        np.testing.assert_array_equal(mass, mass.T)
        assert np.linalg.eigvalsh(mass).min() > 0.05  # motor inertias alone give >= 0.06


def test_mass_matrix_includes_the_motor_inertias_on_the_diagonal(model):
    q = rng.uniform(-1, 1, 6)
    difference = model.mass_matrix(q) - model.with_terms(motor_inertia=False).mass_matrix(q)
    np.testing.assert_allclose(difference, np.diag(model.params.motor_inertia), atol=1e-12)
    np.testing.assert_allclose(model.with_terms(link_inertia=False).mass_matrix(q), np.diag(model.params.motor_inertia))
    np.testing.assert_array_equal(model.with_terms(unity_inertia=True).mass_matrix(q), np.eye(6))


def test_mass_matrix_derivative_minus_twice_coriolis_is_skew_symmetric(model):
    h = 1e-6
    for _ in range(10):
        q, qd = rng.uniform(-np.pi, np.pi, 6), rng.uniform(-2, 2, 6)
        mass_dot = (model.mass_matrix(q + h * qd) - model.mass_matrix(q - h * qd)) / (2 * h)
        c = model.coriolis_matrix(q, qd)
        np.testing.assert_allclose(c @ qd, model.coriolis(q, qd), atol=1e-10)
        n = mass_dot - 2.0 * c
        np.testing.assert_allclose(n, -n.T, atol=1e-6)


@pytest.mark.parametrize("base", [None, BaseMotion.from_roll_pitch(0.2, -0.1, 0.5, -0.3, 1.0, 2.0),
                                  BaseMotion.from_cuesim((0.05, 0.02, -0.03, 0.1, 0.2, -0.1), (0.1, 0, 0.2, 0.3, 0, 0.1), (1, -1, 0.5, 0, 2, 0))])
def test_forward_dynamics_inverts_inverse_dynamics(model, base):
    frictionless = model.with_terms(friction=False)
    for _ in range(10):
        q, qd, qdd = rng.uniform(-np.pi, np.pi, 6), rng.uniform(-2, 2, 6), rng.uniform(-5, 5, 6)
        u = frictionless.inverse_dynamics(q, qd, qdd, base)
        np.testing.assert_allclose(frictionless.forward_dynamics(q, qd, u, base), qdd, atol=1e-9)


def test_forward_dynamics_subtracts_friction(model):
    q, qd, qdd = rng.uniform(-1, 1, 6), rng.uniform(-1, 1, 6), rng.uniform(-1, 1, 6)
    u = model.inverse_dynamics(q, qd, qdd) + model.friction(qd)
    np.testing.assert_allclose(model.forward_dynamics(q, qd, u), qdd, atol=1e-9)


@pytest.mark.parametrize("changes", [dict(unity_inertia=True), dict(link_inertia=False), dict(motor_inertia=False),
                                     dict(coriolis=False, gravity=False)])
def test_ablated_models_are_self_consistent(model, changes):
    reduced = model.with_terms(friction=False, **changes)
    base = BaseMotion.from_roll_pitch(0.1, 0.2, 0.3, 0.1, 0.5, 0.5)
    q, qd, qdd = rng.uniform(-1, 1, 6), rng.uniform(-1, 1, 6), rng.uniform(-1, 1, 6)
    u = reduced.inverse_dynamics(q, qd, qdd, base)
    np.testing.assert_allclose(reduced.forward_dynamics(q, qd, u, base), qdd, atol=1e-9)


def test_energy_is_conserved_along_a_free_motion(model):
    """Friction and gravity off, zero torque: kinetic energy 0.5 qd^T (Q + Q_M) qd stays constant.

    RK4 at 1 ms over 2 s; the bound (relative drift < 1e-6) is what RK4 at that step achieves.
    """
    free = model.with_terms(friction=False, gravity=False)
    x = np.concatenate([np.array([0.1, 0.4, -0.6, 0.3, 0.8, -0.2]), np.array([1.0, -0.8, 1.2, 2.0, -1.5, 3.0])])
    zero = np.zeros(6)

    def f(state):
        return np.concatenate([state[6:], free.forward_dynamics(state[:6], state[6:], zero)])

    def energy(state):
        return 0.5 * state[6:] @ free.mass_matrix(state[:6]) @ state[6:]

    e0, dt = energy(x), 1e-3
    for _ in range(2000):
        k1 = f(x)
        k2 = f(x + 0.5 * dt * k1)
        k3 = f(x + 0.5 * dt * k2)
        k4 = f(x + dt * k3)
        x = x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    assert abs(energy(x) - e0) / e0 < 1e-6
    assert np.abs(x[6:] - np.array([1.0, -0.8, 1.2, 2.0, -1.5, 3.0])).max() > 0.01  # it really moved
