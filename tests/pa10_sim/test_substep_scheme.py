"""The compliant sub-step (substeps.py ``_substep_compliant``: cached inverse of Q + h S, friction on
line segments) is the dense vector form of its equations, to rounding: the link
inertia matrix formed and solved with numpy, the friction slope taken from the table itself."""
from dataclasses import replace

import numpy as np
import pytest

from pa10_dynamics import BaseMotion
from pa10_sim import ArmPlant, load_plant
from pa10_sim.substeps import friction_at

pytestmark = pytest.mark.parallel

DT = 0.002
# The uncalibrated plant: the oracle's friction slope is a finite difference (friction_and_slope),
# off the exact segment slope within 1e-5 rad/s of a table point; a calibrated plant's velocities
# happen to pass one there (W2, step 5 of the 50 below: 1.6e-9 rad, grown to 6e-8), the scheme
# under test is the same.
CONFIG = replace(load_plant("uncalibrated").without("torque_noise", "velocity_noise", "encoder_quantisation"),
                 substeps_min=1, substeps_max=1)
BASE = BaseMotion.from_roll_pitch(0.1, -0.2, 0.4, 0.3, -1.5, 2.0)
Q0 = np.array([0.3, 0.6, 0.9, -0.4, 0.7, 0.2])


def step_terms(plant, base, dt):
    """bias and link inertia of one step: at q + dt/2 q', the step-start velocity, midpoint base."""
    q, vl = plant.link_position, plant.link_velocity
    midpoint = q + 0.5 * dt * vl
    link = plant.true_model.with_terms(motor_inertia=False)
    return plant.true_model.inverse_dynamics(midpoint, vl, np.zeros(6), base), link.mass_matrix(midpoint)


def friction_and_slope(table, vm):
    """F(w) and the positive part of its right-hand slope, by a finite difference of the table."""
    eps = 1e-5  # below the 0.01 rad/s spacing of the table's points near rest
    f = table(vm)
    return f, np.maximum((table(vm + eps) - f) / eps, 0.0)


def dense_substep(plant, u, bias, mass, h):
    """One sub-step in numpy: (Q/h + diag(S)) v' = Q v / h + K d - bias + free s r_m / a_m."""
    theta, vm = plant.position, plant.velocity
    q, vl = plant.link_position, plant.link_velocity
    table = plant.true_model.friction_table
    friction, slope = friction_and_slope(table, vm)
    k, d, b = plant._stiffness, plant._damping, plant._motor_inertia
    deflection = theta - q
    torque = u - (k * deflection + d * (vm - vl))
    stuck = ((np.abs(vm) < table.stick_velocity) & (torque > table.static_negative)
             & (torque < table.static_positive))
    s = h * k + d
    a_m = b / h + s + slope
    r_m = b * vm / h + u - friction + slope * vm - k * deflection
    free = (~stuck).astype(float)
    lhs = mass / h + np.diag(s - free * s * s / a_m)
    new_vl = np.linalg.solve(lhs, mass @ vl / h - bias + k * deflection + free * s * r_m / a_m)
    new_vm = free * (r_m + s * new_vl) / a_m
    new_vm[stuck | (vm * new_vm < 0.0)] = 0.0
    return theta + h * (vm + new_vm) / 2, new_vm, q + h * (vl + new_vl) / 2, new_vl, stuck


def test_friction_segments_are_the_friction_table():
    plant = ArmPlant(config=CONFIG, rng=np.random.default_rng(0))
    table = plant.true_model.friction_table
    rng = np.random.default_rng(3)
    for scale in (0.005, 0.3, 3.0, 40.0):  # the steep part at rest, the curves, far outside (extrapolated)
        vm = scale * rng.standard_normal(6)
        values, slopes = friction_at(plant.substep_constants, 0, vm)
        want, want_slope = friction_and_slope(table, vm)
        np.testing.assert_allclose(values, want, rtol=1e-9, atol=1e-12)  # (the table pads at 1e6 rad/s)
        np.testing.assert_allclose(slopes, want_slope, rtol=1e-4, atol=1e-3)
    assert friction_at(plant.substep_constants, 0, np.zeros(6))[0].tolist() == [0.0] * 6


@pytest.mark.parametrize("qd0, expect_stuck", [
    (np.array([0.4, -0.3, 0.5, 0.8, -0.6, 0.9]), []),             # every motor moving
    (np.array([0.0, -0.3, 0.0, 0.8, 0.0, 0.9]), [0, 2, 4]),        # three at rest, held by stiction
    (np.array([0.004, -0.3, 0.0, 0.012, 0.0, 0.9]), [0, 2, 4]),    # E2 free on a steep friction segment
])
def test_one_compliant_substep_equals_the_dense_solve(qd0, expect_stuck):
    plant = ArmPlant(config=CONFIG, rng=np.random.default_rng(0))
    plant.reset(Q0, qd0)
    u = plant.true_model.gravity(plant.link_position) + np.array([3.0, -2.0, 1.0, 0.3, -0.2, 0.1])
    bias, mass = step_terms(plant, BASE.extrapolate(DT / 2), DT)
    expected = dense_substep(plant, u, bias, mass, DT)
    plant.step(u, BASE, DT)
    assert list(np.flatnonzero(expected[4])) == expect_stuck
    np.testing.assert_array_equal(plant.stuck, expected[4])
    for got, want in zip((plant.position, plant.velocity, plant.link_position, plant.link_velocity), expected):
        np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-12)  # inverse vs solve
    assert np.abs(plant.link_velocity - qd0).max() > 1e-4  # a real step, not a still arm


def test_many_substeps_stay_on_the_dense_solve():
    # 50 steps of 2 sub-steps through stiction, sign changes and the moving base
    config = replace(CONFIG, substeps_min=2, substeps_max=2)
    plant = ArmPlant(config=config, rng=np.random.default_rng(0))
    plant.reset(Q0)
    twin = ArmPlant(config=config, rng=np.random.default_rng(0))
    twin.reset(Q0)
    for k in range(50):
        u = plant.true_model.gravity(plant.link_position) + 8.0 * np.sin(0.3 * k + np.arange(6))
        base = BASE.extrapolate(k * DT)
        plant.step(u, base, DT)
        bias, mass = step_terms(twin, base.extrapolate(DT / 2), DT)
        for _ in range(2):
            theta, vm, q, vl, _ = dense_substep(twin, u, bias, mass, DT / 2)
            twin._motor_q[0], twin._motor_qd[0], twin._link_q[0], twin._link_qd[0] = theta, vm, q, vl
    np.testing.assert_allclose(plant.position, twin.position, rtol=0, atol=1e-10)
    np.testing.assert_allclose(plant.link_velocity, twin.link_velocity, rtol=0, atol=1e-8)
    assert plant.stats.stuck_substeps > 0
