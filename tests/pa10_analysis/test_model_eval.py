"""Model evaluation (thesis 5.2.1, 7.4): closed-loop PID runs of the model variants against the
PID experiment, torque WMISE per variant and joint, the table, and `pa10 model-eval`."""
import csv
import io

import numpy as np
import pytest

from pa10_analysis.model_eval import ModelEvalError, evaluate_models, thesis_table, torque_wmise, variant_sets
from pa10_bringup.cli import main
from pa10_dynamics import ModelTerms, PA10Model
from pa10_lab.lab import ExperimentConfig, run_in_process
from pa10_metrics.run import RunData

pytestmark = pytest.mark.parallel

FIG_5_4 = ("full", "no friction", "no gravity", "no motor inertia", "no joint inertia", "unity inertia", "no C+C")
TABLES_7 = ("full model", "no mPF", "no mPV", "no mPV no mPF", "no platform")
JOINTS = ("S1", "S2", "E1", "E2", "W1", "W2")


@pytest.fixture(scope="module")
def fixed():
    return evaluate_models("sine", "zero", duration_s=2.0, seed=0, jobs=2)


@pytest.fixture(scope="module")
def moving():
    return evaluate_models("sine", "sin_r2p0", duration_s=2.0, seed=0, jobs=2)


def test_variant_sets_are_the_thesis_lists():
    sets = variant_sets()
    assert tuple(sets["fixed"]) == FIG_5_4
    assert tuple(sets["moving"]) == TABLES_7
    assert not sets["fixed"]["no gravity"].gravity and sets["fixed"]["no gravity"].friction
    assert sets["fixed"]["unity inertia"].unity_inertia
    platform_off = sets["moving"]["no platform"]
    assert not (platform_off.platform_force or platform_off.platform_velocity or platform_off.platform_gravity)
    only_gravity = sets["moving"]["no mPV no mPF"]
    assert only_gravity.platform_gravity and not only_gravity.platform_force and not only_gravity.platform_velocity


def test_fixed_base_table_has_every_variant_and_finite_values(fixed):
    assert fixed.variant_set == "fixed"
    assert fixed.variants == FIG_5_4 and fixed.joint_names == JOINTS
    assert fixed.wmise.shape == (7, 6)
    assert np.all(np.isfinite(fixed.wmise)) and np.all(fixed.wmise > 0)


def test_fixed_base_ordering_gravity_and_friction_matter(fixed):
    # Fig. 5.4: S2 carries the largest gravity torque; friction matters on every joint.
    assert fixed.value("no gravity", "S2") > 3 * fixed.value("full", "S2")
    for joint in JOINTS:
        assert fixed.value("no friction", joint) > 3 * fixed.value("full", joint)


def test_the_full_model_tracks_a_plant_with_the_models_friction_better_than_the_calibrated_one(fixed):
    # On the uncalibrated plant (its friction the model's table x 1.1) the full model tracks the
    # experiment's filtered torque to a few per cent on S1-E1. The default plant's per-joint friction
    # is fitted to the angle tables (0.7-1.5x, issue 12) and the model's torque misses it further:
    # the fitted friction is an effective parameter (bench/results/fidelity_calibration.md).
    uncalibrated = evaluate_models("sine", "zero", duration_s=2.0, seed=0, jobs=2, plant="uncalibrated")
    assert np.all(uncalibrated.wmise[0][:3] < 0.1)
    assert np.all(fixed.wmise[0] > uncalibrated.wmise[0])


def test_moving_base_platform_terms_matter_on_the_base_joints(moving):
    assert moving.variants == TABLES_7
    for joint in ("S1", "S2", "E1"):
        assert moving.value("no platform", joint) > moving.value("full model", joint)
        assert moving.value("no mPV no mPF", joint) > moving.value("full model", joint)


def test_model_runs_see_the_experiments_platform_motion_and_reference():
    # What "simulated along the same run" rests on: the model's clean plant gets the same platform
    # motion (the IMU sees it through the same seeded sensor chain) and the same PID reference.
    experiment = run_in_process(ExperimentConfig("PID", "sine", "sin_r2p0", duration_s=0.4))
    model = run_in_process(ExperimentConfig("PID", "sine", "sin_r2p0", duration_s=0.4, plant_effects=()),
                           PA10Model(terms=ModelTerms(platform_force=False)))
    np.testing.assert_array_equal(experiment.imu_acceleration, model.imu_acceleration)
    np.testing.assert_array_equal(experiment.reference_position, model.reference_position)
    assert not np.array_equal(experiment.command_torque, model.command_torque)  # but a different plant


def test_markdown_is_the_thesis_layout_with_the_thesis_rows(moving):
    text = moving.to_markdown(thesis_table("sine", "sin_r2p0"))
    assert "| model \\ joint | S1 | S2 | E1 | E2 | W1 | W2 |" in text
    for variant in TABLES_7:
        row = next(line for line in text.splitlines() if line.startswith(f"| {variant} |"))
        cells = [float(c) for c in row.strip("|").split("|")[1:]]
        assert cells == pytest.approx(moving.wmise[TABLES_7.index(variant)], rel=1e-3, abs=1e-5)
    assert "| *Table 7.1* | *0.01181* |" in text  # the thesis' full-model row beside ours


def test_csv_has_one_row_per_variant_and_joint(fixed):
    rows = list(csv.DictReader(io.StringIO(fixed.to_csv())))
    assert len(rows) == 7 * 6
    row = next(r for r in rows if r["variant"] == "no gravity" and r["joint"] == "S2")
    assert float(row["torque_wmise"]) == pytest.approx(fixed.value("no gravity", "S2"), rel=1e-6)


