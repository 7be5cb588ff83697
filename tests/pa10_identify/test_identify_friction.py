"""Friction identification (thesis 4.3.2): steps 3-9 on synthetic runs, the round trip on the
simulated arm (its other plant effects on), bags in and out, and the refusals."""
import dataclasses

import numpy as np
import pytest

from pa10_bags import BagError, BagWriter, schema
from pa10_dynamics import JOINT_NAMES, FrictionTable, PA10Model
from pa10_identify import (
    IdentifyError,
    commanded_velocity,
    constant_velocity_part,
    estimate_or_flag,
    estimate_point,
    friction_run,
    friction_table,
    joint_command_velocity,
    run_from_bag,
    run_joint,
    run_protocol,
    save_table,
    simulated_plant,
    thesis_grid,
    write_bag,
)

pytestmark = pytest.mark.parallel

MODEL = PA10Model()
# A known table unlike the shipped one: every joint's friction scaled by its own factor.
KNOWN = FrictionTable.default().scaled([1.2, 0.9, 0.8, 1.1, 1.0, 1.3])
TEST_GRID = {"S1": [0.02, 0.1, 0.5, 1.0, 1.2], "E1": [0.02, 0.1, 0.5, 1.5, 2.2]}
UNREACHABLE = {"S1": [1.2], "E1": [2.2]}  # above the servo's rated velocity (1 and 2 rad/s, Table 8.2)


def friction_at(table, joint, velocity):
    v = np.zeros(6)
    v[JOINT_NAMES.index(joint)] = velocity
    return table(v)[JOINT_NAMES.index(joint)]


def synthetic_run(joint="S1", command=0.2, reached=None, n=2000, torque=5.0, noise=0.0, ramp=False,
                  seed=0, with_command=True):
    """A run at rest for 100 samples, then at `reached` (or a ramp), then at rest; the applied
    torque is `torque` + the model's gravity + noise while moving."""
    j = JOINT_NAMES.index(joint)
    rng = np.random.default_rng(seed)
    reached = command if reached is None else reached
    t = np.arange(n) * 0.002
    velocity = np.zeros((n, 6))
    moving = slice(100, n - 100)
    profile = np.linspace(0.0, 2 * reached, n - 200) if ramp else np.full(n - 200, reached)
    velocity[moving, j] = profile
    position = np.zeros((n, 6))
    position[:, j] = np.cumsum(velocity[:, j]) * 0.002 - 0.5 * reached * (n - 200) * 0.002
    applied = np.array([MODEL.gravity(q) for q in position])
    applied[moving, j] += torque + noise * rng.standard_normal(n - 200)
    cmd = np.zeros(n)
    cmd[moving] = command
    return friction_run("synthetic", joint, command, t, position, velocity, applied,
                        cmd if with_command else None)


# --- steps 3-9 on synthetic runs -------------------------------------------------------------

def test_thesis_grid_matches_footnote_3():
    s1, e1, e2, w1 = (thesis_grid(j) for j in ("S1", "E1", "E2", "W1"))
    assert s1.size == 18 + 10 + 16 + 6 and s1[0] == 0.01 and s1[-1] == 1.5
    assert np.allclose(s1[:3], [0.01, 0.015, 0.02]) and np.allclose(s1[18:20], [0.10, 0.11])
    assert e1[-1] == 2.4 and e1.size == 44 + 15 and e2[-1] == 5.6 and w1[-1] == 4.6
    assert np.all(np.diff(e2) > 0)
    with pytest.raises(IdentifyError, match="unknown joint 'X1'; valid: S1, S2"):
        thesis_grid("X1")


def test_steps_3_to_9_recover_a_known_torque_under_gravity():
    run = synthetic_run("S2", command=0.3, torque=10.0, noise=2.0)
    point = estimate_point(run, MODEL)
    assert point.accepted and point.reason == ""
    assert point.reached_rad_s == pytest.approx(0.3, abs=1e-9)
    assert point.torque_nm == pytest.approx(10.0, abs=0.2)  # gravity subtracted, noise averaged
    # step 3 keeps the 1800 moving samples less the 50 ms smoothing edge (< 13 samples a side);
    # step 6 then drops 10 % of them at each end
    part = constant_velocity_part(run)
    n = part.stop - part.start
    assert 1800 - 2 * 13 <= n <= 1800
    assert point.samples == n - 2 * int(0.1 * n)


def test_constant_part_skips_rest_and_the_commanded_phase_bounds_it():
    run = synthetic_run(command=0.2)
    part = constant_velocity_part(run)
    assert part.start >= 100 and part.stop <= run.state_stamp_s.size - 100
    assert part.stop - part.start > 1700


def test_step_4_flags_a_run_that_misses_the_command():
    point = estimate_point(synthetic_run(command=1.2, reached=1.0), MODEL)
    assert not point.accepted
    assert "misses the command 1.2 rad/s by more than 0.05 rad/s" in point.reason
    assert estimate_point(synthetic_run(command=1.2, reached=1.16), MODEL).accepted


