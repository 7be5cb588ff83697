"""The compliant sub-step's O(n) solve (aba with the implicit spring-damper as added inertia) is
the dense two-mass formulation it replaced: the link inertia matrix formed and solved, to rounding."""
from dataclasses import replace

import numpy as np
import pytest
from pa10_dynamics import BaseMotion
from pa10_sim import ArmPlant, PlantConfig

DT = 0.002
CONFIG = replace(PlantConfig.default().without("torque_noise", "velocity_noise", "encoder_quantisation"),
                 substeps_min=1, substeps_max=1)
BASE = BaseMotion.from_roll_pitch(0.1, -0.2, 0.4, 0.3, -1.5, 2.0)
Q0 = np.array([0.3, 0.6, 0.9, -0.4, 0.7, 0.2])


def dense_substep(plant, u, base, h):
    """The previous implementation: lhs = Q/h + diag(S), solved with np.linalg.solve."""
    theta, vm = plant.position, plant.velocity
    q, vl = plant.link_position, plant.link_velocity
    link = plant.true_model.with_terms(motor_inertia=False)
    mass = link.mass_matrix(q)
    bias = plant.true_model.inverse_dynamics(q, vl, np.zeros(6), base)
    friction = link.friction(vm)
    k, d, b = plant._stiffness, plant._damping, plant._motor_inertia
    table = plant.true_model.friction_table
    deflection = theta - q
    spring = k * deflection + d * (vm - vl)
    torque = u - spring
    stuck = ((np.abs(vm) < table.stick_velocity) & (torque > table.static_negative)
             & (torque < table.static_positive))
    s = h * k + d
    a_m = b / h + s
    r_m = b * vm / h + u - friction - k * deflection
    r_l = mass @ vl / h - bias + k * deflection
    free = (~stuck).astype(float)
    lhs = mass / h + np.diag(s - free * s * s / a_m)
    new_vl = np.linalg.solve(lhs, r_l + free * s * r_m / a_m)
    new_vm = free * (r_m + s * new_vl) / a_m
    new_vm[stuck | (vm * new_vm < 0.0)] = 0.0
    return theta + h * new_vm, new_vm, q + h * new_vl, new_vl, stuck


@pytest.mark.parametrize("qd0, expect_stuck", [
    (np.array([0.4, -0.3, 0.5, 0.8, -0.6, 0.9]), []),             # every motor moving
    (np.array([0.0, -0.3, 0.0, 0.8, 0.0, 0.9]), [0, 2, 4]),        # three at rest, held by stiction
])
def test_one_compliant_substep_equals_the_dense_solve(qd0, expect_stuck):
    plant = ArmPlant(config=CONFIG, rng=np.random.default_rng(0))
    plant.reset(Q0, qd0)
    u = plant.true_model.gravity(plant.link_position) + np.array([3.0, -2.0, 1.0, 0.3, -0.2, 0.1])
    expected = dense_substep(plant, u, BASE.extrapolate(DT / 2), DT)
    plant.step(u, BASE, DT)
    assert list(np.flatnonzero(expected[4])) == expect_stuck
    np.testing.assert_array_equal(plant.stuck, expected[4])
    for got, want in zip((plant.position, plant.velocity, plant.link_position, plant.link_velocity), expected):
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-13)
    assert np.abs(plant.link_velocity - qd0).max() > 1e-4  # a real step, not a still arm


def test_many_substeps_stay_on_the_dense_solve():
    # 50 steps of 4 sub-steps through stiction, sign changes and the moving base
    plant = ArmPlant(config=replace(CONFIG, substeps_min=4, substeps_max=4), rng=np.random.default_rng(0))
    plant.reset(Q0)
    twin = ArmPlant(config=replace(CONFIG, substeps_min=4, substeps_max=4), rng=np.random.default_rng(0))
    twin.reset(Q0)
    for k in range(50):
        u = plant.true_model.gravity(plant.link_position) + 8.0 * np.sin(0.3 * k + np.arange(6))
        base = BASE.extrapolate(k * DT)
        plant.step(u, base, DT)
        mid = base.extrapolate(DT / 2)
        for _ in range(4):
            theta, vm, q, vl, _ = dense_substep(twin, u, mid, DT / 4)
            twin._motor_q, twin._motor_qd, twin._link_q, twin._link_qd = theta, vm, q, vl
    np.testing.assert_allclose(plant.position, twin.position, rtol=0, atol=1e-10)
    np.testing.assert_allclose(plant.link_velocity, twin.link_velocity, rtol=0, atol=1e-8)
    assert plant.stats.stuck_substeps > 0
