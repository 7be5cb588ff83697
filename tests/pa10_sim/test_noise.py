"""Determinism for a seed, encoder quantisation, velocity and torque noise statistics."""
from dataclasses import replace

import numpy as np
import pytest

from pa10_dynamics import BaseMotion, PA10Model
from pa10_sim import ArmPlant, PlantConfig

pytestmark = pytest.mark.parallel

MODEL = PA10Model()
Q0 = np.array([0.1, 0.5, 0.7, 0.0, 0.5, 0.0])


def trajectory(seed, config, steps=200):
    plant = ArmPlant(MODEL, config, np.random.default_rng(seed))
    plant.reset(Q0)
    out = []
    for k in range(steps):
        base = BaseMotion.from_roll_pitch(0.1 * np.sin(k * 0.01), 0.0, 0.1 * np.cos(k * 0.01))
        u = MODEL.gravity(plant.measure().position) + 5.0 * np.sin(k * 0.05)
        m = plant.step(u, base)
        out.append(np.concatenate([m.position, m.velocity, m.effort]))
    return np.array(out)


def test_same_seed_same_run_other_seed_other_run():
    config = PlantConfig.default()
    a, b, c = trajectory(7, config), trajectory(7, config), trajectory(8, config)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)


def test_encoder_quantisation_and_velocity_noise_statistics():
    default = PlantConfig.default()
    config = replace(PlantConfig.clean(), encoder_resolution=default.encoder_resolution,
                     velocity_noise_std=default.velocity_noise_std)
    plant = ArmPlant(MODEL, config, np.random.default_rng(1))
    plant.reset(np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0]), np.array([0.0, 0, 0, 0, 0, 0.8]))
    resolution = config.encoder_resolution
    errors, velocity_errors = [], []
    for _ in range(1000):
        m = plant.step(np.array([0.0, 0.0, 0.0, 0.0, 0.0, 2.0]))  # W2 keeps turning
        counts = m.position / resolution
        np.testing.assert_allclose(counts, np.round(counts), atol=1e-6)
        errors.append(m.position - plant.position)
        velocity_errors.append(m.velocity - plant.velocity)
    errors = np.array(errors)
    assert np.abs(errors).max() <= resolution / 2 + 1e-12
    # W2 sweeps many counts: its quantisation error is uniform, rms = resolution / sqrt(12)
    assert abs(errors[:, 5].std() / (resolution / np.sqrt(12)) - 1.0) < 0.1
    std = np.array(velocity_errors).std(axis=0)
    np.testing.assert_allclose(std, config.velocity_noise_std, rtol=0.1)


def test_torque_noise_is_felt_and_reported_with_its_standard_deviation():
    clean = PlantConfig.clean()
    noisy = replace(clean, torque_noise_std=PlantConfig.default().torque_noise_std)
    plant = ArmPlant(MODEL, noisy, np.random.default_rng(2))
    plant.reset(np.zeros(6))
    command = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 5.0])
    noise = np.array([plant.step(command).effort - command for _ in range(1000)])
    np.testing.assert_allclose(noise.std(axis=0), noisy.torque_noise_std, rtol=0.1)
    assert np.all(np.abs(noise.mean(axis=0)) < 4.0 * np.array(noisy.torque_noise_std) / np.sqrt(1000))
    # the arm feels it: the same command without noise gives another trajectory
    quiet = ArmPlant(MODEL, clean, np.random.default_rng(2))
    quiet.reset(np.zeros(6))
    for _ in range(1000):
        quiet.step(command)
    assert quiet.position[5] != plant.position[5]


def test_measure_is_repeatable_between_steps():
    plant = ArmPlant(MODEL, PlantConfig.default(), np.random.default_rng(3))
    plant.reset(Q0)
    plant.step(MODEL.gravity(Q0))
    a, b = plant.measure(), plant.measure()
    assert np.array_equal(a.velocity, b.velocity) and np.array_equal(a.position, b.position)
