"""``cuesim_emulator`` (node /platform/cuesim_emulator): stands in for the CueSim control box.

- UDP server (``host``:``port``, loopback by default; -1 = the ROS domain's port,
  ``config.udp_ports``) receiving COMMAND packets only from ``peer_host``:``peer_port`` (the bridge);
  foreign and malformed datagrams are counted and dropped.
- On every /clock tick t (sim time) it publishes ``motion`` (/platform/motion, the
  pa10_graph.motion layout, header stamp t; with ``lead`` > 0 every stamp t + j ``tick`` up to
  t + lead not published yet: a lockstep graph computes the platform side of the next arm cycles
  while the arm answers this one, since motion(t + lead) is known at t whenever lead < send_ahead).
  ``pa10 experiment`` sets lead to ten arm periods (20 ms).
- The policy (pending commands, lockstep waits, missed / late / duplicate / far-future counts,
  the measured replies every platform cycle) is ``cuesim_bridge.server.EmulatorServer``; this module
  declares the parameters (``emulator_node.params.yaml``), converts and publishes. Repeated warnings
  are throttled (``throttle_duration_sec``), every case counted.
- ``diagnostics`` (/platform/diagnostics, diagnostic_msgs/DiagnosticArray): its counters.
"""
from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from trajectory_msgs.msg import MultiDOFJointTrajectory

from pa10_graph import (
    CLOCK_SUBSCRIPTION_DEPTH,
    DIAGNOSTICS_QOS_DEPTH,
    RECORDED_QOS_DEPTH,
    ParameterSchema,
    PlatformMotionSample,
    serialize_platform_motion,
    stamp_to_ns,
)
from pa10_ros import StartupGate, declare_from_schema, run_node

from .common_node import diagnostics, resolve_port
from .config import NS_PER_S, LinkTiming, MotionQueueing
from .link import UdpLink
from .platform import PlatformEmulator, PlatformMotion
from .protocol import TYPE_COMMAND
from .server import EmulatorServer

SCHEMA = ParameterSchema.load(Path(__file__).with_name("emulator_node.params.yaml"))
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


class CueSimEmulatorNode(Node):
    """See the module docstring. kwargs go to rclpy's Node (context, parameter_overrides, ...)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("cuesim_emulator", **kwargs)
        p = declare_from_schema(self, SCHEMA)
        self.params = p
        self.timing = LinkTiming.default()
        self.emulator = PlatformEmulator(MotionQueueing(p["transport_delay"], p["natural_frequency"],
                                                        p["damping_ratio"]), timing=self.timing)
        peer_port = resolve_port(p["peer_port"], 1)
        self.link = UdpLink(p["host"], resolve_port(p["port"], 0), p["peer_host"], peer_port, TYPE_COMMAND)
        self.server = EmulatorServer(
            self.emulator, self.link, require_commands=p["require_commands"], command_timeout_s=p["command_timeout"],
            max_missed=p["max_missed"], lead_ns=round(p["lead"] * NS_PER_S), tick_ns=round(p["tick"] * NS_PER_S),
            max_ahead_ns=round(p["max_ahead"] * NS_PER_S), warn=self._warn, error=self._error)
        self.add_post_set_parameters_callback(self._on_parameters_set)
        self._next_diagnostics_ns = 0
        self.motion_publisher = self.create_publisher(MultiDOFJointTrajectory, "motion", RECORDED_QOS_DEPTH)
        self.diagnostics_publisher = self.create_publisher(DiagnosticArray, "diagnostics", DIAGNOSTICS_QOS_DEPTH)
        self._gate = StartupGate(self, p["startup_subscribers"], [self.motion_publisher])
        self.create_subscription(Clock, p["clock_topic"], self._on_clock,
                                 QoSProfile(depth=CLOCK_SUBSCRIPTION_DEPTH, reliability=ReliabilityPolicy.RELIABLE))
        self.get_logger().info(f"CueSim emulator on UDP {self.link.host}:{self.link.port}, peer "
                               f"{p['peer_host']}:{peer_port}, lag model {self.emulator.queueing}")

    @property
    def pending(self) -> dict[int, Any]:
        return self.server.pending

    def all_counts(self) -> dict[str, int]:
        return self.server.all_counts()

    def stop_summary(self) -> str:
        return f"counts: {self.all_counts()}"

    def _warn(self, text: str) -> None:
        self.get_logger().warning(text, throttle_duration_sec=LOG_THROTTLE_S)

    def _error(self, text: str) -> None:
        self.get_logger().error(text)

    def _on_parameters_set(self, parameters: list[Parameter]) -> None:
        for parameter in parameters:
            if parameter.name == "command_timeout":
                self.server.command_timeout_s = float(parameter.value)
            elif parameter.name == "max_missed":
                self.server.max_missed = int(parameter.value)

    def _on_clock(self, msg: Clock) -> None:
        for motion in self.server.on_clock(stamp_to_ns(msg.clock)):
            # pre-serialized (pa10_graph.cdr): rclpy's conversion of this nested message costs more
            self._gate.publish(self.motion_publisher, serialize_platform_motion(motion_sample(motion)))
            t_ns = motion.stamp_ns
            if t_ns >= self._next_diagnostics_ns:
                self._next_diagnostics_ns = t_ns + int(self.params["diagnostics_period"] * NS_PER_S)
                self.diagnostics_publisher.publish(diagnostics(t_ns, "cuesim_emulator", self.all_counts(), PROBLEMS))

    def destroy_node(self) -> None:
        self.link.close()
        super().destroy_node()


PROBLEMS = ("link_malformed", "link_foreign", "late", "duplicate", "overflow", "far_future", "missed",
            "platform_limited_commands")


def main(args: list[str] | None = None) -> int:
    return run_node(CueSimEmulatorNode, args)


if __name__ == "__main__":
    sys.exit(main())
