"""The Pinocchio model against an independent Lagrange-Euler trace formulation (eqs. 3.10, 3.13, 7.23)."""
import numpy as np
import pytest
from trace_model import TraceModel, platform_transform

from pa10_dynamics import BaseMotion, PA10Model

pytestmark = pytest.mark.parallel

TOL = 1e-8
rng = np.random.default_rng(7)
STATES = [(rng.uniform(-np.pi, np.pi, 6), rng.uniform(-2, 2, 6), rng.uniform(-3, 3, 6)) for _ in range(6)]


@pytest.fixture(scope="module")
def models():
    model = PA10Model()
    return model, TraceModel(model.params)


@pytest.mark.parametrize("q, qd, qdd", STATES)
def test_fixed_base_terms_match_the_trace_formulation(models, q, qd, qdd):
    model, trace = models
    ref = trace.torques(q, qd, qdd)
    np.testing.assert_allclose(model.mass_matrix(q), ref["mass"], atol=TOL)
    np.testing.assert_allclose(model.coriolis(q, qd), ref["coriolis"], atol=TOL)
    np.testing.assert_allclose(model.gravity(q), ref["gravity"], atol=TOL)
    np.testing.assert_allclose(model.inverse_dynamics(q, qd, qdd), ref["total"], atol=TOL)


def _motions():
    r = np.random.default_rng(11)
    for _ in range(4):
        roll_pitch = np.zeros(6)
        roll_pitch[3:5] = 1.0
        yield "roll-pitch", r.uniform(-0.4, 0.4, 6) * roll_pitch, r.uniform(-1, 1, 6) * roll_pitch, r.uniform(-3, 3, 6) * roll_pitch, r.uniform(0.1, 0.6)
        yield "6-dof", r.uniform(-0.4, 0.4, 6), r.uniform(-1, 1, 6), r.uniform(-3, 3, 6), r.uniform(-0.6, 0.6)


@pytest.mark.parametrize("kind, pose, rate, acc, offset_x", list(_motions()))
def test_moving_base_terms_match_eq_7_23(models, kind, pose, rate, acc, offset_x):
    model, trace = models
    q, qd, qdd = STATES[len(pose) % len(STATES)]
    base = BaseMotion.from_cuesim(pose, rate, acc, offset_x=offset_x)
    a_p, da_p, dda_p = platform_transform(pose, rate, acc, offset_x)
    np.testing.assert_allclose(base.homogeneous(), a_p, atol=1e-12)
    ref = trace.torques(q, qd, qdd, a_p, da_p, dda_p)
    terms = model.platform_terms(q, qd, base)
    np.testing.assert_allclose(terms.pf, ref["pf"], atol=TOL)
    np.testing.assert_allclose(terms.pv, ref["pv"], atol=TOL)
    np.testing.assert_allclose(terms.gp, ref["gravity"], atol=TOL)
    np.testing.assert_allclose(model.inverse_dynamics(q, qd, qdd, base), ref["total"], atol=TOL)


def test_roll_pitch_constructor_is_eq_7_33(models):
    roll, pitch, rx = 0.2, -0.15, 0.35
    base = BaseMotion.from_roll_pitch(roll, pitch, offset_x=rx)
    ca, sa, cb, sb = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch)
    eq_7_33 = np.array([[cb, sa * sb, ca * sb, rx * cb], [0, ca, -sa, 0], [-sb, sa * cb, ca * cb, -rx * sb], [0, 0, 0, 1]])
    np.testing.assert_allclose(base.homogeneous(), eq_7_33, atol=1e-12)


@pytest.mark.parametrize("term, key", [("platform_force", "pf"), ("platform_velocity", "pv"), ("coriolis", "coriolis")])
def test_switching_a_term_off_removes_exactly_that_term(models, term, key):
    model, trace = models
    q, qd, qdd = STATES[0]
    pose, rate, acc = np.array([0.05, -0.02, 0.03, 0.2, -0.1, 0.05]), np.array([0.1, 0.2, -0.1, 0.5, -0.4, 0.2]), np.array([1.0, -0.5, 0.3, -2.0, 1.5, 0.4])
    base = BaseMotion.from_cuesim(pose, rate, acc, offset_x=0.3)
    ref = trace.torques(q, qd, qdd, *platform_transform(pose, rate, acc, 0.3))
    reduced = model.with_terms(**{term: False})
    np.testing.assert_allclose(reduced.inverse_dynamics(q, qd, qdd, base), ref["total"] - ref[key], atol=TOL)


def test_no_platform_model_is_the_fixed_level_base_model(models):
    # "no platform" of Tables 7.1-7.12: PF, PV and the platform rotation of gravity all off
    model, _ = models
    q, qd, qdd = STATES[1]
    base = BaseMotion.from_roll_pitch(0.25, 0.1, roll_rate=0.4, pitch_acc=-1.0, offset_x=0.2)
    reduced = model.with_terms(platform_gravity=False, platform_force=False, platform_velocity=False)
    np.testing.assert_allclose(reduced.inverse_dynamics(q, qd, qdd, base), model.inverse_dynamics(q, qd, qdd), atol=TOL)


def test_rotated_gravity_is_the_gravity_matrix_times_the_rotated_vector(models):
    model, _ = models
    q = STATES[2][0]
    base = BaseMotion.from_cuesim((0.0, 0.0, 0.0, 0.2, -0.3, 0.4))
    expected = model.gravity_matrix(q) @ (base.rotation_base_in_world.T @ np.array([0.0, 0.0, -9.81]))
    np.testing.assert_allclose(model.platform_terms(q, np.zeros(6), base).gp, expected, atol=1e-12)
