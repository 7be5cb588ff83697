"""``cuesim_bridge_node`` (node /platform/cuesim_bridge): commands the disturbance to the platform.

- Generates ``trajectory`` (``trajectories`` registry; ``seed``, ``duration``), or replays the
  platform motion of ``replay_bag`` (``replay``), at the 33 Hz command schedule t = 0.03 n in sim
  time. On each /clock tick t it sends the commands stamped <= t + ``send_ahead`` (default one
  platform cycle); the emulator needs a command only 0.27 s after its stamp, so the lockstep
  never waits for the bridge.
- Every command passes ``EnvelopeLimiter`` (Table 6.1): nothing beyond the envelope or its rates is
  ever sent; it logs when limiting starts (at most once per ``limit_log_period`` s, rclpy's
  ``throttle_duration_sec``), counts every episode (``limit_episodes``) and publishes the counts.
- UDP ports: ``port`` / ``emulator_port`` -1 (default) = derived from ROS_DOMAIN_ID
  (``config.udp_ports``), so graphs in different domains never collide; a port taken is refused
  with one line.
- Publishes (namespace /platform):
  ``state``: geometry_msgs/PoseStamped, the pose MEASURED by the platform, read back over UDP
  (frame "world", stamp = the platform cycle it was measured at; published on the next /clock tick);
  ``command``: geometry_msgs/PoseStamped, the pose sent (after limiting), stamped with its sim time;
  ``diagnostics``: diagnostic_msgs/DiagnosticArray, limiter and link counters.
"""
from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock

from pa10_graph import CLOCK_SUBSCRIPTION_DEPTH, DIAGNOSTICS_QOS_DEPTH, RECORDED_QOS_DEPTH, ParameterSchema, stamp_to_ns
from pa10_ros import StartupGate, declare_from_schema, run_node

from .commander import PlatformCommander
from .common_node import diagnostics, pose_stamped, resolve_port
from .config import AXES, NS_PER_S
from .link import UdpLink
from .protocol import TYPE_MEASURED, encode_command
from .replay import load_bag_trajectory
from .trajectories import make_platform_trajectory

SCHEMA = ParameterSchema.load(Path(__file__).with_name("bridge_node.params.yaml"))


class CueSimBridgeNode(Node):
    """See the module docstring. kwargs go to rclpy's Node (context, parameter_overrides, ...)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("cuesim_bridge", **kwargs)
        p = declare_from_schema(self, SCHEMA)
        self.params = p
        trajectory: Any
        if p["replay_bag"]:
            trajectory = load_bag_trajectory(p["replay_bag"], p["replay_topic"] or None)
        else:
            trajectory = make_platform_trajectory(p["trajectory"], duration=p["duration"], seed=p["seed"])
        self._ahead_ns = int(round(p["send_ahead"] * NS_PER_S))
        self.commander = PlatformCommander(trajectory)
        emulator_port = resolve_port(p["emulator_port"], 0)
        self.link = UdpLink(p["host"], resolve_port(p["port"], 1), p["emulator_host"], emulator_port, TYPE_MEASURED)
        self.counts = {"state_published": 0, "limit_episodes": 0}
        self._sequence = 0
        self._limiting = False
        self._next_diagnostics_ns = 0
        self.state_publisher = self.create_publisher(PoseStamped, "state", RECORDED_QOS_DEPTH)
        self.command_publisher = self.create_publisher(PoseStamped, "command", RECORDED_QOS_DEPTH)
        self.diagnostics_publisher = self.create_publisher(DiagnosticArray, "diagnostics", DIAGNOSTICS_QOS_DEPTH)
        self._gate = StartupGate(self, p["startup_subscribers"], [self.state_publisher, self.command_publisher])
        self.create_subscription(Clock, p["clock_topic"], self._on_clock,
                                 QoSProfile(depth=CLOCK_SUBSCRIPTION_DEPTH, reliability=ReliabilityPolicy.RELIABLE))
        self.get_logger().info(f"commanding {trajectory} to {p['emulator_host']}:{emulator_port} "
                               f"from UDP {self.link.host}:{self.link.port}")
        # Nothing is sent before the first /clock tick: the emulator may start after the bridge,
        # and it needs the command stamped 0 only at t = 0.27 s (transport delay - one period).

    def _send_until(self, limit_ns: int) -> None:
        """Send every scheduled command stamped <= limit_ns, in order, none skipped: commands are a
        function of the schedule only (if the first ticks were missed, the emulator still uses the
        commands it needs 0.27 s after their stamps, and counts as late those it cannot)."""
        for command in self.commander.due(limit_ns):
            stamp_s, result = command.stamp_ns / NS_PER_S, command.result
            if command.rejected:
                self.get_logger().error(f"t={stamp_s:.3f} s: trajectory pose not finite; holding the last pose "
                                        "(counted: rejected)", throttle_duration_sec=self.params["limit_log_period"])
            if result.limited and not self._limiting:
                self.counts["limit_episodes"] += 1
                axes = [a for a, c, r in zip(AXES, result.position_clamped, result.rate_limited) if c or r]
                self.get_logger().warning(
                    f"t={stamp_s:.3f} s: command limited to the Table 6.1 envelope on {', '.join(axes)} (episode "
                    f"{self.counts['limit_episodes']}; counts so far: {self.limit_summary()}; at most one such "
                    f"line per {self.params['limit_log_period']} s)", throttle_duration_sec=self.params["limit_log_period"])
            self._limiting = result.limited
            self.link.send(encode_command(self._sequence, command.stamp_ns, result.pose))
            self._sequence = (self._sequence + 1) & 0xFFFFFFFF
            self._gate.publish(self.command_publisher, pose_stamped(command.stamp_ns, result.pose))

    def limit_summary(self) -> str:
        counts = self.commander.limits
        parts = [f"{axis}: clamp {int(c)} rate {int(r)}" for axis, c, r in
                 zip(AXES, counts.position_clamped, counts.rate_limited) if c or r]
        return f"{counts.limited_commands}/{counts.commands} limited" + (f" ({'; '.join(parts)})" if parts else "")

    def stop_summary(self) -> str:
        return f"limiter: {self.limit_summary()} in {self.counts['limit_episodes']} episodes; counts: {self.all_counts()}"

    def _on_clock(self, msg: Clock) -> None:
        t_ns = stamp_to_ns(msg.clock)
        for packet in self.link.receive():        # decoded packets are finite (protocol checks)
            self._gate.publish(self.state_publisher, pose_stamped(packet.stamp_ns, packet.pose))
            self.counts["state_published"] += 1
        self._send_until(t_ns + self._ahead_ns)
        if t_ns >= self._next_diagnostics_ns:
            self._next_diagnostics_ns = t_ns + int(self.params["diagnostics_period"] * NS_PER_S)
            self.diagnostics_publisher.publish(diagnostics(t_ns, "cuesim_bridge", self.all_counts(), PROBLEMS))

    def all_counts(self) -> dict[str, int]:
        counts = {f"link_{k}": v for k, v in self.link.counts.as_dict().items()}
        counts.update(self.counts, rejected=self.commander.rejected)
        counts.update({f"limiter_{k}": v for k, v in self.commander.limits.as_dict().items()})
        return counts

    def destroy_node(self) -> None:
        self.link.close()
        super().destroy_node()


PROBLEMS = ("link_malformed", "link_foreign", "rejected", "limiter_limited_commands")


def main(args: list[str] | None = None) -> int:
    return run_node(CueSimBridgeNode, args)


if __name__ == "__main__":
    sys.exit(main())
