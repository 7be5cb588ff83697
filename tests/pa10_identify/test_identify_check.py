"""The open-loop check (thesis 4.3.4, eq. 4.7): sine torques of Table 4.8 on the joints free of
gravity, the run against the model's own simulation."""
import numpy as np
import pytest

from pa10_dynamics import PA10Model
from pa10_identify import simulated_plant
from pa10_identify.check import run_check, sine_torques, summary_table
from pa10_sim import ArmPlant, PlantConfig

pytestmark = pytest.mark.parallel


def test_sine_torques_are_table_4_8():
    u = sine_torques(PA10Model(), 5.0 / 4.0)  # a quarter of S1's 5 s period
    assert u[0] == pytest.approx(0.55 * 50.0)
    assert u[1] == u[2] == u[4] == 0.0
    assert u[3] == pytest.approx(0.08 * 50.0 * np.sin(2 * np.pi / 4.2 * 1.25))


def test_a_clean_plant_of_the_same_model_matches_the_prediction_exactly():
    model = PA10Model()
    result = run_check(ArmPlant(model, PlantConfig.clean(), np.random.default_rng(0)), model, duration_s=1.0)
    assert result.driven == ("S1", "E2", "W2")
    assert np.array_equal(result.run.position, result.prediction.position)
    for row in result.summary:
        assert row["angle_wmise"] == 0.0 and row["angle_rms_error_rad"] == 0.0
        assert row["angle_peak_run_rad"] > 0.01  # the sine did move the joint


def test_the_default_plant_differs_from_the_model_and_the_summary_says_by_how_much():
    result = run_check(simulated_plant(seed=1), PA10Model(), duration_s=2.0)
    for row in result.summary:
        assert 0.0 < row["angle_wmise"] < 0.1
        assert np.isfinite(row["velocity_wmise"])
    held = result.run.position[:, [1, 2, 4]]
    assert np.abs(held - held[0]).max() < 2e-3  # S2, E1, W1 held
    table = summary_table(result)
    assert table.count("\n") == 2 + 3 and "| S1 |" in table
