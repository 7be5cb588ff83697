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
- A command lost on the link (a later one fed past its stamp) is counted ``missed``; a command
  stamped more than ``max_ahead`` s ahead is dropped and counted ``far_future`` (the pending table
  is bounded); repeated warnings are throttled (``throttle_duration_sec``), every case counted.
- UDP ports: ``port`` / ``peer_port`` -1 (default) = derived from ROS_DOMAIN_ID (``config.udp_ports``).
- ``diagnostics`` (/platform/diagnostics, diagnostic_msgs/DiagnosticArray): its counters.
"""
from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any

from builtin_interfaces.msg import Duration, Time
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Quaternion, Transform, Twist, Vector3
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Header
from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint

from pa10_graph import (
    CLOCK_SUBSCRIPTION_DEPTH,
    DIAGNOSTICS_QOS_DEPTH,
    RECORDED_QOS_DEPTH,
    MotionTypes,
    ParameterSchema,
    PlatformMotionSample,
    encode_platform_motion,
    fill_platform_motion,
    stamp_to_ns,
)
from pa10_ros import declare_from_schema, run_node

from .common_node import diagnostics, resolve_port
from .config import NS_PER_S, LinkTiming, MotionQueueing
from .errors import LateCommandError
from .link import UdpLink
from .platform import PlatformEmulator, PlatformMotion
from .protocol import TYPE_COMMAND, encode_measured

SCHEMA = ParameterSchema.load(Path(__file__).with_name("emulator_node.params.yaml"))
_MAX_PENDING = 1000   # commands buffered ahead of the clock; more is a misbehaving peer
MOTION_TYPES = MotionTypes(MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint, Transform, Twist, Vector3,
                           Quaternion, Header, Time, Duration)
LOG_THROTTLE_S = 5.0  # at most one line per this many wall seconds for each repeated warning


def _xyz(v: Any) -> tuple[float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]))


def motion_sample(motion: PlatformMotion) -> PlatformMotionSample:
    """PlatformMotion -> the /platform/motion sample (pa10_graph.motion layout)."""
    q = motion.quaternion_xyzw
    return PlatformMotionSample(
        motion.stamp_ns, _xyz(motion.position_platform_in_world), (float(q[0]), float(q[1]), float(q[2]), float(q[3])),
        _xyz(motion.linear_velocity_in_world), _xyz(motion.angular_velocity_in_world),
        _xyz(motion.linear_acceleration_in_world), _xyz(motion.angular_acceleration_in_world))


def motion_message(motion: PlatformMotion) -> MultiDOFJointTrajectory:
    """PlatformMotion -> a new /platform/motion message."""
    return encode_platform_motion(motion_sample(motion), MOTION_TYPES)


class CueSimEmulatorNode(Node):
    """See the module docstring. kwargs go to rclpy's Node (context, parameter_overrides, ...)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("cuesim_emulator", **kwargs)
        p = declare_from_schema(self, SCHEMA)
        self.params = p
        self.timing = LinkTiming.default()
        self._period_ns = self.timing.command_period_ns
        self.emulator = PlatformEmulator(MotionQueueing(p["transport_delay"], p["natural_frequency"],
                                                        p["damping_ratio"]), timing=self.timing)
        peer_port = resolve_port(p["peer_port"], 1)
        self.link = UdpLink(p["host"], resolve_port(p["port"], 0), p["peer_host"], peer_port, TYPE_COMMAND)
        self.pending: dict[int, Any] = {}
        self.counts = {"late": 0, "duplicate": 0, "overflow": 0, "far_future": 0, "waits": 0, "missed": 0,
                       "clock_backwards": 0, "measured_sent": 0}
        self._next_expected_ns = 0           # next scheduled stamp neither fed nor counted missed
        self._streaming = bool(p["require_commands"])
        self._consecutive_missed = 0
        self._sequence = 0
        self._next_diagnostics_ns = 0
        self._lead_ns = round(p["lead"] * NS_PER_S)
        self._tick_ns = round(p["tick"] * NS_PER_S)
        self._max_ahead_ns = round(p["max_ahead"] * NS_PER_S)
        self._published_ns: int | None = None  # stamp of the last motion published
        self._motion_msg: MultiDOFJointTrajectory | None = None  # refilled for every publish
        self.motion_publisher = self.create_publisher(MultiDOFJointTrajectory, "motion", RECORDED_QOS_DEPTH)
        self.diagnostics_publisher = self.create_publisher(DiagnosticArray, "diagnostics", DIAGNOSTICS_QOS_DEPTH)
        self.create_subscription(Clock, p["clock_topic"], self._on_clock,
                                 QoSProfile(depth=CLOCK_SUBSCRIPTION_DEPTH, reliability=ReliabilityPolicy.RELIABLE))
        self.get_logger().info(f"CueSim emulator on UDP {self.link.host}:{self.link.port}, peer "
                               f"{p['peer_host']}:{peer_port}, lag model {self.emulator.queueing}")

    # -- receiving -----------------------------------------------------------------------------
    def _drain(self) -> None:
        horizon_ns = max(self.emulator.time_ns, 0) + self._max_ahead_ns
        for packet in self.link.receive():
            if packet.stamp_ns > horizon_ns:
                self.counts["far_future"] += 1
                self.get_logger().warning(
                    f"command stamped {packet.stamp_ns / NS_PER_S:.3f} s dropped: more than max_ahead = "
                    f"{self.params['max_ahead']} s ahead (counted: far_future)", throttle_duration_sec=LOG_THROTTLE_S)
            elif packet.stamp_ns in self.pending:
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
            self.get_logger().warning(f"platform command for t={stamp / NS_PER_S:.3f} s missing (waited "
                                      f"{self.get_parameter('command_timeout').value} s; counted: missed)",
                                      throttle_duration_sec=LOG_THROTTLE_S)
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
                self.get_logger().warning(f"dropped late command: {error} (counted: late)",
                                          throttle_duration_sec=LOG_THROTTLE_S)
                continue
            self._count_skipped(stamp)
            self._next_expected_ns = max(self._next_expected_ns, stamp + self._period_ns)
            self._consecutive_missed = 0
            self._streaming = True

    def _count_skipped(self, stamp_ns: int) -> None:
        """Scheduled commands before ``stamp_ns`` that never came (lost on the link) are missed:
        counted, once each, when a later command is fed past them."""
        if not self._streaming or stamp_ns <= self._next_expected_ns:
            return
        skipped = (stamp_ns - self._next_expected_ns) // self._period_ns
        if skipped > 0:
            self.counts["missed"] += skipped
            self.get_logger().warning(f"{skipped} platform command(s) before t={stamp_ns / NS_PER_S:.3f} s never "
                                      "arrived (counted: missed)", throttle_duration_sec=LOG_THROTTLE_S)

    def stop_summary(self) -> str:
        return f"counts: {self.all_counts()}"

    # -- the cycle -----------------------------------------------------------------------------
    def _on_clock(self, msg: Clock) -> None:
        t_ns = stamp_to_ns(msg.clock)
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
        if self._motion_msg is None:
            self._motion_msg = motion_message(motion)
        else:
            fill_platform_motion(self._motion_msg, motion_sample(motion))
        self.motion_publisher.publish(self._motion_msg)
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

    def destroy_node(self) -> None:
        self.link.close()
        super().destroy_node()


PROBLEMS = ("link_malformed", "link_foreign", "late", "duplicate", "overflow", "far_future", "missed",
            "platform_limited_commands")


def main(args: list[str] | None = None) -> int:
    return run_node(CueSimEmulatorNode, args)


if __name__ == "__main__":
    sys.exit(main())
