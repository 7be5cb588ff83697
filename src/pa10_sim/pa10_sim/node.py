"""ROS 2 node ``pa10_sim`` (namespace /pa10): the simulated arm, and the graph's simulated clock.

Topics (pa10_graph.TOPICS): publishes ``/clock`` (rosgraph_msgs/Clock) and ``joint_states``
(sensor_msgs/JointState: position rad, velocity rad/s, effort = applied joint torque N m);
subscribes ``command`` (sensor_msgs/JointState: effort = joint torque N m, or, with effort empty,
velocity = joint velocity rad/s for the servo's own velocity mode, PA10_vel) and, with
``platform: true``, the true platform motion ``/platform/motion``.

This module declares the parameters (``node.params.yaml``), converts messages and publishes; the
cycle (lockstep and real time, motion buffering, deadlines, /clock resend, real-time accounting,
the safe stop) is ``pa10_sim.scheduler.SimLoop``. All timers of this node run on the steady wall
clock, never on the simulated time it publishes.
"""
from __future__ import annotations

import os
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import MultiDOFJointTrajectory

from pa10_dynamics import JOINT_NAMES, BaseMotion, PA10Model
from pa10_graph import (
    NS_PER_S,
    RECORDED_QOS_DEPTH,
    GraphError,
    ParameterSchema,
    decode_platform_motion,
    parse_subscriber_counts,
    period_ns,
    rotation_from_quaternion,
    stamp_to_ns,
)
from pa10_graph.cdr import ClockWriter, JointStateWriter, read_joint_state, read_multi_dof_joint_trajectory
from pa10_ros import declare_from_schema, matched_publishers, matched_subscriptions, run_node
from pa10_sim.plant import EFFECTS, ArmCommand, ArmMeasurement, ArmPlant, PlantError, load_plant
from pa10_sim.scheduler import SimLoop, SimLoopConfig
from pa10_sim.substeps import compile_ahead

SCHEMA = ParameterSchema.load(Path(__file__).with_name("node.params.yaml"))
# How often lockstep checks its timeouts (wall clock). Every wake-up of the executor costs ~0.3 ms
# of Python on this machine, so the check is coarse: timeouts resolve within 20 ms.
WATCHDOG_PERIOD_S = 0.02
# At the end of a run: wall-clock wait for the readers to acknowledge the last messages (it returns
# as soon as they have). A recorder that fell behind in real time (SCHED_FIFO nodes leave a niced
# process the CPU's scraps) needed 1.5-2.2 s after a 6 s run on a 2-core machine (2026-12-18); at
# 2 s one run in two lost up to two thirds of its states when this process exited.
FLUSH_TIMEOUT_S = 20.0
SETTABLE = ("command_timeout", "command_timeout_periods", "safe_command")


def base_motion_from_message(msg: Any, offset_x: float) -> BaseMotion:
    """Arm-base motion of a /platform/motion message (pa10_graph.motion layout); PlantError if a
    field is missing or not finite."""
    try:
        sample = decode_platform_motion(msg)
        position, velocity, angular_velocity, acceleration, angular_acceleration = sample.vectors()
        return BaseMotion.from_platform(rotation_from_quaternion(*sample.orientation_xyzw), position, velocity,
                                        angular_velocity, acceleration, angular_acceleration, offset_x=offset_x)
    except GraphError as error:
        raise PlantError(str(error)) from error
    except ValueError as error:  # DynamicsError
        raise PlantError(f"platform motion rejected: {error}") from error


def command_from_message(msg: Any) -> ArmCommand:
    """ArmCommand of a /pa10/command message: effort (6) = torque mode; effort empty and
    velocity (6) = velocity mode. PlantError for anything else, NaN/Inf included."""
    if msg.name and tuple(msg.name) != JOINT_NAMES:
        raise PlantError(f"command joint names must be {list(JOINT_NAMES)}, got {list(msg.name)}")
    if len(msg.effort) == 6:
        values, mode = msg.effort, "torque"
    elif len(msg.effort) == 0 and len(msg.velocity) == 6:
        values, mode = msg.velocity, "velocity"
    else:
        raise PlantError(f"command needs 6 efforts (torque) or, effort empty, 6 velocities; got "
                         f"{len(msg.effort)} efforts and {len(msg.velocity)} velocities")
    return ArmCommand(mode, np.array(values, dtype=float))  # ArmCommand rejects NaN/Inf


