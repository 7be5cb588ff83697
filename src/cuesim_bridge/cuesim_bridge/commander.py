"""``PlatformCommander``: the bridge's command stream as a pure object (no sockets, no rclpy), so
the node and an in-process runner produce the very same commands.

Schedule: command n is stamped n * T (T = 0.03 s, section 6.1), its pose is the trajectory's
pose at that stamp after the Table 6.1 limiter. ``due(limit_ns)`` returns, in order, every command
stamped <= limit_ns not returned before. A trajectory pose the limiter rejects (non-finite) is
replaced by the previous command (hold) and counted in ``rejected``: a NaN never leaves.

In-process equivalent of the graph (docs/ARCHITECTURE.md, step 2), bit for bit::

    commander, emulator = PlatformCommander(trajectory), PlatformEmulator()
    for k in range(steps):
        for command in commander.due(k * 2_000_000 + 30_000_000):
            emulator.command(command.stamp_ns / 1e9, command.result.pose)
        motion = emulator.motion(k * 0.002)
"""
from __future__ import annotations

from typing import NamedTuple

from .config import NS_PER_S, LinkTiming
from .envelope import Envelope, EnvelopeLimiter, LimitResult
from .errors import CueSimError


class Command(NamedTuple):
    """One scheduled command: stamp_ns (int), result (LimitResult: pose sent and what was limited),
    rejected (True if the trajectory's pose was not finite and the previous pose was held)."""

    stamp_ns: int
    result: LimitResult
    rejected: bool


class PlatformCommander:
    """Args: trajectory (anything with ``sample(t) -> (pose, rate, acc)``), envelope (Table 6.1 by
    default), timing (data file by default)."""

    def __init__(self, trajectory, envelope: Envelope | None = None, timing: LinkTiming | None = None):
        self.trajectory = trajectory
        self.limiter = EnvelopeLimiter(envelope)
        self.timing = timing or LinkTiming.default()
        self._period_ns = self.timing.command_period_ns
        self.next_index = 0
        self.rejected = 0

    @property
    def limits(self):
        """``LimitCounts`` of the bridge-side limiter."""
        return self.limiter.counts

    def due(self, limit_ns: int) -> list[Command]:
        """Every command stamped <= limit_ns (ns) not returned yet, in stamp order."""
        commands = []
        dt = self._period_ns / NS_PER_S
        while self.next_index * self._period_ns <= limit_ns:
            stamp_ns = self.next_index * self._period_ns
            self.next_index += 1
            pose, _, _ = self.trajectory.sample(stamp_ns / NS_PER_S)
            try:
                commands.append(Command(stamp_ns, self.limiter.limit(pose, dt), False))
            except CueSimError:
                self.rejected += 1
                commands.append(Command(stamp_ns, self.limiter.limit(self.limiter.previous, dt), True))
        return commands
