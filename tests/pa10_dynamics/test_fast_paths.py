"""The per-cycle fast paths give the numbers of the plain formulas: inertia_solve, the friction
table on floats, the lazily built free-flyer form, the fast input checks (and their errors)."""
import numpy as np
import pinocchio as pin
import pytest

from pa10_dynamics import BaseMotion, DynamicsError, PA10Model

pytestmark = pytest.mark.parallel

Q = np.array([0.3, -0.5, 1.1, 0.4, -0.8, 0.2])
RHS = np.array([12.0, -30.0, 8.0, 1.5, -0.7, 0.3])


@pytest.fixture(scope="module")
def model():
    return PA10Model()


def test_inertia_solve_is_the_dense_solve_with_the_added_diagonal(model):
    added = np.array([0.5, 2.0, 0.1, 0.01, 0.02, 0.03])
    dense = model.mass_matrix(Q) + np.diag(added)
    np.testing.assert_allclose(model.inertia_solve(Q, RHS, added), np.linalg.solve(dense, RHS), rtol=1e-12)
    np.testing.assert_allclose(model.inertia_solve(Q, RHS), np.linalg.solve(model.mass_matrix(Q), RHS), rtol=1e-12)
    # the added inertia of one call does not stay behind for the next (nor in the model's own aba)
    np.testing.assert_allclose(model.inertia_solve(Q, RHS, np.zeros(6)),
                               np.linalg.solve(model.mass_matrix(Q), RHS), rtol=1e-12)
    np.testing.assert_allclose(model.forward_dynamics(Q, np.zeros(6), RHS + model.gravity(Q)),
                               np.linalg.solve(model.mass_matrix(Q), RHS), rtol=1e-9)


@pytest.mark.parametrize("terms", [dict(unity_inertia=True), dict(link_inertia=False)])
def test_inertia_solve_follows_the_model_terms(model, terms):
    switched = model.with_terms(**terms)
    added = np.full(6, 0.25)
    dense = switched.mass_matrix(Q) + np.diag(added)
    np.testing.assert_allclose(switched.inertia_solve(Q, RHS, added), np.linalg.solve(dense, RHS), rtol=1e-12)


@pytest.mark.parametrize("call, name", [
    (lambda m: m.inertia_solve(Q, RHS, -np.ones(6)), "added_inertia"),
    (lambda m: m.inertia_solve(Q, RHS, [0, 0, np.nan, 0, 0, 0]), "added_inertia"),
    (lambda m: m.inertia_solve(Q, np.array([0, 0, np.inf, 0, 0, 0.0])), "rhs"),
    (lambda m: m.inertia_solve(np.array([0, np.nan, 0, 0, 0, 0.0]), RHS), "q"),
    (lambda m: m.inertia_solve(Q, np.zeros(5)), "rhs"),
    (lambda m: m.friction(np.array([0.1, np.nan, 0, 0, 0, 0.0])), "qd"),
    (lambda m: m.with_terms(friction=False).friction(np.array([0.1, np.nan, 0, 0, 0, 0.0])), "qd"),
    (lambda m: m.gravity_matrix(np.array([0.1, np.inf, 0, 0, 0, 0.0])), "q"),
])
def test_fast_paths_still_name_bad_input(model, call, name):
    with pytest.raises(DynamicsError, match=name):
        call(model)


def test_friction_table_on_floats_is_the_table(model):
    table = model.friction_table
    for qd in (np.array([0.3, -0.2, 0.0, 1e-3, -5.0, 20.0]), np.array([-1e-4, 2.0, -0.7, 0.05, 0.0, -3.0])):
        np.testing.assert_array_equal(np.array(table.evaluate(qd.tolist())), table(qd))
        np.testing.assert_array_equal(model.friction(qd), table(qd))


