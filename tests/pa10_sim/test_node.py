"""The pa10_sim node in lockstep and realtime, with a fake controller and a fake platform in
one process (one rclpy context per test, cleaned up)."""
import time

import numpy as np
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState

from pa10_dynamics import PA10Model
from pa10_sim.node import ArmSimNode, command_from_message
from pa10_sim.plant import PlantError

pytestmark = pytest.mark.timeout(60)


def run_graph(fakes, params, controller=None, platform=True, wall_limit=20.0,
              fake_platform=True, platform_lead_ns=0):
    """Run the sim (namespace /pa10) with fakes until it finishes; returns (sim, controller)."""
    context = rclpy.Context()
    rclpy.init(context=context)
    nodes = []
    try:
        overrides = [Parameter(name, value=value) for name, value in params.items()]
        overrides.append(Parameter("platform", value=platform))
        sim = ArmSimNode(context=context, namespace="/pa10", parameter_overrides=overrides)
        nodes.append(sim)
        fake = fakes.FakeController(context, **(controller or {"gravity_model": PA10Model()}))
        nodes.append(fake)
        if platform and fake_platform:
            nodes.append(fakes.FakePlatform(context, lead_ns=platform_lead_ns))
        executor = SingleThreadedExecutor(context=context)
        for node in nodes:
            executor.add_node(node)
        start = time.monotonic()
        while not sim.finished and time.monotonic() - start < wall_limit:
            executor.spin_once(timeout_sec=0.05)
        executor.shutdown()
        return sim, fake
    finally:
        for node in nodes:
            node.destroy_node()
        rclpy.shutdown(context=context)


def test_lockstep_publishes_every_state_once_and_finishes(fakes):
    # the uncalibrated plant: on the calibrated one W1's breakaway torque (1.8x the table) holds
    # that joint against the fake PD's small pull for the whole 0.1 s
    sim, controller = run_graph(fakes, {"duration": 0.1, "seed": 1, "plant_file": "uncalibrated"})
    assert sim.finished and sim.exit_code == 0
    stamps = [sec * 10**9 + ns for sec, ns, *_ in controller.states]
    assert stamps == [k * 2_000_000 for k in range(51)]  # t_0 .. t_50, each exactly once
    assert sim.counters["cycles"] == 51
    assert sim.counters["missing_commands"] == sim.counters["bad_commands"] == 0
    assert sim.counters["stale_messages"] == 0
    # the PD controller pulls every joint towards 0.1 rad
    assert np.all(np.array(controller.states[-1][2]) > 0.0)


def test_lockstep_is_deterministic_for_a_seed(fakes):
    first = run_graph(fakes, {"duration": 0.06, "seed": 5})[1].states
    second = run_graph(fakes, {"duration": 0.06, "seed": 5})[1].states
    other = run_graph(fakes, {"duration": 0.06, "seed": 6})[1].states
    assert first == second
    assert first != other
    # and the arm feels the platform: the same run on a fixed base differs
    fixed = run_graph(fakes, {"duration": 0.06, "seed": 5}, platform=False)[1].states
    assert [s[:2] for s in fixed] == [s[:2] for s in first] and fixed != first


def test_missing_platform_motion_fails_the_run(fakes):
    sim, controller = run_graph(fakes, {"duration": 0.1, "startup_timeout": 0.1,
                                        "platform_timeout": 0.05}, fake_platform=False)
    assert sim.finished and sim.exit_code == 1
    # the state t_0 goes out with /clock t_0, but no step is integrated without its platform motion
    assert len(controller.states) <= 1 and sim.loop.index == 0


def test_a_platform_leading_by_one_cycle_gives_the_same_run(fakes):
    """The emulator's lead: motion(t_k+1) arrives during cycle k and waits for its cycle."""
    params = {"duration": 0.06, "seed": 5}
    plain = run_graph(fakes, params)
    leading = run_graph(fakes, params, platform_lead_ns=2_000_000)
    assert leading[0].exit_code == 0 and leading[0].counters["stale_messages"] == 0
    assert leading[1].states == plain[1].states and len(plain[1].states) == 31


def test_a_coarser_clock_with_a_leading_platform_gives_the_same_run(fakes):
    """clock_every = 5: /clock every 10 ms; nodes pair by stamp, so the states do not change."""
    params = {"duration": 0.06, "seed": 5}
    plain = run_graph(fakes, params)
    coarse = run_graph(fakes, {**params, "clock_every": 5}, platform_lead_ns=10_000_000)
    assert coarse[0].exit_code == 0 and coarse[0].counters["stale_messages"] == 0
    assert coarse[1].states == plain[1].states
    assert coarse[1].clock_stamps == [k * 10_000_000 for k in range(7)]


