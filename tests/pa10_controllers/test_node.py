"""The node with a real rclpy executor in-process: lockstep answers, parameter switching and
refusal, watchdog and NaN input. Each test has its own rclpy context (see tests/conftest.py)."""
import math
import os
import time

import numpy as np
import pytest
import rclpy
from geometry_msgs.msg import Vector3Stamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from sensor_msgs.msg import Imu, JointState

from pa10_controllers.node import ControllerNode

NAMES = ["S1", "S2", "E1", "E2", "W1", "W2"]
Q0 = np.array([0.0, 0.5, 0.6, 0.0, 0.3, 0.0])


class Rig:
    """A ControllerNode plus a tester node publishing states / IMU and recording outputs.

    Each rig has its own namespace (the node's /pa10 in production) and IMU topic, so a test
    never hears another test or another package's tests, even on the same ROS_DOMAIN_ID.
    """

    count = 0

    def __init__(self, overrides):
        Rig.count += 1
        ns = f"/pa10_test_{os.getpid()}_{Rig.count}"
        # a long state timeout: a slow, loaded machine must not fire the watchdog mid-test
        # (the watchdog test sets its own)
        overrides = {"imu_topic": f"{ns}/imu", "state_timeout_s": 10.0, **overrides}
        self.namespace = ns
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = ControllerNode(context=self.context, namespace=ns,
                                   parameter_overrides=[Parameter(k, value=v) for k, v in overrides.items()])
        self.tester = rclpy.create_node("tester", namespace=ns, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.executor.add_node(self.tester)
        self.commands, self.references, self.gravity = [], [], []
        self.state_pub = self.tester.create_publisher(JointState, f"{ns}/joint_states", 10)
        self.imu_pub = self.tester.create_publisher(Imu, overrides["imu_topic"], 10)
        self.tester.create_subscription(JointState, f"{ns}/command", self.commands.append, 50)
        self.tester.create_subscription(JointState, f"{ns}/reference", self.references.append, 50)
        self.tester.create_subscription(Vector3Stamped, f"{ns}/gravity_estimate", self.gravity.append, 50)
        self.params = AsyncParameterClient(self.tester, f"{ns}/pa10_controller")
        self.spin_until(lambda: self.state_pub.get_subscription_count() > 0
                        and self.imu_pub.get_subscription_count() > 0
                        and self.tester.count_publishers(f"{ns}/command") > 0
                        and len(self.tester.get_publishers_info_by_topic(f"{ns}/gravity_estimate")) > 0)
        self.spin(0.2)   # let the reverse direction match too

    def spin_until(self, predicate, timeout=5.0):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if predicate():
                return True
            self.executor.spin_once(timeout_sec=0.01)
        return predicate()

    def spin(self, seconds):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.01)

    def publish_state(self, t, q, qd=None):
        msg = JointState()
        msg.header.stamp.sec, msg.header.stamp.nanosec = int(t), int(round((t % 1.0) * 1e9))
        msg.name = NAMES
        msg.position = [float(x) for x in q]
        msg.velocity = [0.0] * 6 if qd is None else [float(x) for x in qd]
        self.state_pub.publish(msg)

    def publish_imu(self, t, specific_force, roll=0.0, pitch=0.0):
        msg = Imu()
        msg.header.stamp.sec, msg.header.stamp.nanosec = int(t), int(round((t % 1.0) * 1e9))
        msg.linear_acceleration.x, msg.linear_acceleration.y, msg.linear_acceleration.z = specific_force
        cr, sr, cp, sp = math.cos(roll / 2), math.sin(roll / 2), math.cos(pitch / 2), math.sin(pitch / 2)
        msg.orientation.x, msg.orientation.y, msg.orientation.z, msg.orientation.w = (
            sr * cp, cr * sp, -sr * sp, cr * cp)
        self.imu_pub.publish(msg)

    def set(self, **values):
        """Set parameters through the parameter service (all at once: one atomic batch)."""
        parameters = [Parameter(k, value=v) for k, v in values.items()]
        future = (self.params.set_parameters_atomically(parameters) if len(parameters) > 1
                  else self.params.set_parameters(parameters))
        assert self.spin_until(future.done)
        result = future.result()
        return [result.result] if len(parameters) > 1 else result.results

    def close(self):
        self.executor.shutdown()
        self.tester.destroy_node()
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)


