"""The whole graph as separate processes: determinism, campaign equality, switching, a killed node.

Each run starts six processes (recorder, controller, base sensors, platform emulator and bridge,
arm simulator) on this test run's ROS domain (tests/conftest.py) and records a bag.
"""
import os
import re
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from pa10_bags import read_bag
from pa10_bringup.orchestrator import PER_STATE_TOPICS, run_graph_experiment
from pa10_lab.config import CLOCK_EVERY, EMULATOR_LEAD_PERIODS
from pa10_lab.lab import ExperimentConfig, run_in_process
from pa10_metrics.run import analyze_run, run_data_from_bag

CONFIG = ExperimentConfig(controller="grv_frc_PD_s_acc", arm="sine", platform="sin_r0p2", duration_s=1.5, seed=3)
COMPARED = ("/pa10/joint_states", "/pa10/command", "/pa10/reference", "/base/imu", "/platform/motion")
# The platform side leads the arm in lockstep (the emulator's `lead`): its topics also hold the
# motions, and the base sensors' readings, of t_N+1 .. t_N+lead.
LEADING = ("/base/imu", "/platform/motion")


def expected_count(topic):
    return CONFIG.steps + 1 + (EMULATOR_LEAD_PERIODS if topic in LEADING else 0)


class AfterFirstState:
    """on_running hook: calls `action(group)` once, `delay_s` (wall) after the controller's first
    cycle (in its log, or in its composed process's: `log`)."""

    def __init__(self, action, delay_s, log="pa10_controller.log"):
        self.action, self.delay_s, self.first, self.done, self.log = action, delay_s, None, False, log

    def __call__(self, group, elapsed):
        if self.done:
            return
        if self.first is None:
            if "running " in (group.log_dir / self.log).read_text():
                self.first = elapsed
            return
        if elapsed - self.first >= self.delay_s:
            self.done = True
            self.action(group)


def param_set(name, value, group):
    """`pa10 param set` on the running controller, as a user would type it (in the run's own
    ROS domain: the group's environment)."""
    return subprocess.run([sys.executable, "-m", "pa10_bringup.cli", "param", "set", "/pa10/pa10_controller",
                           name, value], capture_output=True, text=True, timeout=60, env=group.env)


@pytest.fixture(scope="module")
def two_runs(isolated_pair):
    """The two `pa10 experiment` runs of tests/conftest.py, started together (isolated: a ROS domain each)."""
    assert isolated_pair.config == CONFIG
    for run in isolated_pair.runs:
        assert run.ok, run.stdout[-3000:] + run.stderr[-3000:]
    return isolated_pair.runs


def test_every_state_is_answered_and_recorded(two_runs):
    outcome = two_runs[0]
    for topic in PER_STATE_TOPICS:
        assert outcome.counts[topic] == expected_count(topic), topic
    assert outcome.counts["/clock"] == CONFIG.steps // CLOCK_EVERY + 1   # /clock every CLOCK_EVERY steps
    assert read_bag(outcome.bag).config["controller"] == "grv_frc_PD_s_acc"


def _by_stamp(bag, topic):
    """The messages of a topic, one per header stamp (a /clock tick the sim had to send again,
    see pa10_sim CLOCK_RESEND_S, may repeat a message with identical content)."""
    from pa10_bags.schema import leading_stamp_ns

    out = {}
    for data in bag.raw(topic):
        out.setdefault(leading_stamp_ns(data), data)
    return out


def test_two_runs_with_one_seed_record_identical_data(two_runs):
    """Across processes, domains and layouts (the pair: a process per node, and one process)."""
    first, second = (read_bag(o.bag) for o in two_runs)
    for topic in COMPARED:
        a, b = _by_stamp(first, topic), _by_stamp(second, topic)
        assert len(a) == expected_count(topic), topic
        assert a == b, f"{topic} differs between two runs of one seed"


def test_a_campaign_run_gives_the_numbers_of_the_graph_run(two_runs):
    graph = analyze_run(run_data_from_bag(two_runs[0].bag))
    campaign = analyze_run(run_in_process(CONFIG))
    for g, c in zip(graph, campaign):
        assert (g.joint, g.controller, g.platform) == (c.joint, c.controller, c.platform)
        assert c.wmise == pytest.approx(g.wmise, rel=1e-9)
        assert c.wmcnr == pytest.approx(g.wmcnr, rel=1e-6)