def test_missing_commands_time_out_to_the_safe_command_and_are_counted(fakes):
    q0 = [0.0, 0.6, 0.8, 0.0, 0.5, 0.0]
    sim, controller = run_graph(
        fakes, {"duration": 0.02, "command_timeout": 0.02, "initial_position": q0, "plant.clean": True},
        controller={"answer": False}, platform=False)
    assert sim.exit_code == 0
    assert sim.counters["missing_commands"] == 11 == len(controller.states)
    # hold (zero velocity through the servo loop): the loaded arm barely moves in 20 ms
    assert np.abs(np.array(controller.states[-1][2]) - q0).max() < 1e-3


def test_malformed_commands_are_dropped_counted_and_never_applied(fakes):
    sim, controller = run_graph(fakes, {"duration": 0.04, "plant.clean": True},
                                controller={"gravity_model": PA10Model(), "bad_every": 2})
    assert sim.counters["bad_commands"] == 10 and sim.counters["missing_commands"] == 0
    for _, _, position, velocity, effort in controller.states:
        assert np.all(np.isfinite(position + velocity + effort))


def test_command_bytes_that_do_not_decode_are_counted_and_change_nothing(fakes):
    params = {"duration": 0.04, "plant.clean": True}
    clean, reference = run_graph(fakes, params)
    sim, controller = run_graph(fakes, params, controller={"gravity_model": PA10Model(), "garbage_every": 3})
    assert sim.exit_code == 0 and sim.counters["bad_commands"] == 7  # states 3, 6, ..., 21 of 21
    assert sim.counters["missing_commands"] == sim.counters["stale_messages"] == 0
    assert controller.states == reference.states  # the good answer that followed was applied


def test_velocity_mode_commands_reach_the_servo_loop(fakes):
    sim, controller = run_graph(fakes, {"duration": 0.3, "plant.clean": True},
                                controller={"velocity_mode": True}, platform=False)
    velocity = np.array(controller.states[-1][3])
    np.testing.assert_allclose(velocity, 0.3, atol=0.02)


def test_realtime_mode_runs_on_the_wall_clock_with_the_latest_command(fakes):
    start = time.monotonic()
    sim, controller = run_graph(fakes, {"mode": "realtime", "duration": 0.2, "plant.clean": True},
                                platform=False)
    assert sim.exit_code == 0 and sim.counters["cycles"] == 101
    assert len(controller.states) >= 95  # the last states may still be in flight at the end
    assert time.monotonic() - start > 0.2  # paced by the wall clock
    # every answered state's loop latency is measured; the counters add up
    assert len(sim.loop.loop_latencies_s) >= 95 and all(0.0 < x < 1.0 for x in sim.loop.loop_latencies_s)
    assert 0 < sim.counters["loop_latency_p50_us"] <= sim.counters["loop_latency_p99_us"] <= sim.counters[
        "loop_latency_max_us"]
    assert sim.counters["deadline_misses"] == sim.counters["late_answers"] + sim.counters["overruns"]


def test_realtime_mode_steps_on_the_motion_of_each_tick(fakes):
    """A leading platform's motions wait for their tick; none is used before its time."""
    sim, _ = run_graph(fakes, {"mode": "realtime", "duration": 0.1, "plant.clean": True, "clock_every": 5},
                       platform_lead_ns=20_000_000)
    assert sim.exit_code == 0 and sim.counters["bad_motion"] == 0
    # the last tick stepped on its own motion, or (a loaded machine) on the newest one before it
    assert 0 < sim.loop._base_ns <= sim.loop.last_index * sim.loop.period_ns
    assert all(stamp > sim.loop._base_ns for stamp in sim.loop._motions)  # what is left is ahead


def test_command_message_contract():
    msg = JointState()
    msg.effort = [1.0] * 6
    assert command_from_message(msg).mode == "torque"
    msg.effort, msg.velocity = [], [0.5] * 6
    assert command_from_message(msg).mode == "velocity"
    msg.velocity = [0.5] * 5
    with pytest.raises(PlantError, match="6 efforts"):
        command_from_message(msg)
    msg.velocity, msg.name = [0.5] * 6, ["a", "b", "c", "d", "e", "f"]
    with pytest.raises(PlantError, match="joint names"):
        command_from_message(msg)
    msg.name, msg.velocity = [], [0.5, 0.5, float("inf"), 0.5, 0.5, 0.5]
    with pytest.raises(PlantError, match="finite"):
        command_from_message(msg)