@pytest.fixture
def rig_factory():
    rigs = []

    def make(**overrides):
        rig = Rig(overrides)
        rigs.append(rig)
        return rig
    yield make
    for rig in rigs:
        rig.close()


def stamp_s(msg):
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


def test_answers_each_state_with_a_command_of_the_same_stamp(rig_factory, model):
    rig = rig_factory()
    assert rig.node.get_name() == "pa10_controller" and rig.node.get_namespace() == rig.namespace
    assert not rig.commands                      # it waits: nothing before the first state
    rig.publish_state(3.0, Q0)
    assert rig.spin_until(lambda: rig.commands and rig.references and rig.gravity)
    command = rig.commands[-1]
    assert stamp_s(command) == 3.0 and list(command.name) == NAMES
    # grv_PD holding its start: the gravity torque of eq. 5.9
    np.testing.assert_allclose(command.effort, model.gravity(Q0), atol=1e-9)
    np.testing.assert_allclose(rig.references[-1].position, Q0)
    assert stamp_s(rig.references[-1]) == 3.0 and stamp_s(rig.gravity[-1]) == 3.0
    assert (rig.gravity[-1].vector.x, rig.gravity[-1].vector.y, rig.gravity[-1].vector.z) == (0.0, 0.0, -9.81)


def test_sim_time_waits_for_the_imu_sample_of_the_same_stamp(rig_factory, model):
    rig = rig_factory(use_sim_time=True, controller="grv_frc_PD_s_acc")
    force = (0.5, -0.4, 9.7)
    rig.publish_imu(0.998, (0.0, 0.0, 9.81))        # an older sample must not be used
    rig.publish_state(1.0, Q0)
    rig.spin(0.3)
    assert not rig.commands                         # no IMU stamped 1.0 yet: waiting
    rig.publish_imu(1.0, force)
    assert rig.spin_until(lambda: rig.commands)
    assert stamp_s(rig.commands[-1]) == 1.0
    np.testing.assert_allclose(rig.commands[-1].effort, model.gravity(Q0, -np.array(force)), atol=1e-9)
    g = rig.gravity[-1].vector if rig.spin_until(lambda: rig.gravity) else None
    np.testing.assert_allclose((g.x, g.y, g.z), -np.array(force))


def test_latest_pairing_answers_at_once_with_the_newest_imu_sample(rig_factory, model):
    """Real time under sim time (`pa10 experiment --realtime`): no waiting for the same stamp."""
    rig = rig_factory(use_sim_time=True, controller="grv_frc_PD_s_acc", imu_pairing="latest")
    force = (0.5, -0.4, 9.7)
    rig.publish_imu(0.998, (0.0, 0.0, 9.81))
    rig.publish_imu(0.999, force)                   # the newest before the state
    rig.spin(0.2)
    rig.publish_state(1.0, Q0)
    assert rig.spin_until(lambda: rig.commands)
    assert stamp_s(rig.commands[-1]) == 1.0
    np.testing.assert_allclose(rig.commands[-1].effort, model.gravity(Q0, -np.array(force)), atol=1e-9)
    # a sample stamped after the state (a platform side running ahead) is not the state's
    rig.publish_imu(1.004, (0.0, 0.0, 9.81))
    rig.spin(0.2)
    rig.publish_state(1.002, Q0)
    assert rig.spin_until(lambda: len(rig.commands) == 2)
    np.testing.assert_allclose(rig.commands[-1].effort, model.gravity(Q0, -np.array(force)), atol=1e-9)


def test_sim_time_imu_timeout_gives_the_safe_command(rig_factory, model):
    rig = rig_factory(use_sim_time=True, controller="W-B_FULL_s_rp", sensor_timeout_s=0.05)
    rig.publish_imu(1.998, (0.0, 0.0, 9.81))
    rig.spin(0.2)
    rig.publish_state(1.998, Q0)  # the run's first state (it may wait longer: its IMU sample is here)
    assert rig.spin_until(lambda: rig.commands, timeout=3.0)
    rig.publish_state(2.0, Q0)
    assert rig.spin_until(lambda: len(rig.commands) == 2, timeout=3.0)
    assert stamp_s(rig.commands[-1]) == 2.0
    np.testing.assert_allclose(rig.commands[-1].effort, model.gravity(Q0), atol=1e-9)   # gravity hold
    assert "IMU" in rig.node.loop.fault