def test_a_refused_parameter_leaves_the_running_law_and_a_valid_one_switches_it(tmp_path):
    """One run, two `pa10 param set` as a user would type them: a bad law name (refused, naming
    it), then a valid one (switched, without a torque jump). Every command before the switch's
    cycle equals the unswitched in-process run's: the refusal left the running law untouched.
    Composed (one process, the fastest start-up): the controller node and its parameter callbacks
    are the same in every layout; tests/ros2_cli/test_graph_tools.py sets the parameter of a
    process per node with the real `ros2 param set`."""
    answers = {}

    def refuse_then_switch(group):
        answers["bad"] = param_set("controller", "no_such_law", group)
        answers["good"] = param_set("controller", "W-B_FULL_adap", group)

    config = ExperimentConfig(controller="grv_frc_PD", arm="sine", platform="sin_r2p0", duration_s=10.0, seed=1)
    outcome = run_graph_experiment(config, tmp_path / "switch", log=lambda *_: None, compose="all",
                                   on_running=AfterFirstState(refuse_then_switch, 0.5, log="pa10_lab.log"))
    assert "good" in answers, "the run ended before the switch"
    assert answers["bad"].returncode != 0 and "no_such_law" in answers["bad"].stdout + answers["bad"].stderr
    assert answers["good"].returncode == 0, answers["good"].stdout + answers["good"].stderr
    assert outcome.ok, outcome.problems
    log = (tmp_path / "switch.logs" / "pa10_lab.log").read_text()
    (switched_at,) = re.findall(r"grv_frc_PD -> W-B_FULL_adap at t = ([0-9.]+) s", log)
    run, unswitched = run_data_from_bag(outcome.bag), run_in_process(config)
    before = run.command_stamp_s < float(switched_at) - 1e-6
    assert before.sum() > 100  # the refusal came first, on a running law
    np.testing.assert_allclose(run.command_torque[before], unswitched.command_torque[before], rtol=1e-9, atol=1e-9)
    # the law changed (the adaptive estimate moves the gravity in use) without a torque jump: no
    # cycle-to-cycle step larger than twice the largest of the same run without a switch
    assert np.abs(run.gravity_estimate[-1] - run.gravity_estimate[0]).max() > 1e-3
    step = np.abs(np.diff(run.command_torque, axis=0)).max(axis=0)
    usual = np.abs(np.diff(unswitched.command_torque, axis=0)).max(axis=0)
    assert np.all(step <= 2.0 * usual + 0.5), f"torque jump at the switch: {step} against {usual}"


def test_a_killed_controller_leaves_the_arm_on_its_safe_command_and_fails_the_run(tmp_path):
    kill = AfterFirstState(lambda group: os.kill(group.processes["pa10_controller"].pid, signal.SIGKILL), 1.0)

    config = ExperimentConfig(controller="grv_frc_PD", arm="sine", platform="zero", duration_s=30.0, seed=0)
    outcome = run_graph_experiment(config, tmp_path / "killed", log=lambda *_: None, on_running=kill)
    assert not outcome.ok
    assert any("pa10_controller died" in p for p in outcome.problems)
    sim_log = (tmp_path / "killed.logs" / "pa10_sim.log").read_text()
    assert "safe command" in sim_log
    bag = read_bag(outcome.bag)  # closed properly although the run failed
    assert bag.message_counts["/pa10/joint_states"] > bag.message_counts["/pa10/command"]


def test_a_killed_composed_process_fails_the_run_at_once_and_leaves_its_bag_for_recovery(tmp_path, monkeypatch):
    """`--compose all` SIGKILLed (the OOM killer, say): the run fails naming the exit and `pa10 bag
    recover`; nothing waits for a recorder that died with the process (the orchestrator waited out
    its 30 s drain for nothing); the unfinished bag is left as it is, and recover saves it."""
    from pa10_bags import recover_bag
    from pa10_bringup import orchestrator

    drained = []
    monkeypatch.setattr(orchestrator, "wait_drained", lambda *args, **kwargs: drained.append(args))
    kill = AfterFirstState(lambda group: os.kill(group.processes["pa10_lab"].pid, signal.SIGKILL), 4.0,
                           log="pa10_lab.log")
    config = ExperimentConfig(controller="grv_frc_PD", arm="sine", platform="zero", duration_s=30.0, seed=0)
    bag = tmp_path / "killed"
    outcome = run_graph_experiment(config, bag, log=lambda *_: None, on_running=kill, compose="all")
    assert not outcome.ok
    assert any("pa10_lab exited with -9" in p for p in outcome.problems), outcome.problems
    assert any(f"pa10 bag recover {bag}" in p for p in outcome.problems), outcome.problems
    assert drained == []
    assert (bag / "killed_0.mcap").exists() and not (bag / "metadata.yaml").exists()
    report = recover_bag(bag)
    assert report.message_counts["/pa10/joint_states"] > 100