def test_bad_parameters_are_refused_at_declaration():
    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        for name, value in (("mode", "turbo"), ("safe_command", "brake"),
                            ("initial_position", [0.0] * 5)):
            with pytest.raises(rclpy.exceptions.InvalidParameterValueException):
                ArmSimNode(context=context, parameter_overrides=[Parameter(name, value=value)])
    finally:
        rclpy.shutdown(context=context)


@pytest.mark.parametrize("platform, code", [("false", 0), ("true", 1)])
def test_console_script_exits_with_the_runs_status(platform, code):
    # Alone: no controller (safe commands), and with platform:=true no motion (failure, exit 1).
    import subprocess
    import sys
    script = "import sys; from pa10_sim.node import main; sys.exit(main())"
    result = subprocess.run(
        [sys.executable, "-c", script, "--ros-args", "-p", f"platform:={platform}",
         "-p", "duration:=0.01", "-p", "startup_timeout:=0.1", "-p", "command_timeout:=0.01",
         "-p", "platform_timeout:=0.1"], capture_output=True, text=True, timeout=30)
    assert result.returncode == code, result.stderr
    assert ("run complete" if code == 0 else "within platform_timeout") in result.stderr


def test_use_sim_time_is_refused_at_run_time():
    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        sim = ArmSimNode(context=context, parameter_overrides=[Parameter("use_sim_time", value=True)])
        try:
            assert sim.get_parameter("use_sim_time").value is False  # the sim is the clock
            assert not sim.set_parameters([Parameter("use_sim_time", value=True)])[0].successful
            assert sim.set_parameters([Parameter("command_timeout_periods", value=5)])[0].successful
            assert sim.loop.command_timeout_periods == 5
            assert not sim.set_parameters([Parameter("command_timeout_periods", value=0)])[0].successful
        finally:
            sim.destroy_node()
    finally:
        rclpy.shutdown(context=context)


@pytest.mark.parametrize("args, text", [(["-p", "plaform:=false"], "plaform: unknown parameter of pa10_sim"),
                                        (["-p", "seed:=-1"], "seed"),
                                        (["-p", "startup_subscribers:=[joint_states]"], "TOPIC=COUNT"),
                                        (["-p", "plant_file:=/no/such/plant.yaml"], "neither a preset")])
def test_a_bad_parameter_is_one_line_and_exit_2(args, text):
    import subprocess
    import sys
    script = "import sys; from pa10_sim.node import main; sys.exit(main())"
    result = subprocess.run([sys.executable, "-c", script, "--ros-args", *args], capture_output=True, text=True,
                            timeout=30)
    assert result.returncode == 2, result.stderr
    assert text in result.stderr and len(result.stderr.strip().splitlines()) == 1, result.stderr


@pytest.mark.parametrize("sig", ["SIGINT", "SIGTERM"])
def test_a_signal_ends_a_running_sim_with_status_0(sig):
    import os
    import signal
    import subprocess
    import sys
    script = "import sys; from pa10_sim.node import main; sys.exit(main())"
    process = subprocess.Popen(
        [sys.executable, "-c", script, "--ros-args", "-p", "platform:=false", "-p", "startup_timeout:=0.0",
         "-p", "command_timeout:=0.01"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
        env={**os.environ, "RCUTILS_LOGGING_BUFFERED_STREAM": "0"})
    line = ""
    deadline = time.monotonic() + 20
    while "no command for t" not in line and time.monotonic() < deadline:  # it runs (on safe commands)
        line = process.stdout.readline()
    process.send_signal(getattr(signal, sig))
    output = process.communicate(timeout=20)[0]
    assert process.returncode == 0, output
    assert f"stopped by {sig}" in output and "counters" in output and "Traceback" not in output


def test_the_plant_file_parameter_builds_the_plant_of_that_file(tmp_path):
    from dataclasses import replace

    from pa10_sim.plant import PlantConfig

    fitted = replace(PlantConfig.default(), joint_friction_scale=(1.5, 1.0, 1.0, 2.0, 2.0, 2.0))
    path = tmp_path / "fitted.yaml"
    fitted.save(path)
    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        for overrides, expected in (([Parameter("plant_file", value=str(path))], fitted),
                                    ([Parameter("plant_file", value=str(path)), Parameter("plant.payload", value=False)],
                                     fitted.without("payload")),
                                    ([Parameter("plant_file", value="default")], PlantConfig.default())):
            sim = ArmSimNode(context=context, parameter_overrides=overrides)
            try:
                assert sim.plant.config == expected
            finally:
                sim.destroy_node()
    finally:
        rclpy.shutdown(context=context)
