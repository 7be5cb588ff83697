"""``cuesim_emulator`` (node /platform/cuesim_emulator): stands in for the CueSim control box.

- UDP server (``host``:``port``, loopback by default) receiving COMMAND packets only from
  ``peer_host``:``peer_port`` (the bridge); foreign and malformed datagrams are counted and dropped.
- On every /clock tick t (sim time) it feeds the commands stamped <= t + lead to ``PlatformEmulator``
  and publishes ``motion`` (/platform/motion, trajectory_msgs/MultiDOFJointTrajectory: one point,
  joint_names ["platform"], frame "world", transforms[0] = platform-centre pose, velocities[0] and
  accelerations[0] = (linear, angular) in the world frame, header stamp t; with ``lead`` > 0 every
  stamp t + j ``tick`` up to t + lead not published yet). ``lead`` (s, default 0) lets a lockstep
  graph compute the platform side of the next arm cycles while the arm answers this one: the
  platform's motion depends only on the commands, which the bridge sends ``send_ahead`` before their
  stamps, so motion(t + lead) is known at t whenever lead < send_ahead. ``tick`` is the sim's /clock
  step (the grid of the motions published ahead). ``pa10 experiment`` sets lead to ten arm periods
  (20 ms): the slack that keeps the platform side ahead of the arm through scheduling jitter.
- Every platform cycle (a multiple of 0.03 s) it replies with a MEASURED packet (pose at that time).
- Lockstep determinism: if a command the 33 Hz schedule says exists is needed for motion(t)
  (stamp < t - delay + T) and has not arrived, it waits for it (``command_timeout``, wall clock),
  counting waits and misses; after ``max_missed`` consecutive misses it stops waiting until the
  next command arrives (the bridge is gone).
- ``diagnostics`` (/platform/diagnostics, diagnostic_msgs/DiagnosticArray): its counters.
"""
from __future__ import annotations

import time

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Transform, Twist
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint

from pa10_ros import RECORDED_QOS_DEPTH

from .common_node import ParameterSpec, declare_parameters, diagnostics, ns_to_time_msg, run_node, time_msg_to_ns
from .config import NS_PER_S, LinkTiming, MotionQueueing
from .errors import LateCommandError
from .link import UdpLink
from .platform import PlatformEmulator, PlatformMotion
from .protocol import TYPE_COMMAND, encode_measured

_MAX_PENDING = 1000   # commands buffered ahead of the clock; more is a misbehaving peer


def _non_empty(value):
    return None if value else "must not be empty"


def motion_message(motion: PlatformMotion) -> MultiDOFJointTrajectory:
    """PlatformMotion -> /platform/motion message (docs/ARCHITECTURE.md)."""
    msg = MultiDOFJointTrajectory()
    msg.header.stamp = ns_to_time_msg(motion.stamp_ns)
    msg.header.frame_id = "world"
    msg.joint_names = ["platform"]
    transform = Transform()
    t, q = transform.translation, transform.rotation
    t.x, t.y, t.z = (float(v) for v in motion.position_platform_in_world)
    q.x, q.y, q.z, q.w = (float(v) for v in motion.quaternion_xyzw)
    velocity, acceleration = Twist(), Twist()
    for twist, linear, angular in ((velocity, motion.linear_velocity_in_world, motion.angular_velocity_in_world),
                                   (acceleration, motion.linear_acceleration_in_world,
                                    motion.angular_acceleration_in_world)):
        twist.linear.x, twist.linear.y, twist.linear.z = (float(v) for v in linear)
        twist.angular.x, twist.angular.y, twist.angular.z = (float(v) for v in angular)
    msg.points = [MultiDOFJointTrajectoryPoint(transforms=[transform], velocities=[velocity],
                                               accelerations=[acceleration])]
    return msg


