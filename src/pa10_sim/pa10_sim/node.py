"""ROS 2 node ``pa10_sim`` (namespace /pa10): the simulated arm, and the graph's simulated clock.

Topics (docs/ARCHITECTURE.md): publishes ``/clock`` (rosgraph_msgs/Clock) and ``joint_states``
(sensor_msgs/JointState: position rad, velocity rad/s, effort = applied joint torque N m);
subscribes ``command`` (sensor_msgs/JointState: effort = joint torque N m, or, with effort empty,
velocity = joint velocity rad/s for the servo's own velocity mode, PA10_vel) and, with
``platform: true``, the true platform motion ``/platform/motion``
(trajectory_msgs/MultiDOFJointTrajectory).

Lockstep (``mode: lockstep``, default): publish joint_states t_k (and /clock every
``clock_every`` steps), wait for the
command stamped t_k and (with a platform) /platform/motion stamped t_k, integrate t_k -> t_k+1 on
that motion, repeat, as fast as the graph answers. Motions stamped ahead of t_k are kept until their
cycle (the platform emulator's ``lead`` computes the next cycle's platform side while the arm
answers this one). A command missing for ``command_timeout`` s (wall clock) or malformed
(NaN/Inf, wrong length, wrong joint names) is dropped, counted, logged once, and replaced by the
safe command: ``hold`` (zero velocity through the servo's velocity loop, the arm stays put) or
``zero_torque``. Realtime (``mode: realtime``): a 500 Hz wall-clock timer publishes the state and
steps with the latest command. A state answered more than one period after it went out, or
never (``late_answers``), and a tick a whole period late (``overruns``) are ``deadline_misses``;
``held_ticks`` counts the ticks at which the previous state's answer was not there yet (the older
command held), and the counters end with the loop latency p50 / p99 / max (state out -> command in).
All timers of this node run on the steady wall clock, never on the simulated time it publishes.
"""
from __future__ import annotations

import math
import sys
import time

import numpy as np
import rclpy
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType, SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import MultiDOFJointTrajectory