def test_switching_through_the_parameter_service(rig_factory):
    rig = rig_factory()
    rig.publish_state(1.0, Q0)
    assert rig.spin_until(lambda: len(rig.commands) == 1)
    results = rig.set(controller="W-B_FULL_adap")
    assert results[0].successful
    rig.publish_state(1.002, Q0)
    assert rig.spin_until(lambda: len(rig.commands) == 2)
    assert rig.node.controller.name == "W-B_FULL_adap"
    # a thesis spelling is accepted too
    assert rig.set(controller="Slotine-Li")[0].successful
    rig.publish_state(1.004, Q0)
    assert rig.spin_until(lambda: len(rig.commands) == 3)
    assert rig.node.controller.name == "S-L_FULL"
    # the switch blends: the first cycles after it are the old law's torque, no step
    np.testing.assert_allclose(rig.commands[2].effort, rig.commands[1].effort, atol=1e-6)


@pytest.mark.parametrize("values, fragment", [
    ({"controller": "W-B_FULL_adapt"}, "valid: PD, PID"),
    ({"kp_motor": [1.0, 2.0]}, "kp_motor"),
    ({"kd_motor": [1.0, 1.0, 1.0, 1.0, 1.0, 0.0]}, "kd_motor"),
    ({"torque_limit_nm": [500.0] * 6}, "rated"),
    ({"velocity_filter": "kalman"}, "velocity_filter"),
    ({"state_timeout_s": 20.0}, "state_timeout_s"),
    ({"safe_command": "brake"}, "safe_command"),
    ({"imu_pairing": "nearest"}, "imu_pairing"),
    ({"controller": "PID", "kp_motor": [-1.0] * 6}, "kp_motor"),
])
def test_bad_names_and_values_are_refused_and_the_law_goes_on(rig_factory, values, fragment):
    rig = rig_factory()
    rig.publish_state(1.0, Q0)
    assert rig.spin_until(lambda: rig.commands)
    results = rig.set(**values)
    assert not results[0].successful and fragment in results[0].reason
    rig.publish_state(1.002, Q0)
    assert rig.spin_until(lambda: len(rig.commands) == 2)
    assert rig.node.controller.name == "grv_PD"
    assert rig.node.get_parameter("controller").value == "grv_PD"


def test_read_only_parameters_are_refused(rig_factory):
    rig = rig_factory()
    assert not rig.set(trajectory="sine")[0].successful
    assert not rig.set(imu_topic="/other")[0].successful


def test_defaults_follow_the_graph_contract():
    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        node = ControllerNode(context=context, namespace="/pa10")
        assert node.get_fully_qualified_name() == "/pa10/pa10_controller"
        assert node.get_parameter("imu_topic").value == "/base/imu"
        topics = {name for name, _ in node.get_publisher_names_and_types_by_node("pa10_controller", "/pa10")}
        assert topics >= {"/pa10/command", "/pa10/reference", "/pa10/gravity_estimate"}
        subscribed = {name for name, _ in node.get_subscriber_names_and_types_by_node("pa10_controller", "/pa10")}
        assert subscribed >= {"/pa10/joint_states", "/base/imu"}
        descriptor = node.describe_parameter("kp_motor")
        assert "Table 5.1" in descriptor.description and not descriptor.read_only
        assert node.describe_parameter("trajectory").read_only
        assert node.describe_parameter("state_timeout_s").floating_point_range[0].to_value == 10.0
        node.destroy_node()
    finally:
        rclpy.shutdown(context=context)


def test_a_bad_start_value_fails_loudly():
    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        with pytest.raises(Exception, match="valid"):
            ControllerNode(context=context, parameter_overrides=[Parameter("controller", value="nope")])
    finally:
        rclpy.shutdown(context=context)


