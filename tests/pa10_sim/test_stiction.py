"""Appendix C.2 stiction: a joint at rest under its static friction stays; above it, it moves."""
import numpy as np
import pytest

from pa10_dynamics import PA10Model
from pa10_sim import ArmPlant, PlantConfig

pytestmark = pytest.mark.parallel

MODEL = PA10Model()
TABLE = MODEL.friction_table


def run(torque, steps=100, q0=np.zeros(6), config=None):
    plant = ArmPlant(MODEL, config or PlantConfig.clean(), np.random.default_rng(0))
    plant.reset(q0)
    hold = MODEL.gravity(q0)
    for _ in range(steps):
        plant.step(hold + torque)
    return plant


@pytest.mark.parametrize("joint", range(6))
def test_joint_under_static_friction_does_not_move(joint):
    torque = np.zeros(6)
    torque[joint] = 0.9 * TABLE.static_positive[joint]
    plant = run(torque)
    assert np.all(plant.position == 0.0) and np.all(plant.velocity == 0.0)
    assert plant.stuck[joint]
    torque[joint] = 0.9 * TABLE.static_negative[joint]
    assert np.all(run(torque).position == 0.0)


@pytest.mark.parametrize("joint", range(6))
def test_joint_above_static_friction_breaks_away_in_that_direction(joint):
    torque = np.zeros(6)
    torque[joint] = 1.2 * TABLE.static_positive[joint]
    plant = run(torque)
    assert plant.position[joint] > 1e-3 and plant.velocity[joint] > 0.0
    others = np.arange(6) != joint
    # the other joints are held by their own stiction against the coupling torques
    assert np.all(np.abs(plant.position[others]) < 1e-3)
    torque[joint] = 1.2 * TABLE.static_negative[joint]
    assert run(torque).position[joint] < -1e-3


def test_asymmetric_band_uses_each_directions_level():
    # W1 is the most asymmetric joint (static_negative -3.24 vs static_positive 2.4 N m): a
    # negative torque above the positive level but inside the negative band still sticks.
    assert -TABLE.static_negative[4] > TABLE.static_positive[4]
    torque = np.zeros(6)
    torque[4] = -0.5 * (TABLE.static_positive[4] - TABLE.static_negative[4])
    assert abs(torque[4]) > TABLE.static_positive[4]
    assert run(torque).position[4] == 0.0


def test_a_moving_joint_released_under_static_friction_stops_and_stays():
    # W2 spun up, then left with a torque below its static friction: friction brakes it to rest
    # (the sign-change rule stops it at zero velocity) and stiction keeps it there.
    plant = ArmPlant(MODEL, PlantConfig.clean(), np.random.default_rng(0))
    plant.reset(np.zeros(6), np.array([0.0, 0.0, 0.0, 0.0, 0.0, 1.0]))
    torque = np.zeros(6)
    torque[5] = 0.5 * TABLE.static_positive[5]
    for _ in range(500):
        plant.step(torque)
    stopped_at = plant.position[5]
    assert stopped_at > 0.0 and plant.velocity[5] == 0.0
    for _ in range(100):
        plant.step(torque)
    assert plant.position[5] == stopped_at


def test_without_friction_the_smallest_torque_moves_the_joint():
    model = MODEL.with_terms(friction=False)
    plant = ArmPlant(model, PlantConfig.clean(), np.random.default_rng(0))
    plant.reset(np.zeros(6))
    plant.step(model.gravity(np.zeros(6)) + np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.01]))
    assert plant.velocity[5] > 0.0
