"""ROS 2 node ``pa10_sim`` (namespace /pa10): the simulated arm, and the graph's simulated clock.

Topics (docs/ARCHITECTURE.md): publishes ``/clock`` (rosgraph_msgs/Clock) and ``joint_states``
(sensor_msgs/JointState: position rad, velocity rad/s, effort = applied joint torque N m);
subscribes ``command`` (sensor_msgs/JointState: effort = joint torque N m, or, with effort empty,
velocity = joint velocity rad/s for the servo's own velocity mode, PA10_vel) and, with
``platform: true``, the true platform motion ``/platform/motion``
(trajectory_msgs/MultiDOFJointTrajectory).

Lockstep (``mode: lockstep``, default): publish /clock t_k, wait for /platform/motion stamped t_k,
publish joint_states t_k, wait for the command stamped t_k, integrate t_k -> t_k+1, repeat, as
fast as the graph answers. A command missing for ``command_timeout`` s (wall clock) or malformed
(NaN/Inf, wrong length, wrong joint names) is dropped, counted, logged once, and replaced by the
safe command: ``hold`` (zero velocity through the servo's velocity loop, the arm stays put) or
``zero_torque``. Realtime (``mode: realtime``): a 500 Hz wall-clock timer publishes the state and
steps with the latest command. All timers of this node run on the steady wall clock, never on
the simulated time it publishes itself.
"""
from __future__ import annotations

import math
import sys
import time

import numpy as np
import rclpy
from pa10_dynamics import JOINT_NAMES, BaseMotion, PA10Model
from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                ParameterType, SetParametersResult)
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import MultiDOFJointTrajectory

from cuesim_bridge.kinematics import rotation_from_quaternion

from pa10_sim.plant import EFFECTS, ArmCommand, ArmPlant, PlantConfig, PlantError

# History depth of every publisher the recorder records: reliable delivery to a recorder that
# falls behind by up to 20 s of 500 Hz data loses nothing (docs/ARCHITECTURE.md).
RECORDED_QOS_DEPTH = 10000

NS_PER_S = 1_000_000_000
SAFE_COMMANDS = ("hold", "zero_torque")
MODES = ("lockstep", "realtime")
# How often lockstep checks its timeouts (wall clock). Every wake-up of the executor costs ~0.3 ms
# of Python on this machine, so the check is coarse: timeouts resolve within 20 ms.
WATCHDOG_PERIOD_S = 0.02
DISCOVERY_SETTLE_S = 0.5   # extra wait once every peer is discovered, so both ends have matched
# Wall-clock wait for /platform/motion before /clock t_k is sent again; longer than the emulator's
# own wait for a late platform command, so it only fires when a tick was really lost.
CLOCK_RESEND_S = 3.0


def stamp_ns(stamp) -> int:
    return stamp.sec * NS_PER_S + stamp.nanosec


def base_motion_from_message(msg: MultiDOFJointTrajectory, offset_x: float) -> BaseMotion:
    """Arm-base motion of a /platform/motion message (platform-centre pose, twist and
    acceleration in the world frame); PlantError if a field is missing or not finite."""
    if (not msg.points or not msg.points[0].transforms or not msg.points[0].velocities
            or not msg.points[0].accelerations):
        raise PlantError("platform motion needs points[0] with transforms, velocities and "
                         "accelerations")
    point = msg.points[0]
    pose, twist, accel = point.transforms[0], point.velocities[0], point.accelerations[0]
    r = pose.rotation
    vectors = [[v.x, v.y, v.z] for v in (pose.translation, twist.linear, twist.angular,
                                         accel.linear, accel.angular)]
    if not np.all(np.isfinite(vectors)):
        raise PlantError("platform motion contains NaN or Inf")
    try:
        return BaseMotion.from_platform(rotation_from_quaternion(r.x, r.y, r.z, r.w), *vectors,
                                        offset_x=offset_x)
    except ValueError as error:  # DynamicsError
        raise PlantError(f"platform motion rejected: {error}") from error