def _run(torque, t, name="run"):
    n = t.size
    zeros = np.zeros((n, 6))
    return RunData(name=name, config={}, joint_names=JOINTS, state_stamp_s=t, position=zeros, velocity=zeros,
                   applied_torque=zeros, reference_stamp_s=t, reference_position=zeros, reference_velocity=zeros,
                   command_stamp_s=t, command_torque=torque)


def test_torque_wmise_compares_against_the_filtered_experiment():
    t = np.arange(2001) * 0.002
    slow = np.outer(np.sin(2 * np.pi * 0.5 * t), np.arange(1, 7))  # 0.5 Hz: passes the 15 Hz filter
    noise = 0.2 * np.outer(np.sin(2 * np.pi * 100.0 * t), np.ones(6))  # 100 Hz: removed by it
    experiment = _run(slow + noise, t, "experiment")
    assert np.allclose(torque_wmise(experiment, _run(slow, t)), 0.0, atol=1e-4)
    # half the amplitude: (0.5 x)^2 / x^2 = 0.25 per joint (hand computation of eq. 5.22)
    assert np.allclose(torque_wmise(experiment, _run(0.5 * slow, t)), 0.25, atol=1e-3)


def test_torque_wmise_refuses_runs_it_cannot_compare():
    t = np.arange(500) * 0.002
    torque = np.ones((500, 6))
    with pytest.raises(ModelEvalError, match="velocity-mode"):
        torque_wmise(_run(np.empty((500, 0)), t), _run(torque, t))
    with pytest.raises(ModelEvalError, match="same time grid"):
        torque_wmise(_run(torque, t), _run(torque[:400], t[:400]))


def test_bad_names_are_refused_listing_the_valid_ones():
    with pytest.raises(ModelEvalError, match="valid: .*sin_r2p0"):
        evaluate_models("sine", "no_such_platform", duration_s=1.0)
    with pytest.raises(ModelEvalError, match="valid: .*ssine"):
        evaluate_models("nope", "zero", duration_s=1.0)
    with pytest.raises(ModelEvalError, match="valid: fixed, moving"):
        evaluate_models("sine", "zero", duration_s=1.0, variant_set="loose")
    with pytest.raises(ModelEvalError, match="jobs"):
        evaluate_models("sine", "zero", duration_s=1.0, jobs=0)
    with pytest.raises(ModelEvalError, match="duration_s"):
        evaluate_models("sine", "zero", duration_s=-1.0)


@pytest.mark.parametrize("argv, listed", [
    (["model-eval", "--arm", "nope"], "ssine"),
    (["model-eval", "--platform", "nope"], "sea_all_2"),
    (["model-eval", "--variants", "nope"], "moving"),
])
def test_cli_refuses_unknown_names(capsys, argv, listed):
    assert main(argv) == 2
    error = capsys.readouterr().err
    assert "nope" in error and listed in error and "valid:" in error


def test_cli_prints_csv(capsys):
    assert main(["model-eval", "--arm", "sine", "--platform", "zero", "--duration", "0.5", "--format", "csv",
                 "--jobs", "2"]) == 0
    rows = list(csv.DictReader(io.StringIO(capsys.readouterr().out)))
    assert {r["variant"] for r in rows} == set(FIG_5_4)
    assert all(np.isfinite(float(r["torque_wmise"])) for r in rows)


def test_the_calibration_computes_the_torque_cells_as_model_eval_does(tmp_path):
    # pa10 calibrate's torque cells (pa10_fidelity.calibrate.lab_torque: batched PID experiments)
    # are pa10 model-eval's full-model row, number for number, on the same plant file
    from pa10_fidelity import load_real_arm
    from pa10_fidelity.calibrate import checked_subset, lab_torque
    from pa10_sim import load_plant

    plant = tmp_path / "plant.yaml"
    load_plant(None).save(plant, "test: the default plant")
    subset = checked_subset(["E.5"], ["PD"], duration_s=1.0, seed=0, torque_tables=["7.3"])
    cells = lab_torque(jobs=1)([plant], subset, load_real_arm())[0]
    full = evaluate_models("sine", "sin_r0p2", duration_s=1.0, seed=0, plant=str(plant)).joint_values("full model")
    assert cells == {("7.3", joint): value for joint, value in full.items()}


def test_the_cli_refuses_an_unknown_plant_in_one_line(capsys):
    assert main(["model-eval", "--plant", "nope", "--duration", "0.2"]) == 2
    error = capsys.readouterr().err.strip()
    assert "neither a preset (default, uncalibrated, torque_fit) nor a file" in error and len(error.splitlines()) == 1


def test_the_cli_runs_the_experiment_on_the_plant_it_is_given(capsys):
    # the experiment is the "real arm": its plant changes the torque WMISE; the models do not move
    values = {}
    for plant in ("default", "uncalibrated"):
        assert main(["model-eval", "--arm", "sine", "--platform", "sin_r0p2", "--duration", "0.5", "--format", "csv",
                     "--jobs", "1", "--plant", plant]) == 0
        rows = list(csv.DictReader(io.StringIO(capsys.readouterr().out)))
        values[plant] = {(r["variant"], r["joint"]): float(r["torque_wmise"]) for r in rows}
    assert values["default"].keys() == values["uncalibrated"].keys()
    assert values["default"][("full model", "W1")] != values["uncalibrated"][("full model", "W1")]
