"""Motor inertias from torque steps (thesis 4.3.3.4): Table 4.8 steps, the eq. 4.5 fit per joint
class, the YAML file, and the refusals."""
import dataclasses

import numpy as np
import pytest

from pa10_dynamics import JOINT_NAMES
from pa10_identify import IdentifyError, load_motor_inertia, model_with, run_joint, simulated_plant
from pa10_identify.motor_inertia import (
    fit_classes,
    motor_inertias,
    run_steps,
    save_motor_inertias,
    simulate_eq_4_5,
    step_torque,
    step_torques,
)

pytestmark = pytest.mark.parallel

# Known motor inertias in the plant, one per class (S1, S2), (E1), (E2), (W1, W2), unlike Table 4.9.
KNOWN = np.array([3.0, 3.0, 0.7, 0.08, 0.14, 0.14])
MODEL = model_with()  # the identifier's model: thesis parameters, the plant's (shipped) friction


@pytest.fixture(scope="module")
def steps():
    # Model errors (payload, link masses) off: they are inertia the fit would rightly absorb;
    # the measurement effects (compliance, torque and velocity noise, encoder) stay on.
    plant = simulated_plant(seed=5, motor_inertia=KNOWN, without=("payload", "parameter_errors"))
    return plant, run_steps(plant, MODEL, JOINT_NAMES)


def test_step_levels_are_table_4_8_at_the_joint():
    expected = np.array([4.64 / 10.0, 4.64 / 8.57, 2.00 / 8.33, 0.29 / 5.0, 0.29 / 2.31, 0.29 / 6.0]) * 50.0
    assert np.allclose(step_torques(MODEL), expected)


def test_steps_move_one_joint_and_hold_the_others(steps):
    _, runs = steps
    assert [r.name for r in runs[:2]] == ["step_S1_p", "step_S1_n"] and len(runs) == 12
    for run in runs:
        j = JOINT_NAMES.index(run_joint(run))
        others = np.delete(run.position - run.position[0], j, axis=1)
        assert np.abs(others).max() < 2e-3
        travel = run.position[-1, j] - run.position[0, j]
        assert np.sign(travel) == np.sign(step_torque(run)) and abs(travel) > 0.3
        assert run.velocity[-1, j] == pytest.approx(0.0, abs=0.02)  # coasted to rest


def test_fit_recovers_the_known_motor_inertias_within_10_percent(steps, tmp_path):
    _, runs = steps
    fits = fit_classes(runs, MODEL)
    assert [f.joints for f in fits] == [("S1", "S2"), ("E1",), ("E2",), ("W1", "W2")]
    values = motor_inertias(fits, MODEL.params.motor_inertia)
    assert values == pytest.approx(KNOWN, rel=0.10)
    for fit in fits:
        assert fit.cost < 0.05 * fit.cost_without_motor  # I_m matters: "simulation 1" is far off
    save_motor_inertias(tmp_path / "mi.yaml", values, fits)
    assert np.allclose(load_motor_inertia(tmp_path / "mi.yaml"), values, atol=1e-6)
    assert "identified by `pa10 identify motor-inertia`" in (tmp_path / "mi.yaml").read_text()


def test_classes_without_runs_keep_the_prior(steps):
    _, runs = steps
    fits = fit_classes([r for r in runs if run_joint(r) == "E2"], MODEL)
    values = motor_inertias(fits, MODEL.params.motor_inertia)
    assert values[3] == pytest.approx(KNOWN[3], rel=0.10)
    assert np.array_equal(np.delete(values, 3), np.delete(MODEL.params.motor_inertia, 3))


def test_eq_4_5_simulation_with_the_true_inertia_follows_the_run(steps):
    _, runs = steps
    run = runs[6]  # E2 positive step
    q, v = simulate_eq_4_5(run, MODEL, KNOWN[3])
    assert np.max(np.abs(q - run.position[:, 3])) < 0.05 * np.max(np.abs(run.position[:, 3]))
    assert v[0] == 0.0 and q[0] == run.position[0, 3]
    with pytest.raises(IdentifyError, match="total inertia"):
        simulate_eq_4_5(run, MODEL, -1.0)


def test_a_fit_on_the_search_bound_is_refused(steps):
    _, runs = steps
    frozen = [r for r in runs if run_joint(r) == "W2"]
    # a run in which the joint never moves says nothing about its inertia
    still = [dataclasses.replace(r, position=np.zeros_like(r.position), velocity=np.zeros_like(r.velocity))
             for r in frozen]
    with pytest.raises(IdentifyError,
                       match=r"class \['W1', 'W2'\]: the fitted motor inertia .* lies on the search bound"):
        fit_classes(still, MODEL)


@pytest.mark.parametrize("text, message", [
    ("S1: 2.5\n", r"no value for joint\(s\) \['S2'"),
    ("[1, 2]\n", "expected a mapping"),
    ("S1: 2.5\nS2: 2.5\nE1: -0.8\nE2: 0.06\nW1: 0.16\nW2: 0.16\n", "E1 must be finite and >= 0"),
    ("S1: x\nS2: 2.5\nE1: 0.8\nE2: 0.06\nW1: 0.16\nW2: 0.16\n", "S1 is not a number"),
])
def test_bad_motor_inertia_files_are_refused(tmp_path, text, message):
    (tmp_path / "m.yaml").write_text(text)
    with pytest.raises(IdentifyError, match=message):
        load_motor_inertia(tmp_path / "m.yaml")


def test_unknown_plant_effect_and_joint_are_refused():
    with pytest.raises(IdentifyError, match="unknown plant effect"):
        simulated_plant(without=("wind",))
    with pytest.raises(IdentifyError, match="unknown joint 'Q'"):
        run_steps(simulated_plant(), MODEL, ["Q"])