def test_watchdog_publishes_the_safe_command_when_states_stop(rig_factory, model):
    rig = rig_factory(state_timeout_s=0.05, safe_command="zero")
    rig.publish_state(1.0, Q0)
    assert rig.spin_until(lambda: rig.commands)
    assert rig.spin_until(lambda: len(rig.commands) >= 4, timeout=3.0)
    assert all(list(c.effort) == [0.0] * 6 for c in rig.commands[1:])
    assert "no joint state" in rig.node.loop.fault
    rig.publish_state(1.5, Q0)                     # states are back: the law runs again
    assert rig.spin_until(lambda: rig.node.loop.fault is None)


@pytest.mark.parametrize("field", ["position", "velocity"])
def test_nan_input_gives_a_finite_safe_command(rig_factory, model, field):
    rig = rig_factory()
    rig.publish_state(1.0, Q0)
    assert rig.spin_until(lambda: rig.commands)
    q, qd = Q0.copy(), np.zeros(6)
    (q if field == "position" else qd)[1] = np.nan
    rig.publish_state(1.002, q, qd)
    assert rig.spin_until(lambda: len(rig.commands) == 2)
    effort = np.array(rig.commands[1].effort)
    assert np.isfinite(effort).all() and stamp_s(rig.commands[1]) == 1.002
    np.testing.assert_allclose(effort, model.gravity(Q0), atol=1e-9)   # gravity hold at last finite q
    assert "non-finite" in rig.node.loop.fault


def test_state_bytes_that_do_not_decode_are_dropped_and_the_next_state_is_answered(rig_factory, model):
    rig = rig_factory()
    rig.state_pub.publish(b"\x00\x01\x00\x00\x03\x00\x00")  # a CDR header, then 3 bytes of a stamp
    rig.spin(0.2)
    assert not rig.commands and rig.node.loop.fault is None  # nothing to answer, no fault
    rig.publish_state(1.0, Q0)
    assert rig.spin_until(lambda: rig.commands)
    assert stamp_s(rig.commands[0]) == 1.0
    np.testing.assert_allclose(rig.commands[0].effort, model.gravity(Q0), atol=1e-9)


def test_velocity_mode_fills_the_velocity_field(rig_factory):
    rig = rig_factory(controller="PA10_vel")
    rig.publish_state(1.0, Q0)
    assert rig.spin_until(lambda: rig.commands)
    assert len(rig.commands[-1].velocity) == 6 and len(rig.commands[-1].effort) == 0


def test_nan_imu_for_a_sensor_law_gives_the_safe_command(rig_factory, model):
    rig = rig_factory(use_sim_time=True, controller="grv_frc_PD_s_acc")
    rig.publish_imu(1.0, (0.0, float("nan"), 9.81))
    rig.publish_state(1.0, Q0)
    assert rig.spin_until(lambda: rig.commands)
    np.testing.assert_allclose(rig.commands[-1].effort, model.gravity(Q0), atol=1e-9)
    assert "specific_force" in rig.node.loop.fault


def test_switch_from_a_sensor_law_keeps_using_the_imu_while_blending(rig_factory):
    rig = rig_factory(use_sim_time=True, controller="W-B_FULL_s_rp")
    rig.publish_imu(1.0, (0.0, 0.0, 9.81), roll=0.1)
    rig.publish_state(1.0, Q0)
    assert rig.spin_until(lambda: len(rig.commands) == 1)
    assert rig.set(controller="PD")[0].successful
    for k in range(1, 4):                     # the outgoing law still needs its clinometer
        t = 1.0 + 0.002 * k
        rig.publish_state(t, Q0)
        rig.spin(0.05)
        assert len(rig.commands) == k         # waiting for the IMU sample of this stamp
        rig.publish_imu(t, (0.0, 0.0, 9.81), roll=0.1)
        assert rig.spin_until(lambda: len(rig.commands) == k + 1)
    assert rig.node.loop.fault is None and rig.node.controller.name == "PD"


def test_a_re_sent_state_gets_the_same_answer(rig_factory):
    rig = rig_factory()
    rig.publish_state(1.0, Q0)
    assert rig.spin_until(lambda: len(rig.commands) == 1)
    rig.publish_state(1.0, Q0 + 0.1)           # same stamp again (e.g. the answer was lost)
    assert rig.spin_until(lambda: len(rig.commands) == 2)
    assert list(rig.commands[1].effort) == list(rig.commands[0].effort)
    assert stamp_s(rig.commands[1]) == 1.0