def test_a_torque_helping_the_motion_is_flagged():
    point = estimate_point(synthetic_run(command=0.2, torque=-1.0), MODEL)
    assert not point.accepted and "does not oppose the motion" in point.reason


@pytest.mark.parametrize("kwargs, message", [
    ({"ramp": True}, "never reaches a constant velocity: it drifts"),
    ({"reached": 0.0}, "never reaches a constant velocity in the commanded direction"),
    ({"reached": -0.2}, "never reaches a constant velocity in the commanded direction"),
    ({"n": 300}, "never reaches a constant velocity: it stays within"),
])
def test_runs_without_a_constant_velocity_are_refused(kwargs, message):
    with pytest.raises(IdentifyError, match=message):
        estimate_point(synthetic_run(**kwargs), MODEL)


def test_bad_arrays_are_refused():
    run = synthetic_run()
    broken = dataclasses.replace(run, velocity=np.where(np.arange(run.state_stamp_s.size)[:, None] == 5, np.nan,
                                                         run.velocity))
    with pytest.raises(IdentifyError, match="velocity must be finite"):
        estimate_point(broken, MODEL)
    standing = friction_run(run.name, run_joint(run), 0.0, run.state_stamp_s, run.position, run.velocity,
                            run.applied_torque, None)
    with pytest.raises(IdentifyError, match="commanded velocity must be finite and nonzero, got 0.0"):
        estimate_point(standing, MODEL)


def test_table_needs_two_points_and_keeps_the_prior_elsewhere():
    points = [estimate_point(synthetic_run("E2", c, torque=np.sign(c) * (abs(c) + 0.5), seed=i), MODEL)
              for i, c in enumerate([0.2, -0.2, 0.5])]
    table = friction_table(points, KNOWN)
    e2 = table.joints[3]
    assert np.allclose(e2.velocity, [-0.2, 0.2, 0.5]) and np.allclose(e2.torque, [-0.7, 0.7, 1.0], atol=1e-6)
    assert e2.static_positive == pytest.approx(0.7) and e2.static_negative == pytest.approx(-0.7)
    assert np.array_equal(table.joints[0].torque, KNOWN.joints[0].torque)
    with pytest.raises(IdentifyError, match="only 1 accepted point"):
        friction_table(points[:1], KNOWN)


# --- the round trip on the simulated arm -----------------------------------------------------

@pytest.fixture(scope="module")
def protocol(tmp_path_factory):
    plant = simulated_plant(seed=3, friction=KNOWN)
    runs = run_protocol(plant, ["S1", "E1"], TEST_GRID, warmup_s=0.4, max_run_s=0.8)
    points = [estimate_point(run, MODEL) for run in runs]
    return plant, runs, points


def test_the_plant_keeps_its_other_effects_and_the_known_friction(protocol):
    plant, _, _ = protocol
    assert set(plant.config.active_effects()) == {"payload", "parameter_errors", "compliance", "torque_noise",
                                                 "velocity_noise", "encoder_quantisation"}
    assert np.array_equal(plant.true_model.friction_table.joints[0].torque, KNOWN.joints[0].torque)


def test_round_trip_recovers_the_table_within_5_percent(protocol):
    _, runs, points = protocol
    assert len(runs) == 2 * (len(TEST_GRID["S1"]) + len(TEST_GRID["E1"]))
    for point in points:
        if abs(point.commanded_rad_s) in UNREACHABLE[point.joint]:
            continue
        assert point.accepted, point
        assert point.reached_rad_s == pytest.approx(point.commanded_rad_s, abs=0.05 * abs(point.commanded_rad_s) + 2e-3)
        truth = friction_at(KNOWN, point.joint, point.reached_rad_s)
        assert point.torque_nm == pytest.approx(truth, rel=0.05), point


def test_velocities_the_joint_cannot_reach_are_flagged(protocol):
    _, _, points = protocol
    flagged = {(p.joint, p.commanded_rad_s) for p in points if not p.accepted}
    assert flagged == {("S1", 1.2), ("S1", -1.2), ("E1", 2.2), ("E1", -2.2)}


def test_the_saved_table_loads_with_reached_velocities_and_samples(protocol, tmp_path):
    _, _, points = protocol
    table = friction_table(points, KNOWN)
    report = save_table(tmp_path / "friction.yaml", table, points)
    loaded = FrictionTable.load(tmp_path / "friction.yaml")
    s1 = loaded.joints[0]
    accepted = sorted(p.reached_rad_s for p in points if p.joint == "S1" and p.accepted)
    assert np.allclose(s1.velocity, accepted)
    assert s1.samples is not None and np.all(s1.samples > 100)
    assert s1.static_positive == pytest.approx(s1.torque[s1.velocity > 0][0])
    assert np.array_equal(loaded.joints[3].torque, KNOWN.joints[3].torque)  # E2 not identified
    text = (tmp_path / "friction.yaml").read_text()
    assert "S1 +1.200 rad/s: mean velocity" in text and "16 of 20 runs accepted" in text
    assert "accepted: false" in report.read_text()


