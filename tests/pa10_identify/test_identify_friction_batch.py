"""The friction protocol as a batch (pa10_identify.friction_batch): the plan of the sequential
protocol, the thesis' numbers recovered, each joint's runs independent of the others in the batch."""
import numpy as np
import pytest

from pa10_bringup.cli import main
from pa10_dynamics import JOINT_NAMES, FrictionTable, PA10Model
from pa10_identify import IdentifyError, estimate_or_flag, run_protocol, simulated_plant
from pa10_identify.friction_batch import run_protocol_batch
from pa10_lab.batch import DEFAULT_ENGINE, REFERENCE

pytestmark = pytest.mark.parallel

MODEL = PA10Model()
KNOWN = FrictionTable.default().scaled([1.2, 0.9, 0.8, 1.1, 1.0, 1.3])
GRID = {"S1": [0.02, 0.1, 0.5, 1.2], "E1": [0.02, 0.5, 1.5, 2.2]}
UNREACHABLE = {("S1", 1.2), ("S1", -1.2), ("E1", 2.2), ("E1", -2.2)}   # above the rated velocity
OPTIONS = {"warmup_s": 0.4, "max_run_s": 0.8}
ENGINES = sorted({REFERENCE.name, DEFAULT_ENGINE.name})


def truth(joint, velocity):
    v = np.zeros(6)
    v[JOINT_NAMES.index(joint)] = velocity
    return KNOWN(v)[JOINT_NAMES.index(joint)]


@pytest.fixture(scope="module")
def batch_runs():
    seen = []
    runs = run_protocol_batch(simulated_plant(seed=3, friction=KNOWN), ["S1", "E1"], GRID, on_run=seen.append,
                              seed=3, **OPTIONS)
    return runs, seen


def test_the_batch_runs_the_sequential_plan_in_its_order_and_reports_each_run_once(batch_runs):
    runs, seen = batch_runs
    sequential = run_protocol(simulated_plant(seed=3, friction=KNOWN), ["S1", "E1"], GRID, **OPTIONS)
    assert [r.name for r in runs] == [r.name for r in sequential]
    assert sorted(r.name for r in seen) == sorted(r.name for r in runs)
    for run in runs:   # recorded from the first rest on: at rest, commanded 0 at both ends
        j = JOINT_NAMES.index(run.config["joint"])
        assert run.command_velocity[0, j] == 0.0 and run.command_velocity[-1, j] == 0.0
        assert np.all(np.diff(run.state_stamp_s) > 0.0)
        assert np.any(run.command_velocity[:, j] == run.config["velocity_rad_s"])


def test_the_batch_recovers_the_known_table_within_5_percent_and_flags_what_it_cannot_reach(batch_runs):
    runs, _ = batch_runs
    points = [estimate_or_flag(run, MODEL) for run in runs]
    assert {(p.joint, p.commanded_rad_s) for p in points if not p.accepted} == UNREACHABLE
    for p in points:
        if p.accepted:
            assert p.reached_rad_s == pytest.approx(p.commanded_rad_s, abs=0.05 * abs(p.commanded_rad_s) + 2e-3)
            assert p.torque_nm == pytest.approx(truth(p.joint, p.reached_rad_s), rel=0.05), p


@pytest.mark.parametrize("engine", ENGINES)
def test_a_joints_runs_do_not_depend_on_the_other_joints_in_the_batch(batch_runs, engine):
    runs, _ = batch_runs
    alone = run_protocol_batch(simulated_plant(seed=3, friction=KNOWN), ["E1"], {"E1": GRID["E1"]}, seed=3,
                               engine=engine, **OPTIONS)
    together = [r for r in runs if r.config["joint"] == "E1"]
    assert [r.name for r in alone] == [r.name for r in together]
    for a, b in zip(alone, together):
        for name in ("state_stamp_s", "position", "velocity", "applied_torque", "command_velocity"):
            np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=0.0, atol=1e-12, err_msg=name)


def test_bad_options_are_refused_before_anything_runs():
    plant = simulated_plant(seed=0)
    with pytest.raises(IdentifyError, match="warmup_s must be finite"):
        run_protocol_batch(plant, ["S1"], warmup_s=-1.0)
    with pytest.raises(IdentifyError, match="too small to run at 9.0 rad/s"):
        run_protocol_batch(plant, ["S2"], {"S2": [9.0]}, warmup_s=0.0)


def test_the_cli_runs_the_batch_by_default_and_the_sequential_protocol_on_request(tmp_path, capsys):
    common = ["identify", "friction", "--simulate", "--joints", "W1", "--velocities", "0.2,1.0", "--warmup-s",
              "0.2", "--max-run-s", "0.6"]
    assert main([*common, "--out", str(tmp_path / "batch.yaml")]) == 0
    assert main([*common, "--out", str(tmp_path / "seq.yaml"), "--sequential"]) == 0
    batch, sequential = (FrictionTable.load(tmp_path / name).joints[4] for name in ("batch.yaml", "seq.yaml"))
    np.testing.assert_allclose(batch.velocity, sequential.velocity, rtol=0.02)
    np.testing.assert_allclose(batch.torque, sequential.torque, rtol=0.02)
    report = (tmp_path / "batch.report.yaml").read_text()
    assert report.index("p0.200") < report.index("n0.200") < report.index("p1.000")   # the plan's order