from cuesim_bridge.kinematics import rotation_from_quaternion
from pa10_dynamics import JOINT_NAMES, BaseMotion, PA10Model
from pa10_ros import RECORDED_QOS_DEPTH, LeanExecutor
from pa10_sim.plant import EFFECTS, ArmCommand, ArmPlant, PlantConfig, PlantError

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
# Platform motions kept ahead of the current cycle (the emulator leads by 10 cycles in `pa10 experiment`).
MOTION_BUFFER_SIZE = 64
# Real time: a state still unanswered after this long (wall) counts as a missed deadline.
UNANSWERED_S = 0.1
# At the end of a run: wall-clock wait for the readers to acknowledge the last messages.
FLUSH_TIMEOUT_S = 2.0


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
        d("clock_every", 1, _descriptor(
            "publish /clock every this many steps (1: every step). Lockstep nodes pair messages by "
            "their stamps, not by ROS time, so a coarser clock only spares every use_sim_time node a "
            "callback per step; the platform emulator then needs a lead of at least clock_every - 1 steps",
            p.PARAMETER_INTEGER, low=1, high=1000))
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
        self.clock_every = value("clock_every")
        self.last_index = round(value("duration") / self.period_s) if value("duration") else None
        self.platform = value("platform")
        self._startup_subscribers = self._parse_subscribers(value("startup_subscribers"))
        config = PlantConfig.clean() if value("plant.clean") else PlantConfig.default().without(
            *[effect for effect in EFFECTS if not value(f"plant.{effect}")])
        self.model = PA10Model()
        self.plant = ArmPlant(self.model, config, np.random.default_rng(value("seed")))
        self.plant.reset(np.array(value("initial_position"), dtype=float))

        self.counters = dict(cycles=0, missing_commands=0, bad_commands=0, stale_messages=0,
                             bad_motion=0, deadline_misses=0, late_answers=0, overruns=0, held_ticks=0,
                             clock_resends=0)
        self.loop_latencies_s = []  # real time: state published -> its command received, wall s
        self._state_wall = {}       # real time: stamp -> wall time its state went out, until answered
        self._warned = set()
        self.finished = False
        self.exit_code = 0
        self.index = 0
        self._base = None      # BaseMotion of the current cycle (None: fixed level base)
        self._base_ns = 0
        self._motions = {}     # stamp ns -> BaseMotion received for this or a later cycle
        self._command = None   # lockstep: the command answering state t_k, once it arrived
        self._ready_wall = None
        self._latest_command = None
        self._latest_command_wall = -math.inf
        self._latest_command_ns = -1   # stamp of the state the latest command answers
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
        """/clock = the latest multiple of clock_every steps at or before t_k."""
        self._set_stamp(self._clock_msg.clock, (self.index - self.index % self.clock_every) * self.period_ns)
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
        if self.loop_latencies_s:
            latencies = np.array(self.loop_latencies_s) * 1e6
            self.counters.update({f"loop_latency_{name}_us": int(np.percentile(latencies, q))
                                  for name, q in (("p50", 50), ("p99", 99), ("max", 100))})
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
        elif self._state != "waiting":
            return
        elif self._command is None and now > self._deadline:
            self.counters["missing_commands"] += 1
            self._warn_once("missing", f"no command for t = {self._t_ns() / NS_PER_S:.3f} s "
                            f"within command_timeout; applying the safe command")
            self._command = self._safe_command()
            self._try_advance()
        elif self._motion_missing() and now > self._motion_deadline:
            hint = (f" (with clock_every = {self.clock_every} the platform emulator's lead must be at least "
                    f"{self.clock_every - 1} steps)" if self.clock_every > 1 else "")
            self._finish(1, f"no {self._motion_topic} for t = {self._t_ns() / NS_PER_S:.3f} s "
                         f"within platform_timeout{hint}")
        elif self._motion_missing() and now > self._clock_resend:
            # a /clock reader that matched just after t_k was sent never got it: send t_k again
            # (the platform answers a repeated stamp once more)
            self.counters["clock_resends"] += 1
            self._warn_once("clock_resend", f"no {self._motion_topic} for t = {self._t_ns() / NS_PER_S:.3f} s "
                            f"after {CLOCK_RESEND_S} s: /clock sent again")
            self._publish_clock()
            self._clock_resend = now + CLOCK_RESEND_S

    def _motion_missing(self) -> bool:
        return self.platform and self._t_ns() not in self._motions

    def _begin_cycle(self) -> None:
        """joint_states t_k and /clock t_k, then wait for the command and the platform motion of t_k."""
        self._publish_state()  # first: the controller's answer to it is the loop's critical path
        if self.index % self.clock_every == 0:
            self._publish_clock()
        self._state = "waiting"
        self._command = None
        now = time.monotonic()
        self._motion_deadline = now + self.get_parameter("platform_timeout").value
        self._clock_resend = now + CLOCK_RESEND_S
        self._start_command_wait(now)

    def _start_command_wait(self, now: float) -> None:
        # The controller answers once it has the base sensors' reading of t_k, which follows the
        # platform motion of t_k: the command timeout runs from when that motion is here.
        self._deadline = (now + self.get_parameter("command_timeout").value if not self._motion_missing()
                          else math.inf)

    def _on_motion(self, msg: MultiDOFJointTrajectory) -> None:
        stamp = stamp_ns(msg.header.stamp)
        base = self._base_motion(msg)
        if base is None:
            return
        if self.mode == "realtime":
            # kept by stamp: a leading emulator's motion waits for its tick (_realtime_base)
            self._motions[stamp] = base
            if len(self._motions) > MOTION_BUFFER_SIZE:
                del self._motions[min(self._motions)]
            return
        if stamp < self._t_ns() or (stamp == self._t_ns() and self._state not in ("starting", "waiting")):
            self.counters["stale_messages"] += 1
            return
        if stamp in self._motions:
            return  # a repeated answer to a re-sent /clock tick
        if len(self._motions) >= MOTION_BUFFER_SIZE:
            self.counters["stale_messages"] += 1
            self._warn_once("motion_ahead", f"{self._motion_topic} runs more than {MOTION_BUFFER_SIZE} "
                            "cycles ahead; dropping the newest")
            return
        self._motions[stamp] = base
        if self._state == "waiting" and stamp == self._t_ns():
            self._start_command_wait(time.monotonic())
            self._try_advance()

    def _on_command(self, msg: JointState) -> None:
        try:
            command = command_from_message(msg)
        except PlantError as error:
            command = None
            self.counters["bad_commands"] += 1
            self._warn_once("bad", f"malformed command dropped: {error}")
        if self.mode == "realtime":
            if command is not None:
                now = time.monotonic()
                self._latest_command, self._latest_command_wall = command, now
                self._latest_command_ns = stamp = stamp_ns(msg.header.stamp)
                sent = self._state_wall.pop(stamp, None)
                if sent is not None:  # the control loop: state out -> its command in
                    self.loop_latencies_s.append(now - sent)
                    if now - sent > self.period_s:
                        self._count_late_answer()
            return
        if self._state != "waiting" or self._command is not None or stamp_ns(msg.header.stamp) != self._t_ns():
            self.counters["stale_messages"] += 1
            return
        # A malformed answer to this state will not be followed by a good one: go safe now.
        self._command = command if command is not None else self._safe_command()
        self._try_advance()

    def _try_advance(self) -> None:
        if self._command is None or self._motion_missing():
            return
        self._base = self._motions.pop(self._t_ns()) if self.platform else None
        self._advance(self._command)

    def _advance(self, command: ArmCommand) -> None:
        """Integrate t_k -> t_k+1 on the base motion of t_k; then the next cycle, or the end."""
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
            self._tick_origin = self._tick_due = now
        else:
            # A tick a whole period late is an overrun (the timer skipped a tick; the schedule is
            # re-based so that one overrun counts once) and a missed deadline.
            self._tick_due += self.period_s
            if now - self._tick_due > self.period_s:
                self.counters["overruns"] += 1
                self.counters["deadline_misses"] += 1
                self._tick_due = now
            if self._latest_command_ns != self._t_ns() - self.period_ns:
                self.counters["held_ticks"] += 1  # the previous state's answer is not here yet
            for stamp in [s for s, sent in self._state_wall.items() if now - sent > UNANSWERED_S]:
                del self._state_wall[stamp]
                self._count_late_answer()  # never answered
        self._publish_state()
        self._state_wall[self._t_ns()] = time.monotonic()
        command = self._latest_command
        if command is None or now - self._latest_command_wall > self.get_parameter(
                "command_timeout").value:
            self.counters["missing_commands"] += 1
            command = self._safe_command()
        self.plant.step(command, self._realtime_base() if self.platform else None, self.period_s)
        if self.index % self.clock_every == 0:
            # after the state and the step: the ticks of every use_sim_time node (and the
            # platform side's work they start) come after the controller has the state
            self._publish_clock()
        self.index += 1
        if self.last_index is not None and self.index > self.last_index:
            self._finish(0, f"run complete at t = {self.last_index * self.period_s:.3f} s")

    def flush(self, timeout_s: float) -> bool:
        """Wait (at most timeout_s) until every reader acknowledged every state and clock message,
        so that exiting right after the last tick loses none (in real time nothing waits for the
        last state's answer). True if all were acknowledged."""
        timeout = Duration(nanoseconds=int(timeout_s * NS_PER_S))
        return all([publisher.wait_for_all_acked(timeout) for publisher in (self._state_pub, self._clock_pub)])

    def _count_late_answer(self) -> None:
        """A state answered more than one period after it went out, or never: a missed deadline."""
        self.counters["late_answers"] += 1
        self.counters["deadline_misses"] += 1

    def _base_motion(self, msg):
        """BaseMotion of a /platform/motion message; None (counted, logged once) if malformed."""
        try:
            return base_motion_from_message(msg, self.model.params.offset_x)
        except PlantError as error:
            self.counters["bad_motion"] += 1
            self._warn_once("motion", f"platform motion dropped: {error}")
            return None

    def _realtime_base(self):
        """The platform motion of this tick: the sample stamped t_k, else the newest earlier one
        extrapolated to t_k (within 0.1 s), else a fixed base (logged once)."""
        t_ns = self._t_ns()
        for stamp in [s for s in self._motions if s <= t_ns]:
            self._base, self._base_ns = self._motions.pop(stamp), stamp
        if self._base is None:
            self._warn_once("no_motion", "no platform motion yet: level fixed base")
            return None
        behind = t_ns - self._base_ns
        return self._base.extrapolate(behind / NS_PER_S) if 0 < behind < NS_PER_S // 10 else self._base


def main(args=None) -> int:
    rclpy.init(args=args)
    node = None
    code = 0
    try:
        node = ArmSimNode()
        # one executor (rclpy.spin_once would re-add the node); lean: see pa10_ros.executor
        executor = LeanExecutor()
        executor.add_node(node)
        while rclpy.ok() and not node.finished:
            executor.spin_once(timeout_sec=0.1)
        code = node.exit_code
        node.flush(FLUSH_TIMEOUT_S)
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