def test_bags_round_trip_to_the_same_point(protocol, tmp_path):
    _, runs, _points = protocol
    write_bag(tmp_path / "run", runs[2], {"seed": 3})
    back = run_from_bag(tmp_path / "run")
    assert run_joint(back) == run_joint(runs[2]) and commanded_velocity(back) == commanded_velocity(runs[2])
    assert np.allclose(joint_command_velocity(back), joint_command_velocity(runs[2]))
    assert estimate_point(back, MODEL) == estimate_point(runs[2], MODEL)


# --- bags that cannot be used -----------------------------------------------------------------

def _bag(path, *, effort=True, command=True, config=None):
    run = synthetic_run("E1", 0.2)
    stamps = np.round(run.state_stamp_s * 1e9).astype(np.int64)
    with BagWriter(path) as bag:
        if config is not None:
            bag.write_config(config, 0)
        bag.add_topic("/pa10/joint_states", "sensor_msgs/msg/JointState")
        bag.add_topic("/pa10/command", "sensor_msgs/msg/JointState")
        states = schema.joint_state_batch(stamps, JOINT_NAMES, run.position, run.velocity,
                                          run.applied_torque if effort else None)
        cmd = np.zeros((stamps.size, 6))
        cmd[:, 2] = joint_command_velocity(run)
        commands = schema.joint_state_batch(stamps, JOINT_NAMES, effort=cmd) if not command else \
            schema.joint_state_batch(stamps, JOINT_NAMES, velocity=cmd)
        for k, t in enumerate(stamps.tolist()):
            bag.write("/pa10/joint_states", states[k], t)
            bag.write("/pa10/command", commands[k], t)
    return path


def test_a_bag_with_only_the_command_velocity_is_read(tmp_path):
    run = run_from_bag(_bag(tmp_path / "b"))
    assert run_joint(run) == "E1" and commanded_velocity(run) == 0.2
    assert estimate_point(run, MODEL).torque_nm == pytest.approx(5.0, abs=1e-6)


def test_a_bag_with_the_velocity_in_its_configuration_is_read(tmp_path):
    run = run_from_bag(_bag(tmp_path / "b", command=False, config={"joint": "E1", "velocity_rad_s": 0.2}))
    assert run.command_velocity is None and commanded_velocity(run) == 0.2
    assert estimate_point(run, MODEL).accepted


def test_bag_missing_the_joint_states_is_refused(tmp_path):
    with BagWriter(tmp_path / "b") as bag:
        bag.write_message("/clock", schema.clock(0), 0)
    with pytest.raises(BagError, match=r"missing topic /pa10/joint_states"):
        run_from_bag(tmp_path / "b")


def test_bag_without_effort_is_refused(tmp_path):
    with pytest.raises(IdentifyError, match="must carry position, velocity and effort"):
        run_from_bag(_bag(tmp_path / "b", effort=False))


def test_bag_without_any_commanded_velocity_is_refused(tmp_path):
    with pytest.raises(IdentifyError, match="no commanded velocity: /pa10/command carries no velocity"):
        run_from_bag(_bag(tmp_path / "b", command=False))


def test_bag_that_never_reaches_a_constant_velocity_is_refused(tmp_path):
    path = _bag(tmp_path / "b", command=False, config={"joint": "E1", "velocity_rad_s": -0.2})
    with pytest.raises(IdentifyError, match="never reaches a constant velocity in the commanded direction"):
        estimate_point(run_from_bag(path), MODEL)


def test_protocol_options_are_checked():
    plant = simulated_plant(seed=0)
    with pytest.raises(IdentifyError, match="warmup_s must be finite"):
        run_protocol(plant, ["S1"], warmup_s=-1.0)
    with pytest.raises(IdentifyError, match="velocities must be finite and > 0"):
        run_protocol(plant, ["S1"], {"S1": [0.1, -0.2]}, warmup_s=0.0)
    with pytest.raises(IdentifyError, match="too small to run at 9.0 rad/s"):
        run_protocol(plant, ["S2"], {"S2": [9.0]}, warmup_s=0.0)


def test_a_protocol_run_without_a_constant_part_is_flagged_not_fatal():
    point = estimate_or_flag(synthetic_run(ramp=True), MODEL)
    assert not point.accepted and point.samples == 0 and np.isnan(point.torque_nm)
    assert "never reaches a constant velocity" in point.reason
    assert point.reached_rad_s == pytest.approx(0.2, rel=0.01)  # the ramp's mean
    assert estimate_or_flag(synthetic_run(), MODEL) == estimate_point(synthetic_run(), MODEL)