class ArmSimNode(Node):
    """The arm simulator node: parameters, message conversion and publishing around a SimLoop."""

    # closes the arm loop: served first when it shares an executor (pa10_ros.executor)
    serve_first = True

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("pa10_sim", **kwargs)
        if self.get_parameter("use_sim_time").value:
            # This node IS the simulated clock and never reads ROS time; with use_sim_time it would
            # only receive its own /clock back, one extra callback per cycle.
            self.set_parameters([Parameter("use_sim_time", value=False)])
            self.get_logger().info("use_sim_time ignored: pa10_sim publishes /clock itself")
        p = declare_from_schema(self, SCHEMA)
        self._startup_subscribers = parse_subscriber_counts(p["startup_subscribers"])
        self._start_after = p["start_after"]
        self.platform = p["platform"]
        self._motion_topic = p["platform_motion_topic"]
        plant = load_plant(p["plant_file"])  # PlantError (a bad file) refuses the start
        config = plant.without(*EFFECTS) if p["plant.clean"] else plant.without(
            *[effect for effect in EFFECTS if not p[f"plant.{effect}"]])
        self.model = PA10Model()
        # load the plant's compiled kernels now, before t = 0: their first call would otherwise
        # stall the graph's first cycle (~0.6 s, more under load)
        compile_ahead()
        self.plant = ArmPlant(self.model, config, np.random.default_rng(p["seed"]))
        self.plant.reset(np.array(p["initial_position"], dtype=float))
        self.loop = SimLoop(self.plant, SimLoopConfig(
            mode=p["mode"], period_ns=period_ns(p["period"]), duration_s=p["duration"], clock_every=p["clock_every"],
            platform=self.platform, command_timeout_s=p["command_timeout"],
            command_timeout_periods=p["command_timeout_periods"], startup_timeout_s=p["startup_timeout"],
            platform_timeout_s=p["platform_timeout"], safe_command=p["safe_command"]),
            self, graph_ready=self._graph_ready, held=self._held)
        if self._start_after:
            self.get_logger().info(f"holding the start until {self._start_after} exists")
        self.add_post_set_parameters_callback(self._on_parameters_set)

        # published pre-serialized and read from their bytes (pa10_graph.cdr): filling a message
        # and letting rclpy convert it costs ~60 us of CPU per message
        self._clock_writer = ClockWriter()
        self._state_writer = JointStateWriter(JOINT_NAMES)
        reliable = QoSProfile(depth=RECORDED_QOS_DEPTH, reliability=ReliabilityPolicy.RELIABLE)
        self._clock_pub = self.create_publisher(ClockMsg, "/clock", reliable)
        self._state_pub = self.create_publisher(JointState, "joint_states", reliable)
        self._command_sub = self.create_subscription(JointState, "command", self._on_command, reliable, raw=True)
        # raw: the motion is read from its bytes (pa10_graph.cdr), a third of rclpy's deserialization
        self._motion_sub = (self.create_subscription(MultiDOFJointTrajectory, self._motion_topic, self._on_motion,
                                                     reliable, raw=True) if self.platform else None)
        wall = Clock(clock_type=ClockType.STEADY_TIME)
        timer_period = WATCHDOG_PERIOD_S if p["mode"] == "lockstep" else self.loop.period_s
        self.create_timer(timer_period, lambda: self.loop.tick(time.monotonic()), clock=wall)

    # -- what run_node and the tests read ---------------------------------------------------------
    @property
    def finished(self) -> bool:
        return self.loop.finished

    @property
    def exit_code(self) -> int:
        return self.loop.exit_code

    @property
    def counters(self) -> dict[str, int]:
        return self.loop.counters

    def before_exit(self) -> None:
        if not self.flush(FLUSH_TIMEOUT_S):
            # a reader that fell behind (a starved recorder in real time) loses what it has not
            # taken when this process exits: said here, counted by the orchestrator's summary
            self.get_logger().warning(f"the readers had not acknowledged every state and clock message "
                                      f"{FLUSH_TIMEOUT_S:g} s after the run: a reader that fell behind lost the rest")

    def stop_summary(self) -> str:
        return f"t = {self.loop.t_ns / NS_PER_S:.3f} s; counters: {self.loop.counters}"

    def flush(self, timeout_s: float) -> bool:
        """Wait (at most timeout_s) until every reader acknowledged every state and clock message,
        so that exiting right after the last tick loses none (in real time nothing waits for the
        last state's answer). True if all were acknowledged."""
        timeout = Duration(nanoseconds=int(timeout_s * NS_PER_S))
        return all([publisher.wait_for_all_acked(timeout) for publisher in (self._state_pub, self._clock_pub)])

    # -- SimOutputs ---------------------------------------------------------------------------------
    def publish_state(self, t_ns: int, m: ArmMeasurement) -> None:
        self._state_pub.publish(self._state_writer.write(t_ns, m.position.tolist(), m.velocity.tolist(),
                                                         m.effort.tolist()))

    def publish_clock(self, t_ns: int) -> None:
        self._clock_pub.publish(self._clock_writer.write(t_ns))

    def log(self, level: str, text: str) -> None:
        # one call per severity: rclpy refuses two severities from one call site
        if level == "error":
            self.get_logger().error(text)
        elif level == "warning":
            self.get_logger().warning(text)
        else:
            self.get_logger().info(text)

    # -- callbacks ----------------------------------------------------------------------------------
    def _on_parameters_set(self, parameters: list[Parameter]) -> None:
        for parameter in parameters:
            if parameter.name == "command_timeout":
                self.loop.command_timeout_s = float(parameter.value)
            elif parameter.name == "command_timeout_periods":
                self.loop.command_timeout_periods = int(parameter.value)
            elif parameter.name == "safe_command":
                self.loop.safe_command = str(parameter.value)

    def _held(self) -> bool:
        """The start_after file is not there yet (checked until it is, then never again)."""
        if self._start_after and os.path.exists(self._start_after):
            self._start_after = ""
        return bool(self._start_after)

    def _graph_ready(self) -> bool:
        # the sim's own topics: subscriptions MATCHED to its publishers (a reader that matches
        # after /clock t_0 was sent would never get it; in a composed process, with those it
        # delivers to in memory); other topics: discovered subscribers
        own = {"/clock": self._clock_pub, "joint_states": self._state_pub,
               self._state_pub.topic_name: self._state_pub}
        ready = matched_publishers(self._command_sub) > 0 and all(
            (matched_subscriptions(own[topic]) if topic in own else self.count_subscribers(topic)) >= count
            for topic, count in self._startup_subscribers)
        if self._motion_sub is not None:
            ready = ready and matched_publishers(self._motion_sub) > 0
        return ready

    def _on_motion(self, data: bytes) -> None:
        try:
            msg = read_multi_dof_joint_trajectory(data)
            base = base_motion_from_message(msg, self.model.params.offset_x)
        except (GraphError, PlantError) as error:  # unreadable bytes, or a motion the plant refuses
            self.loop.on_bad_motion(error)
            return
        self.loop.on_motion(stamp_to_ns(msg.header.stamp), base, time.monotonic())

    def _on_command(self, data: bytes) -> None:
        now = time.monotonic()
        try:
            msg = read_joint_state(data)
        except GraphError as error:  # unreadable bytes carry no stamp: counted, answering no state
            self.loop.on_bad_command(None, PlantError(str(error)), now)
            return
        stamp_ns = stamp_to_ns(msg.header.stamp)
        try:
            command = command_from_message(msg)
        except PlantError as error:
            self.loop.on_bad_command(stamp_ns, error, now)
            return
        self.loop.on_command(stamp_ns, command, now)


def main(args: list[str] | None = None) -> int:
    return run_node(ArmSimNode, args)


if __name__ == "__main__":
    sys.exit(main())
