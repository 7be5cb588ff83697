"""pa10_metrics.run.torque_wmise: a model's commanded torque against the filtered experiment's
(sections 5.2.1, 7.4; the one implementation `pa10 model-eval` and `pa10 calibrate` share)."""
from __future__ import annotations

import numpy as np
import pytest

from pa10_metrics import MetricsError
from pa10_metrics.run import RunData, torque_wmise

pytestmark = pytest.mark.parallel

JOINTS = ("S1", "S2", "E1", "E2", "W1", "W2")


def _run(torque: np.ndarray, t: np.ndarray, name: str = "run") -> RunData:
    zeros = np.zeros((t.size, 6))
    return RunData(name=name, config={}, joint_names=JOINTS, state_stamp_s=t, position=zeros, velocity=zeros,
                   applied_torque=zeros, reference_stamp_s=t, reference_position=zeros, reference_velocity=zeros,
                   command_stamp_s=t, command_torque=torque)


def test_the_experiments_noise_above_the_filter_does_not_count_and_a_scaled_model_counts_squared():
    t = np.arange(2001) * 0.002
    slow = np.outer(np.sin(2 * np.pi * 0.5 * t), np.arange(1, 7))
    experiment = _run(slow + 0.2 * np.outer(np.sin(2 * np.pi * 100.0 * t), np.ones(6)), t, "experiment")
    np.testing.assert_allclose(torque_wmise(experiment, _run(slow, t)), 0.0, atol=1e-4)
    np.testing.assert_allclose(torque_wmise(experiment, _run(0.8 * slow, t)), 0.04, atol=1e-3)  # (0.2)^2


def test_runs_it_cannot_compare_are_refused_naming_the_run():
    t = np.arange(500) * 0.002
    torque = np.ones((500, 6))
    with pytest.raises(MetricsError, match="experiment run velocity_run: no commanded torque"):
        torque_wmise(_run(np.empty((500, 0)), t, "velocity_run"), _run(torque, t))
    with pytest.raises(MetricsError, match="not on the same time grid"):
        torque_wmise(_run(torque, t), _run(torque[:400], t[:400]))