class CueSimEmulatorNode(Node):
    """See the module docstring. kwargs go to rclpy's Node (context, parameter_overrides, ...)."""

    def __init__(self, **kwargs):
        super().__init__("cuesim_emulator", **kwargs)
        defaults = MotionQueueing.default()
        p = declare_parameters(self, {
            "host": ParameterSpec("127.0.0.1", "local address the UDP server binds", check=_non_empty),
            "port": ParameterSpec(47800, "UDP port of the server (0: ephemeral)", value_range=(0, 65535)),
            "peer_host": ParameterSpec("127.0.0.1", "the only host commands are accepted from", check=_non_empty),
            "peer_port": ParameterSpec(47801, "the only UDP port commands are accepted from; replies go there "
                                       "(0: any port of peer_host, replies to the last sender)", value_range=(0, 65535)),
            "clock_topic": ParameterSpec("/clock", "sim-time clock topic", check=_non_empty),
            "lead": ParameterSpec(0.0, "publish the motion this far ahead of /clock (lockstep pipelining; "
                                  "must stay below the bridge's send_ahead)", "s", (0.0, 0.025)),
            "tick": ParameterSpec(0.002, "the /clock step of the sim: grid of the motions published ahead",
                                  "s", (0.0001, 1.0)),
            "require_commands": ParameterSpec(True, "expect the 33 Hz command stream from t = 0 (wait for it)"),
            "command_timeout": ParameterSpec(1.0, "wall-clock wait for a needed command before counting it missed",
                                             "s", (0.0, 60.0), read_only=False),
            "max_missed": ParameterSpec(3, "consecutive missed commands after which waiting stops", "",
                                        (1, 1000), read_only=False),
            "transport_delay": ParameterSpec(defaults.transport_delay_s, "motion-queueing transport delay "
                                             "(>= one command period)", "s", (0.03, 5.0)),
            "natural_frequency": ParameterSpec(defaults.natural_frequency_rad_s, "actuator filter natural frequency",
                                               "rad/s", (0.1, 1000.0)),
            "damping_ratio": ParameterSpec(defaults.damping_ratio, "actuator filter damping ratio (>= 1)", "",
                                           (1.0, 10.0)),
            "diagnostics_period": ParameterSpec(1.0, "sim-time period of /platform/diagnostics", "s", (0.01, 3600.0)),
        })
        self.params = p
        self.timing = LinkTiming.default()
        self._period_ns = self.timing.command_period_ns
        self.emulator = PlatformEmulator(MotionQueueing(p["transport_delay"], p["natural_frequency"],
                                                        p["damping_ratio"]), timing=self.timing)
        self.link = UdpLink(p["host"], p["port"], p["peer_host"], p["peer_port"], TYPE_COMMAND)
        self.pending: dict[int, object] = {}
        self.counts = {"late": 0, "duplicate": 0, "overflow": 0, "waits": 0, "missed": 0,
                       "clock_backwards": 0, "measured_sent": 0}
        self._next_expected_ns = 0           # next scheduled stamp neither fed nor counted missed
        self._streaming = bool(p["require_commands"])
        self._consecutive_missed = 0
        self._sequence = 0
        self._next_diagnostics_ns = 0
        self._lead_ns = round(p["lead"] * NS_PER_S)
        self._tick_ns = round(p["tick"] * NS_PER_S)
        self._published_ns = None            # stamp of the last motion published
        self.motion_publisher = self.create_publisher(MultiDOFJointTrajectory, "motion", RECORDED_QOS_DEPTH)
        self.diagnostics_publisher = self.create_publisher(DiagnosticArray, "diagnostics", 10)
        self.create_subscription(Clock, p["clock_topic"], self._on_clock,
                                 QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
        self.get_logger().info(f"CueSim emulator on UDP {self.link.host}:{self.link.port}, peer "
                               f"{p['peer_host']}:{p['peer_port']}, lag model {self.emulator.queueing}")

    # -- receiving -----------------------------------------------------------------------------
    def _drain(self) -> None:
        for packet in self.link.receive():
            if packet.stamp_ns in self.pending:
                self.counts["duplicate"] += 1
            elif len(self.pending) >= _MAX_PENDING:
                self.counts["overflow"] += 1
            else:
                self.pending[packet.stamp_ns] = packet.pose

    def _wait_for(self, stamp_ns: int) -> bool:
        """Wait (bounded) until the command for stamp_ns is pending; True if it is."""
        self.counts["waits"] += 1
        # Sim time is frozen while we wait (the graph waits for us): only the wait is wall-clock.
        remaining = float(self.get_parameter("command_timeout").value)
        end = time.monotonic() + remaining
        while stamp_ns not in self.pending and remaining > 0.0:
            self.link.wait(remaining)
            self._drain()
            remaining = end - time.monotonic()
        return stamp_ns in self.pending

    def _await_needed(self, t_ns: int) -> None:
        bound = self.emulator.needed_before_ns(t_ns)
        stamp = self._next_expected_ns
        while self._streaming and stamp < bound:
            if stamp in self.pending or self._wait_for(stamp):
                stamp += self._period_ns      # fed by _feed; look at the next scheduled one
                continue
            self.counts["missed"] += 1
            self._consecutive_missed += 1
            self.get_logger().warn(f"platform command for t={stamp / NS_PER_S:.3f} s missing "
                                   f"(waited {self.get_parameter('command_timeout').value} s)")
            self._next_expected_ns = stamp = stamp + self._period_ns
            if self._consecutive_missed >= self.get_parameter("max_missed").value:
                self._streaming = False
                self.get_logger().error("command stream lost; not waiting until the next command arrives")

    def _feed(self, t_ns: int) -> None:
        for stamp in sorted(s for s in self.pending if s <= t_ns):
            pose = self.pending.pop(stamp)
            try:
                self.emulator.command(stamp / NS_PER_S, pose)
            except LateCommandError as error:
                self.counts["late"] += 1
                self.get_logger().warn(f"dropped late command: {error}")
                continue
            self._next_expected_ns = max(self._next_expected_ns, stamp + self._period_ns)
            self._consecutive_missed = 0
            self._streaming = True

    # -- the cycle -----------------------------------------------------------------------------
    def _on_clock(self, msg: Clock) -> None:
        t_ns = time_msg_to_ns(msg.clock)
        targets = [t_ns + self._lead_ns]
        if self._lead_ns:
            # every tick up to t + lead not published yet (the first tick: t, t + tick, ...)
            first = t_ns if self._published_ns is None else self._published_ns + self._tick_ns
            targets = list(range(first, t_ns + self._lead_ns + 1, self._tick_ns)) or targets
        if targets[-1] < self.emulator.time_ns:
            self.counts["clock_backwards"] += 1
            return
        self._drain()
        for target_ns in targets:
            self._publish_motion(target_ns)

    def _publish_motion(self, t_ns: int) -> None:
        """Feed the commands needed for time t_ns, publish the motion at t_ns (a repeated t_ns is
        answered once more: the sim re-sends a /clock tick a late reader missed)."""
        self._await_needed(t_ns)
        self._feed(t_ns)
        motion = self.emulator.motion(t_ns / NS_PER_S)
        self.motion_publisher.publish(motion_message(motion))
        self._published_ns = t_ns
        if t_ns % self._period_ns == 0:
            if self.link.send(encode_measured(self._sequence, t_ns, motion.pose)):
                self.counts["measured_sent"] += 1
            self._sequence = (self._sequence + 1) & 0xFFFFFFFF
        if t_ns >= self._next_diagnostics_ns:
            self._next_diagnostics_ns = t_ns + int(self.params["diagnostics_period"] * NS_PER_S)
            self.diagnostics_publisher.publish(diagnostics(t_ns, "cuesim_emulator", self.all_counts(),
                                                           PROBLEMS))

    def all_counts(self) -> dict[str, int]:
        """Link, schedule and platform-limiter counters, flat."""
        counts = {f"link_{k}": v for k, v in self.link.counts.as_dict().items()}
        counts.update(self.counts)
        counts.update({f"platform_{k}": v for k, v in self.emulator.limits.as_dict().items()})
        return counts

    def destroy_node(self):
        self.link.close()
        return super().destroy_node()


PROBLEMS = ("link_malformed", "link_foreign", "late", "duplicate", "overflow", "missed", "platform_limited_commands")


def main(args=None) -> None:
    run_node(CueSimEmulatorNode, args)