def test_use_sim_time_is_read_only_at_run_time(rig_factory):
    """Issue 14: a controller switched to sim time mid-run stamped its watchdog's safe commands
    with wall time in a sim-time bag; use_sim_time is fixed at start-up."""
    rig = rig_factory(use_sim_time=True)
    results = rig.set(use_sim_time=False)
    assert not results[0].successful and "read-only" in results[0].reason
    assert rig.node.get_parameter("use_sim_time").value is True and rig.node.loop.settings.sim_time


def test_a_refused_value_leaves_the_running_law_untouched(rig_factory):
    rig = rig_factory(controller="PD")
    rig.publish_state(1.0, Q0)
    assert rig.spin_until(lambda: rig.commands)
    law = rig.node.controller
    for values in ({"adaptation_gain_motor": [1e300] * 3}, {"kp_motor": [1e300] * 6},
                   {"controller": "PID", "velocity_limit_scale": 1e300}):
        assert not rig.set(**values)[0].successful
    rig.publish_state(1.002, Q0)
    assert rig.spin_until(lambda: len(rig.commands) == 2)
    assert rig.node.controller is law and rig.node.get_parameter("kp_motor").value[0] == 61.3


def test_main_exits_zero_on_a_stop_and_two_on_a_bad_parameter(tmp_path):
    import subprocess
    import sys
    bad = tmp_path / "bad.yaml"
    bad.write_text("/**:\n  ros__parameters:\n    kp_motr: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]\n")
    done = subprocess.run([sys.executable, "-m", "pa10_controllers.node", "--ros-args", "--params-file", str(bad),
                           "-r", f"__ns:=/pa10_exit_{os.getpid()}"], capture_output=True, text=True, timeout=60)
    assert done.returncode == 2 and "kp_motr" in done.stderr and "Traceback" not in done.stderr


def test_a_command_message_carries_the_mode_it_commands_whatever_the_mode_before():
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState

    from pa10_controllers.loop import Command
    from pa10_controllers.node import command_message
    from pa10_dynamics import JOINT_NAMES
    from pa10_graph.cdr import JointStateWriter

    writer = JointStateWriter(JOINT_NAMES)  # one writer for both modes, as the node has
    torque = Command(2_000_000, np.arange(6.0), None, None)
    velocity = Command(4_000_000, None, np.full(6, 0.25), None)
    for command in (torque, velocity, torque, velocity):
        msg = deserialize_message(command_message(command, writer), JointState)   # as a reader gets it
        assert list(msg.name) == list(JOINT_NAMES) and list(msg.position) == []
        assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == divmod(command.stamp_ns, 1_000_000_000)
        if command is torque:
            assert list(msg.effort) == list(range(6)) and list(msg.velocity) == []
        else:
            assert list(msg.velocity) == [0.25] * 6 and list(msg.effort) == []


def test_the_node_loads_its_compiled_law_kernel_before_the_first_state():
    # Its first call loads numba's cached machine code (0.5-1.1 s): inside the graph's first cycle
    # that passed the sim's 1 s command_timeout on a slow machine, whose safe command then changed
    # the run's numbers. A fresh process: this one may have loaded the kernel already.
    import subprocess
    import sys

    probe = ("import rclpy\n"
             "from pa10_controllers import law_kernel\n"
             "from pa10_controllers.node import ControllerNode\n"
             "jit = hasattr(law_kernel.law_rows, 'signatures')\n"
             "before = len(law_kernel.law_rows.signatures) if jit else None\n"
             "rclpy.init()\n"
             "node = ControllerNode()\n"
             "print(jit, before, len(law_kernel.law_rows.signatures) if jit else None)\n"
             "node.destroy_node()\n"
             "rclpy.shutdown()\n")
    result = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    jit, before, after = result.stdout.split()[-3:]
    if jit == "False":
        pytest.skip("PA10_NO_JIT: the law kernel runs as Python, there is nothing to load")
    assert (before, after) == ("0", "1")