def test_free_flyer_form_is_built_on_first_use_with_the_documented_formulas():
    base = BaseMotion.from_cuesim((0.1, -0.05, 0.02, 0.2, -0.1, 0.3), (0.3, 0.1, -0.2, 0.5, -0.4, 0.2),
                                  (1.0, -2.0, 0.5, 3.0, 1.0, -2.0), offset_x=0.25)
    r = base.rotation_base_in_world
    v, w = base.linear_velocity_base_in_world, base.angular_velocity_base_in_world
    v_local, w_local = r.T @ v, r.T @ w
    np.testing.assert_allclose(base.ff_configuration,
                               np.concatenate((base.position_base_in_world, pin.Quaternion(r).coeffs())), rtol=1e-15)
    np.testing.assert_allclose(base.ff_velocity, np.concatenate((v_local, w_local)), rtol=1e-15)
    np.testing.assert_allclose(base.ff_acceleration, np.concatenate((
        r.T @ base.linear_acceleration_base_in_world - np.cross(w_local, v_local),
        r.T @ base.angular_acceleration_base_in_world)), rtol=1e-14, atol=1e-15)
    assert base.ff_velocity is base.ff_velocity and base.ff_configuration is base.ff_configuration  # computed once


def test_is_fixed_only_for_the_level_base_at_rest():
    assert BaseMotion.fixed().is_fixed
    assert BaseMotion.fixed().extrapolate(0.5).is_fixed
    assert not BaseMotion.from_roll_pitch(0.0, 0.0, pitch_rate=1e-9).is_fixed
    assert not BaseMotion.from_roll_pitch(1e-6, 0.0).is_fixed
    still_offset = BaseMotion(np.eye(3), np.array([0.0, 0.0, 1e-3]), np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3))
    assert not still_offset.is_fixed


def test_extrapolate_is_the_constant_acceleration_formula_and_checks_dt():
    base = BaseMotion.from_roll_pitch(0.1, -0.2, 0.4, 0.3, -1.5, 2.0)
    dt = 0.001
    later = base.extrapolate(dt)
    p, v, a = base.position_base_in_world, base.linear_velocity_base_in_world, base.linear_acceleration_base_in_world
    w, dw = base.angular_velocity_base_in_world, base.angular_acceleration_base_in_world
    np.testing.assert_array_equal(later.position_base_in_world, p + v * dt + 0.5 * a * dt * dt)
    np.testing.assert_array_equal(later.linear_velocity_base_in_world, v + a * dt)
    np.testing.assert_array_equal(later.angular_velocity_base_in_world, w + dw * dt)
    np.testing.assert_array_equal(later.rotation_base_in_world,
                                  pin.exp3(w * dt + 0.5 * dw * dt * dt) @ base.rotation_base_in_world)
    with pytest.raises(DynamicsError, match="dt"):
        base.extrapolate(float("nan"))
    with pytest.raises(DynamicsError, match="dt"):
        base.extrapolate("0.1")


def test_rotation_check_refuses_a_reflection_and_a_skewed_matrix():
    zero = np.zeros(3)
    with pytest.raises(DynamicsError, match="not a rotation"):
        BaseMotion(np.diag([1.0, 1.0, -1.0]), zero, zero, zero, zero, zero)
    skewed = np.eye(3)
    skewed[0, 1] = 1e-3
    with pytest.raises(DynamicsError, match="not a rotation"):
        BaseMotion.from_platform(skewed, zero, zero, zero, zero, zero)
    with pytest.raises(DynamicsError, match="finite"):
        BaseMotion.from_platform(np.full((3, 3), np.nan), zero, zero, zero, zero, zero)


@pytest.mark.parametrize("terms", [dict(), dict(coriolis=False), dict(motor_inertia=False)])
def test_rigid_body_terms_are_the_bias_and_the_mass_matrix(model, terms):
    switched = model.with_terms(**terms)
    qd = np.array([0.4, -0.2, 0.3, 0.9, -0.5, 0.7])
    base = BaseMotion.from_roll_pitch(0.1, -0.2, 0.4, 0.3, -1.5, 2.0)
    for b in (None, base):
        bias, inertia = switched.rigid_body_terms(Q, qd, b)
        np.testing.assert_allclose(bias, switched.inverse_dynamics(Q, qd, np.zeros(6), b), rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(inertia, switched.mass_matrix(Q), rtol=1e-12, atol=1e-14)
        np.testing.assert_array_equal(inertia, inertia.T)
    bias[:] = 0.0  # fresh arrays: writing them changes nothing the model holds
    np.testing.assert_allclose(switched.rigid_body_terms(Q, qd, base)[0],
                               switched.inverse_dynamics(Q, qd, np.zeros(6), base), rtol=1e-12)
