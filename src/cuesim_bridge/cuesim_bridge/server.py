"""``EmulatorServer``: the emulator node's policy as a library object (no rclpy): the UDP command
stream of the bridge -> ``PlatformEmulator`` -> the motions to publish on each /clock tick.

- ``drain()`` takes every datagram the link has: a command stamped more than ``max_ahead_ns``
  ahead of the platform's time is dropped (``far_future``), a repeated stamp is a ``duplicate``,
  more than ``MAX_PENDING`` waiting commands an ``overflow``; the pending table is bounded.
- ``on_clock(t_ns)`` returns the PlatformMotions to publish for the tick: t + lead (with a lead,
  every ``tick_ns`` up to t + lead not published yet); a tick behind the platform's time is
  counted (``clock_backwards``) and answered with nothing.
- Lockstep determinism: a command the 33 Hz schedule says exists, needed for the motion (stamp <
  t - delay + T), that has not arrived is waited for (``command_timeout_s``, wall clock: sim time is
  frozen while the graph waits), counting ``waits`` and ``missed``; after ``max_missed``
  consecutive misses the server stops waiting until the next command arrives. A command lost on the
  link (a later one fed past its stamp) is counted ``missed`` without a wait.
- Every platform cycle (a multiple of the command period) the measured pose goes back over UDP.
Warnings go to ``warn(text)`` (the node throttles them), the loss of the stream to ``error(text)``.
"""
from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from typing import Any

from .config import NS_PER_S
from .errors import LateCommandError
from .link import UdpLink
from .platform import PlatformEmulator, PlatformMotion
from .protocol import encode_measured

MAX_PENDING = 1000   # commands buffered ahead of the clock; more is a misbehaving peer


class EmulatorServer:
    """See the module docstring. ``command_timeout_s`` and ``max_missed`` may be changed at any time."""

    def __init__(self, emulator: PlatformEmulator, link: UdpLink, *, require_commands: bool = True,
                 command_timeout_s: float = 1.0, max_missed: int = 3, lead_ns: int = 0, tick_ns: int = 2_000_000,
                 max_ahead_ns: int = 10 * NS_PER_S, warn: Callable[[str], None] = lambda text: None,
                 error: Callable[[str], None] = lambda text: None) -> None:
        self.emulator, self.link = emulator, link
        self.command_timeout_s, self.max_missed = command_timeout_s, max_missed
        self._lead_ns, self._tick_ns, self._max_ahead_ns = lead_ns, tick_ns, max_ahead_ns
        self._warn, self._error = warn, error
        self._period_ns = emulator.timing.command_period_ns
        self.pending: dict[int, Any] = {}
        self.counts = {"late": 0, "duplicate": 0, "overflow": 0, "far_future": 0, "waits": 0, "missed": 0,
                       "clock_backwards": 0, "measured_sent": 0}
        self._next_expected_ns = 0           # next scheduled stamp neither fed nor counted missed
        self._streaming = bool(require_commands)
        self._consecutive_missed = 0
        self._sequence = 0
        self.published_ns: int | None = None  # stamp of the last motion returned

    # -- receiving -----------------------------------------------------------------------------
    def drain(self) -> None:
        horizon_ns = max(self.emulator.time_ns, 0) + self._max_ahead_ns
        for packet in self.link.receive():
            if packet.stamp_ns > horizon_ns:
                self.counts["far_future"] += 1
                self._warn(f"command stamped {packet.stamp_ns / NS_PER_S:.3f} s dropped: more than max_ahead = "
                           f"{self._max_ahead_ns / NS_PER_S} s ahead (counted: far_future)")
            elif packet.stamp_ns in self.pending:
                self.counts["duplicate"] += 1
            elif len(self.pending) >= MAX_PENDING:
                self.counts["overflow"] += 1
            else:
                self.pending[packet.stamp_ns] = packet.pose

    def _wait_for(self, stamp_ns: int) -> bool:
        """Wait (bounded) until the command for stamp_ns is pending; True if it is."""
        self.counts["waits"] += 1
        # Sim time is frozen while we wait (the graph waits for us): only the wait is wall-clock.
        remaining = float(self.command_timeout_s)
        end = time.monotonic() + remaining
        while stamp_ns not in self.pending and remaining > 0.0:
            self.link.wait(remaining)
            self.drain()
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
            self._warn(f"platform command for t={stamp / NS_PER_S:.3f} s missing (waited {self.command_timeout_s} s; "
                       "counted: missed)")
            self._next_expected_ns = stamp = stamp + self._period_ns
            if self._consecutive_missed >= self.max_missed:
                self._streaming = False
                self._error("command stream lost; not waiting until the next command arrives")

    def _feed(self, t_ns: int) -> None:
        for stamp in sorted(s for s in self.pending if s <= t_ns):
            pose = self.pending.pop(stamp)
            try:
                self.emulator.command(stamp / NS_PER_S, pose)
            except LateCommandError as error:
                self.counts["late"] += 1
                self._warn(f"dropped late command: {error} (counted: late)")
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
            self._warn(f"{skipped} platform command(s) before t={stamp_ns / NS_PER_S:.3f} s never arrived "
                       "(counted: missed)")

    # -- the cycle -----------------------------------------------------------------------------
    def on_clock(self, t_ns: int) -> Iterator[PlatformMotion]:
        """The motions to publish for the /clock tick t_ns, in order (module docstring); a
        generator: publish each as it comes, before the next one (which may wait for a command)."""
        targets = [t_ns + self._lead_ns]
        if self._lead_ns:
            # every tick up to t + lead not published yet (the first tick: t, t + tick, ...)
            first = t_ns if self.published_ns is None else self.published_ns + self._tick_ns
            targets = list(range(first, t_ns + self._lead_ns + 1, self._tick_ns)) or targets
        if targets[-1] < self.emulator.time_ns:
            self.counts["clock_backwards"] += 1
            return
        self.drain()
        for target_ns in targets:
            yield self._motion(target_ns)

    def _motion(self, t_ns: int) -> PlatformMotion:
        """Feed the commands needed for time t_ns, the motion at t_ns (a repeated t_ns is answered
        once more: the sim re-sends a /clock tick a late reader missed), the measured reply."""
        self._await_needed(t_ns)
        self._feed(t_ns)
        motion = self.emulator.motion(t_ns / NS_PER_S)
        self.published_ns = t_ns
        if t_ns % self._period_ns == 0:
            if self.link.send(encode_measured(self._sequence, t_ns, motion.pose)):
                self.counts["measured_sent"] += 1
            self._sequence = (self._sequence + 1) & 0xFFFFFFFF
        return motion

    def all_counts(self) -> dict[str, int]:
        """Link, schedule and platform-limiter counters, flat."""
        counts = {f"link_{k}": v for k, v in self.link.counts.as_dict().items()}
        counts.update(self.counts)
        counts.update({f"platform_{k}": v for k, v in self.emulator.limits.as_dict().items()})
        return counts
