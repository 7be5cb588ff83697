"""Harmonic-drive compliance: spring deflection under load, encoder on the motor side."""
from dataclasses import replace

import numpy as np
import pytest

from pa10_dynamics import PA10Model
from pa10_sim import ArmPlant, PlantConfig

pytestmark = pytest.mark.parallel

MODEL = PA10Model()
Q0 = np.array([0.0, 0.6, 0.8, 0.0, 0.5, 0.0])
COMPLIANT = replace(PlantConfig.clean(), compliance=True)


def test_link_sags_by_gravity_over_stiffness_and_encoder_reads_the_motor():
    plant = ArmPlant(MODEL, COMPLIANT, np.random.default_rng(0))
    plant.reset(Q0)
    stiffness = np.array(COMPLIANT.stiffness)
    expected = MODEL.gravity(plant.link_position) / stiffness
    np.testing.assert_allclose(Q0 - plant.link_position, expected, atol=1e-9)
    assert abs(expected[1]) > 5e-4  # S2 sags by about a milliradian
    # Holding the motor with the link's gravity torque keeps everything at rest.
    hold = MODEL.gravity(plant.link_position)
    for _ in range(250):
        m = plant.step(hold)
    np.testing.assert_allclose(m.position, Q0, atol=1e-9)
    np.testing.assert_allclose(plant.link_position, Q0 - expected, atol=1e-6)


def test_torque_step_excites_the_transmission_and_settles_to_the_rigid_motion():
    rigid = ArmPlant(MODEL.with_terms(friction=False), PlantConfig.clean(), np.random.default_rng(0))
    flexible = ArmPlant(MODEL.with_terms(friction=False), COMPLIANT, np.random.default_rng(0))
    q0 = np.zeros(6)
    rigid.reset(q0)
    flexible.reset(q0)
    command = np.array([20.0, 0.0, 0.0, 0.0, 0.0, 0.0])  # S1 upright: no gravity
    wind_up = []
    for _ in range(250):
        rigid.step(command)
        flexible.step(command)
        wind_up.append(flexible.position[0] - flexible.link_position[0])
    wind_up = np.array(wind_up)
    # the spring winds up (motor ahead of the link) and oscillates about its mean
    assert wind_up.max() > 0.0 and np.ptp(wind_up[:50]) > np.ptp(wind_up[-50:])
    # the slow motion is the rigid arm's (same total inertia), within a percent
    np.testing.assert_allclose(flexible.link_position[0], rigid.position[0], rtol=1e-2)
