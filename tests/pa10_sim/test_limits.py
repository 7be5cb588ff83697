"""Rated-torque saturation, velocity limits and the servo's velocity mode (PA10_vel)."""
import numpy as np
import pytest

from pa10_dynamics import PA10Model
from pa10_sim import ArmCommand, ArmPlant, PlantConfig

pytestmark = pytest.mark.parallel

MODEL = PA10Model()
RATED = MODEL.params.rated_torque
LIMIT = MODEL.params.velocity_limit


def plant(config=None):
    p = ArmPlant(MODEL, config or PlantConfig.clean(), np.random.default_rng(0))
    p.reset(np.zeros(6))
    return p


def test_torque_commands_saturate_at_the_rated_torque():
    p = plant()
    measurement = p.step(np.array([1e4, -1e4, 50.0, 1e3, -1e3, 0.0]))
    np.testing.assert_allclose(measurement.effort,
                               [RATED[0], -RATED[1], 50.0, RATED[3], -RATED[4], 0.0])
    assert p.stats.torque_saturations == 1


def test_velocity_is_clamped_at_the_limit():
    p = plant()
    command = np.zeros(6)
    command[3] = RATED[3]  # E2 upright: no gravity, 14.5 N m on ~0.08 kg m^2
    for _ in range(200):
        p.step(command)
    assert p.velocity[3] == LIMIT[3]
    assert p.stats.velocity_clamps > 0
    assert np.all(np.abs(p.velocity) <= LIMIT)


def test_velocity_mode_tracks_the_command_with_the_servo_loop():
    p = plant()
    p.reset(np.array([0.0, 0.3, 0.5, 0.0, 0.4, 0.0]))
    target = np.array([0.2, -0.2, 0.3, 0.5, -0.5, 0.5])
    for _ in range(500):
        measurement = p.step(ArmCommand.velocity(target))
    np.testing.assert_allclose(measurement.velocity, target, atol=2e-3)
    # the reported effort is the torque the loop applies: it holds gravity on S2 and E1
    assert abs(measurement.effort[1]) > 5.0 and np.all(np.abs(measurement.effort) <= RATED)


def test_velocity_mode_is_limited_to_the_rated_velocity():
    # 5.2.2: PA10_vel cannot follow S1 on the sine trajectory (1.26 rad/s, rated 1.0 rad/s)
    p = plant()
    for _ in range(1000):
        p.step(ArmCommand.velocity([1.26, 0.0, 0.0, 0.0, 0.0, 0.0]))
    assert abs(p.velocity[0] - MODEL.params.rated_velocity[0]) < 2e-3


def test_hold_command_keeps_a_loaded_arm_in_place():
    p = plant()
    q0 = np.array([0.0, 0.6, 0.8, 0.0, 0.5, 0.0])
    p.reset(q0)
    for _ in range(500):
        p.step(ArmCommand.velocity(np.zeros(6)))
    # The PI loop's integral acts as a position spring of stiffness ki: the arm settles where
    # ki * (q - q0) plus static friction carries gravity (S2: at most ~60 N m / 14300 N m/rad =
    # 4 mrad), then it stays.
    sag = MODEL.gravity(q0) / np.array(PlantConfig.clean().velocity_loop_ki)
    assert np.all(np.abs(p.position - q0) <= np.abs(sag) + 1e-4)
    assert np.abs(p.position - q0)[1] > 1e-3
    assert np.abs(p.velocity).max() < 1e-3
    # with zero torque instead the same arm falls
    p.reset(q0)
    for _ in range(100):
        p.step(np.zeros(6))
    assert np.abs(p.position - q0).max() > 0.1