def test_a_real_time_run_tracks_as_the_lockstep_run_does(tmp_path):
    """--realtime: wall-clock 500 Hz, the newest IMU sample, the platform side ahead; the arm tracks
    the sine as in lockstep (late commands only hold the previous one for a cycle). The graph
    composed in one process (--compose all), as the README advises for real time on 2 cores: as
    separate processes the platform side falls behind here (half the states without a recent IMU
    sample, 2026-12-17), composed it keeps up (1498 of 1501 answered, the lockstep WMISE)."""
    config = ExperimentConfig(controller="grv_frc_PD_s_acc", arm="sine", platform="sin_r0p2", duration_s=3.0, seed=1)
    states = config.steps + 1
    outcome = run_graph_experiment(config, tmp_path / "rt", realtime=True, log=lambda *_: None, compose="all")
    assert outcome.ok, outcome.problems
    counters = outcome.sim  # the sim's final counters, read from its log (orchestrator.sim_counters)
    assert counters["cycles"] == states and "loop_latency_p50_us" in counters   # every tick, accounted
    graph = analyze_run(run_data_from_bag(outcome.bag))
    # The comparison holds for a machine that kept the 500 Hz. Ticks on the safe hold (no command
    # for 3 periods: the arm stops while the reference goes on) are the sim doing its job, and more
    # than 5 of them (10 ms) cost as much tracking as the law's whole error; so do a twentieth of
    # the states answered without the law (the controller's safe command: no reference; the
    # platform side fell behind) and states the recorder could not keep. The run says so in its
    # counters and in the analysis' completeness; the check is then skipped, naming them (on a
    # loaded machine, CI included). Late answers are not a reason: a late command holds the
    # previous one for a cycle, which is what this test checks the tracking against.
    on_hold, late = counters["missing_commands"], counters["late_answers"]
    unseen, lost = states - graph[0].samples, states - outcome.counts["/pa10/joint_states"]
    if on_hold > 5 or unseen > 0.05 * states or lost:
        assert not graph[0].complete or not (unseen or lost), "a run with states missing must be flagged"
        pytest.skip(f"the machine did not hold 500 Hz: {on_hold} ticks on the safe hold, {unseen} states "
                    f"answered without the law and {lost} not recorded, of {states} ({late} answered late; "
                    f"counted by the sim, the recorder and the analysis, as they must be)")
    assert outcome.counts["/pa10/command"] >= 0.9 * states
    lockstep = analyze_run(run_in_process(config))
    for g, c in zip(graph, lockstep):
        assert c.wmise / 3 < g.wmise < 3 * c.wmise, f"{g.joint}: sim counters {counters}"


def _assert_composed_like_separate(separate_bag, composed_bag, counts, compose):
    """A composed run's bag and logs against the process-per-node run's bag: the same messages."""
    process = {"arm": "pa10_arm", "sides": "pa10_arm", "all": "pa10_lab"}[compose]
    logs = Path(f"{composed_bag}.logs")
    document = yaml.safe_load((logs / f"{process}.composition.yaml").read_text())
    assert ("recorder" in document) == (compose == "all")
    assert (logs / "recorder.log").exists() == (compose != "all")
    for topic in PER_STATE_TOPICS:
        assert counts[topic] == expected_count(topic), topic
    separate, composed = read_bag(separate_bag), read_bag(composed_bag)
    for topic in COMPARED:
        assert _by_stamp(composed, topic) == _by_stamp(separate, topic), f"{topic} differs when composed"
    assert list(composed.raw("/pa10/markers")) == list(separate.raw("/pa10/markers"))
    assert composed.message_counts["/pa10/markers"] == CONFIG.steps // 20 + 1
    assert {k: v for k, v in composed.config.items() if k != "graph"} == {
        k: v for k, v in separate.config.items() if k != "graph"}  # (each run has a ROS domain of its own)


def test_the_whole_graph_composed_records_the_messages_of_separate_processes(two_runs):
    """The pair's second run, --compose all: every node in one process (one executor), which
    records the graph itself (its messages to the bag in memory, no recorder process): the same
    messages as the pair's process-per-node run, the bag as complete, the same configuration.
    The README's composed launch (a recorder of its own) is tests/ros2_cli/test_launch.py's."""
    separate, composed = two_runs
    _assert_composed_like_separate(separate.bag, composed.bag, composed.counts, "all")


@pytest.mark.parametrize("compose", ["arm", "sides"])
def test_a_composed_graph_records_the_messages_of_separate_processes(two_runs, tmp_path, compose):
    """--compose arm|sides: the nodes of the arm side (sim and controller), and of the platform
    side, in one process (one executor) each: the same messages, so the numbers of the campaign
    (pa10_bringup.graph.processes); `all` is the pair's second run (above)."""
    outcome = run_graph_experiment(CONFIG, tmp_path / compose, log=lambda *_: None, compose=compose)
    assert outcome.ok, outcome.problems
    _assert_composed_like_separate(two_runs[0].bag, outcome.bag, outcome.counts, compose)
    # --overwrite may replace a composed run's bag and its logs (composition files included)
    from pa10_bags import remove_bag

    assert remove_bag(outcome.bag) and not outcome.bag.exists()
    assert not (tmp_path / f"{compose}.logs").exists()


def test_the_viz_node_draws_every_20th_state_and_publishes_the_urdf_once(two_runs):
    from pa10_bags.schema import deserialize

    bag = read_bag(two_runs[0].bag)
    assert bag.message_counts["/pa10/markers"] == CONFIG.steps // 20 + 1
    (description,) = list(bag.raw("/robot_description"))
    assert "<robot " in deserialize(description, "std_msgs/msg/String").data
    first = deserialize(next(iter(bag.raw("/pa10/markers"))), "visualization_msgs/msg/MarkerArray")
    from pa10_description import arm_markers

    assert {m.header.frame_id for m in first.markers} == {"world"}
    assert len(first.markers) == len(arm_markers([0.0] * 6))