def command_from_message(msg: JointState) -> ArmCommand:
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


def _descriptor(description: str, kind: int, read_only: bool = True,
                low: float | None = None, high: float | None = None) -> ParameterDescriptor:
    descriptor = ParameterDescriptor(type=kind, description=description, read_only=read_only)
    if low is not None and kind == ParameterType.PARAMETER_INTEGER:
        descriptor.integer_range = [IntegerRange(from_value=low, to_value=high, step=1)]
    elif low is not None:
        descriptor.floating_point_range = [FloatingPointRange(from_value=low, to_value=high)]
    return descriptor


class ArmSimNode(Node):
    """The arm simulator node; see the module docstring for the cycle."""

    def __init__(self, **kwargs):
        super().__init__("pa10_sim", **kwargs)
        if self.get_parameter("use_sim_time").value:
            # This node IS the simulated clock and never reads ROS time; with use_sim_time it would
            # only receive its own /clock back, one extra callback per cycle.
            self.set_parameters([Parameter("use_sim_time", value=False)])
            self.get_logger().info("use_sim_time ignored: pa10_sim publishes /clock itself")
        self.add_on_set_parameters_callback(self._validate_parameters)
        d, p = self.declare_parameter, ParameterType
        d("mode", "lockstep", _descriptor(
            "lockstep: advance only when the command for the last state has arrived (simulated "
            "time, deterministic); realtime: wall-clock 500 Hz with the latest command",
            p.PARAMETER_STRING))
        d("platform", True, _descriptor(
            "true: the base moves as /platform/motion says (lockstep waits for it every cycle); "
            "false: fixed level base", p.PARAMETER_BOOL))
        d("platform_motion_topic", "/platform/motion", _descriptor(
            "topic of the true platform-centre motion", p.PARAMETER_STRING))
        d("seed", 0, _descriptor("seed of every plant noise (numpy default_rng)",
                                 p.PARAMETER_INTEGER, low=0, high=2**31 - 1))
        d("period", 0.002, _descriptor("control period, s (thesis 5.2: 500 Hz)",
                                       p.PARAMETER_DOUBLE, low=1e-4, high=0.1))
        d("duration", 0.0, _descriptor(
            "simulated time to run, s; states t_0..t_N, N = duration / period, then exit 0 "
            "(0: run until shut down)", p.PARAMETER_DOUBLE, low=0.0, high=1e6))
        d("initial_position", [0.0] * 6, _descriptor(
            "joint position at t = 0, rad (S1 S2 E1 E2 W1 W2)", p.PARAMETER_DOUBLE_ARRAY))
        d("command_timeout", 1.0, _descriptor(
            "wall-clock wait for the command of a state before the safe command applies, s",
            p.PARAMETER_DOUBLE, read_only=False, low=0.001, high=60.0))
        d("startup_subscribers", ["joint_states=1"], _descriptor(
            "TOPIC=COUNT entries: subscribers each topic must have (discovered) before t = 0, so "
            "that no node and no recorder misses the first messages", p.PARAMETER_STRING_ARRAY))
        d("startup_timeout", 30.0, _descriptor(
            "wall-clock wait for the controller (and platform) to appear before t = 0, s",
            p.PARAMETER_DOUBLE, low=0.0, high=600.0))
        d("platform_timeout", 10.0, _descriptor(
            "wall-clock wait for /platform/motion of a cycle before the run fails (exit 1), s",
            p.PARAMETER_DOUBLE, low=0.001, high=600.0))
        d("safe_command", "hold", _descriptor(
            "command applied when none (or a malformed one) arrives: hold = zero velocity "
            "through the servo velocity loop; zero_torque", p.PARAMETER_STRING, read_only=False))
        d("plant.clean", False, _descriptor(
            "true: every plant effect off (PlantConfig.clean())", p.PARAMETER_BOOL))
        for effect in EFFECTS:
            d(f"plant.{effect}", True, _descriptor(
                f"plant effect '{effect}' on (numbers in pa10_sim/data/plant.yaml)",
                p.PARAMETER_BOOL))

        value = lambda name: self.get_parameter(name).value  # noqa: E731
        self.mode = value("mode")
        self.period_ns = round(value("period") * NS_PER_S)
        self.period_s = self.period_ns / NS_PER_S
        self.last_index = round(value("duration") / self.period_s) if value("duration") else None
        self.platform = value("platform")
        self._startup_subscribers = self._parse_subscribers(value("startup_subscribers"))
        config = PlantConfig.clean() if value("plant.clean") else PlantConfig.default().without(
            *[effect for effect in EFFECTS if not value(f"plant.{effect}")])
        self.model = PA10Model()
        self.plant = ArmPlant(self.model, config, np.random.default_rng(value("seed")))
        self.plant.reset(np.array(value("initial_position"), dtype=float))

        self.counters = dict(cycles=0, missing_commands=0, bad_commands=0, stale_messages=0,
                             bad_motion=0, deadline_misses=0, clock_resends=0)
        self._warned = set()
        self.finished = False
        self.exit_code = 0
        self.index = 0
        self._base = None      # BaseMotion of the current cycle (None: fixed level base)
        self._base_ns = 0
        self._ready_wall = None
        self._latest_command = None
        self._latest_command_wall = -math.inf
        self._state = "starting"
        self._deadline = math.inf
        self._started_wall = time.monotonic()

        self._clock_msg = ClockMsg()
        self._state_msg = JointState()
        self._state_msg.name = list(JOINT_NAMES)
        reliable = QoSProfile(depth=RECORDED_QOS_DEPTH, reliability=ReliabilityPolicy.RELIABLE)
        self._clock_pub = self.create_publisher(ClockMsg, "/clock", reliable)
        self._state_pub = self.create_publisher(JointState, "joint_states", reliable)
        self._command_topic = "command"
        self._command_sub = self.create_subscription(JointState, self._command_topic, self._on_command,
                                                     reliable)
        self._motion_sub = None
        self._motion_topic = value("platform_motion_topic")
        if self.platform:
            self._motion_sub = self.create_subscription(MultiDOFJointTrajectory, self._motion_topic,
                                     self._on_motion, reliable)
        wall = Clock(clock_type=ClockType.STEADY_TIME)
        if self.mode == "lockstep":
            self.create_timer(WATCHDOG_PERIOD_S, self._watchdog, clock=wall)
        else:
            self._tick_origin = None
            self.create_timer(self.period_s, self._realtime_tick, clock=wall)

    # -- parameters ----------------------------------------------------------------------------
    @staticmethod
    def _parse_subscribers(entries) -> list:
        """[(topic, count)] of 'TOPIC=COUNT' entries; PlantError naming a malformed one."""
        parsed = []
        for entry in entries:
            topic, _, count = entry.partition("=")
            if not topic or not count.isdigit():
                raise PlantError(f"startup_subscribers: {entry!r} is not TOPIC=COUNT")
            parsed.append((topic, int(count)))
        return parsed

    def _validate_parameters(self, parameters):
        for parameter in parameters:
            name, value = parameter.name, parameter.value
            if name == "mode" and value not in MODES:
                return SetParametersResult(successful=False, reason=f"mode must be one of {MODES}")
            if name == "safe_command" and value not in SAFE_COMMANDS:
                return SetParametersResult(successful=False,
                                           reason=f"safe_command must be one of {SAFE_COMMANDS}")
            if name == "seed" and value < 0:
                return SetParametersResult(successful=False, reason="seed must be >= 0")
            if name == "initial_position" and (
                    len(value) != 6 or not all(math.isfinite(x) for x in value)):
                return SetParametersResult(
                    successful=False, reason="initial_position must be 6 finite angles, rad")
            if name == "startup_subscribers":
                try:
                    self._parse_subscribers(value)
                except PlantError as error:
                    return SetParametersResult(successful=False, reason=str(error))
            if name == "platform_motion_topic" and not value:
                return SetParametersResult(successful=False,
                                           reason="platform_motion_topic must not be empty")
        return SetParametersResult(successful=True)

    # -- helpers -------------------------------------------------------------------------------
    def _warn_once(self, key: str, text: str) -> None:
        if key not in self._warned:
            self._warned.add(key)
            self.get_logger().warning(text + " (logged once; further cases are counted)")

    def _t_ns(self) -> int:
        return self.index * self.period_ns

    def _set_stamp(self, stamp, ns: int) -> None:
        stamp.sec, stamp.nanosec = divmod(ns, NS_PER_S)

    def _publish_clock(self) -> None:
        self._set_stamp(self._clock_msg.clock, self._t_ns())
        self._clock_pub.publish(self._clock_msg)

    def _publish_state(self) -> None:
        # One message object, refilled each cycle: building a JointState costs ~0.1 ms in Python.
        m = self.plant.measure()
        msg = self._state_msg
        self._set_stamp(msg.header.stamp, self._t_ns())
        msg.position, msg.velocity, msg.effort = (m.position.tolist(), m.velocity.tolist(),
                                                  m.effort.tolist())
        self._state_pub.publish(msg)
        self.counters["cycles"] += 1

    def _safe_command(self) -> ArmCommand:
        if self.get_parameter("safe_command").value == "hold":
            return ArmCommand.velocity(np.zeros(6))
        return ArmCommand.torque(np.zeros(6))

    def _finish(self, code: int, reason: str) -> None:
        self.finished, self.exit_code = True, code
        (self.get_logger().info if code == 0 else self.get_logger().error)(
            f"{reason}; counters: {self.counters}")

    def _graph_ready(self) -> bool:
        # the sim's own topics: subscriptions MATCHED to its publishers (a reader that matches
        # after /clock t_0 was sent would never get it); other topics: discovered subscribers
        own = {"/clock": self._clock_pub, "joint_states": self._state_pub,
               self._state_pub.topic_name: self._state_pub}
        ready = self._command_sub.get_publisher_count() > 0 and all(
            (own[topic].get_subscription_count() if topic in own else self.count_subscribers(topic)) >= count
            for topic, count in self._startup_subscribers)
        if self.platform:
            ready = ready and self._motion_sub.get_publisher_count() > 0
        return ready

    def _startup_done(self, now: float) -> bool:
        """True once the peers are discovered (plus a settle time) or startup_timeout is over."""
        if self._graph_ready():
            if self._ready_wall is None:
                self._ready_wall = now
            return now - self._ready_wall >= DISCOVERY_SETTLE_S
        if now - self._started_wall < self.get_parameter("startup_timeout").value:
            return False
        self._warn_once("startup", "controller or platform not discovered within "
                        "startup_timeout; starting anyway")
        return True

    # -- lockstep ------------------------------------------------------------------------------
    def _watchdog(self) -> None:
        if self.finished:
            return
        now = time.monotonic()
        if self._state == "starting":
            if not self._startup_done(now):
                return
            self._begin_cycle()
        elif self._state == "wait_command" and now > self._deadline:
            self.counters["missing_commands"] += 1
            self._warn_once("missing", f"no command for t = {self._t_ns() / NS_PER_S:.3f} s "
                            f"within command_timeout; applying the safe command")
            self._advance(self._safe_command())
        elif self._state == "wait_motion" and now > self._deadline:
            self._finish(1, f"no {self._motion_topic} for t = {self._t_ns() / NS_PER_S:.3f} s "
                         f"within platform_timeout")
        elif self._state == "wait_motion" and now > self._clock_resend:
            # a /clock reader that matched just after t_k was sent never got it: send t_k again
            # (the platform answers a repeated stamp once more; this node ignores the repeat)
            self.counters["clock_resends"] += 1
            self._warn_once("clock_resend", f"no {self._motion_topic} for t = {self._t_ns() / NS_PER_S:.3f} s "
                            f"after {CLOCK_RESEND_S} s: /clock sent again")
            self._publish_clock()
            self._clock_resend = now + CLOCK_RESEND_S

    def _begin_cycle(self) -> None:
        """Step 1 of the lockstep order: /clock t_k, then wait for the platform (or go on)."""
        self._publish_clock()
        if self.platform:
            self._state = "wait_motion"
            self._deadline = time.monotonic() + self.get_parameter("platform_timeout").value
            self._clock_resend = time.monotonic() + CLOCK_RESEND_S
        else:
            self._base = None
            self._offer_state()

    def _offer_state(self) -> None:
        """Step 4: joint_states t_k, then wait for the command stamped t_k."""
        self._publish_state()
        self._state = "wait_command"
        self._deadline = time.monotonic() + self.get_parameter("command_timeout").value

    def _on_motion(self, msg: MultiDOFJointTrajectory) -> None:
        try:
            base = base_motion_from_message(msg, self.model.params.offset_x)
        except PlantError as error:
            self.counters["bad_motion"] += 1
            self._warn_once("motion", f"platform motion dropped: {error}")
            return
        if self.mode == "realtime":
            self._base, self._base_ns = base, stamp_ns(msg.header.stamp)
            return
        if self._state != "wait_motion" or stamp_ns(msg.header.stamp) != self._t_ns():
            self.counters["stale_messages"] += 1
            return
        self._base = base
        self._offer_state()

    def _on_command(self, msg: JointState) -> None:
        try:
            command = command_from_message(msg)
        except PlantError as error:
            command = None
            self.counters["bad_commands"] += 1
            self._warn_once("bad", f"malformed command dropped: {error}")
        if self.mode == "realtime":
            if command is not None:
                self._latest_command, self._latest_command_wall = command, time.monotonic()
            return
        if self._state != "wait_command" or stamp_ns(msg.header.stamp) != self._t_ns():
            self.counters["stale_messages"] += 1
            return
        # A malformed answer to this state will not be followed by a good one: go safe now.
        self._advance(command if command is not None else self._safe_command())

    def _advance(self, command: ArmCommand) -> None:
        """Step 6: integrate t_k -> t_k+1; then the next cycle, or the end of the run."""
        self.plant.step(command, self._base, self.period_s)
        self.index += 1
        if self.last_index is not None and self.index > self.last_index:
            self._state = "done"
            self._finish(0, f"run complete at t = {self.last_index * self.period_s:.3f} s")
            return
        self._begin_cycle()

    # -- realtime ------------------------------------------------------------------------------
    def _realtime_tick(self) -> None:
        if self.finished:
            return
        now = time.monotonic()
        if self._state == "starting":
            if not self._startup_done(now):
                return
            self._state = "running"
        if self._tick_origin is None:
            self._tick_origin = now
        elif now - (self._tick_origin + self.index * self.period_s) > self.period_s:
            self.counters["deadline_misses"] += 1
        self._publish_clock()
        self._publish_state()
        command = self._latest_command
        if command is None or now - self._latest_command_wall > self.get_parameter(
                "command_timeout").value:
            self.counters["missing_commands"] += 1
            command = self._safe_command()
        base = None
        if self.platform:
            if self._base is None:
                self._warn_once("no_motion", "no platform motion yet: level fixed base")
            else:
                ahead = self._t_ns() - self._base_ns
                base = (self._base.extrapolate(ahead / NS_PER_S) if 0 < ahead < NS_PER_S // 10
                        else self._base)
        self.plant.step(command, base, self.period_s)
        self.index += 1
        if self.last_index is not None and self.index > self.last_index:
            self._finish(0, f"run complete at t = {self.last_index * self.period_s:.3f} s")


def main(args=None) -> int:
    rclpy.init(args=args)
    node = None
    code = 0
    try:
        node = ArmSimNode()
        executor = SingleThreadedExecutor()  # one executor: rclpy.spin_once would re-add the node
        executor.add_node(node)
        while rclpy.ok() and not node.finished:
            executor.spin_once(timeout_sec=0.1)
        code = node.exit_code
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    return code


if __name__ == "__main__":
    sys.exit(main())
