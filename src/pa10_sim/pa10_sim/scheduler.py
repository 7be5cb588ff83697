"""``SimLoop``: the sim's cycle policy as a pure class with an explicit ``now_s`` (no rclpy).

The ``pa10_sim`` node only converts messages and publishes; everything it decides lives here, so it
is unit-tested without DDS and an in-process lab can run the very same loop cycle by cycle.

Lockstep (``mode="lockstep"``, deterministic): ``tick(now_s)`` is the watchdog (called every
~20 ms by the node). Once started, a cycle publishes joint_states t_k (``SimOutputs.publish_state``)
and, every ``clock_every`` steps, /clock; it then waits for the command stamped t_k
(``on_command``) and, with a platform, the motion stamped t_k (``on_motion``; motions stamped
ahead are kept until their cycle, at most ``MOTION_BUFFER_SIZE``), integrates t_k -> t_k+1 and
goes on. A command missing for ``command_timeout_s`` (wall, from when the motion of t_k is here;
for t_0 on a moving base ``FIRST_COMMAND_TIMEOUT_S``: the platform side may still be starting)
is replaced by the safe command; a motion missing for ``platform_timeout_s`` fails the run (exit 1);
/clock t_k is sent again every ``CLOCK_RESEND_S`` while the motion is missing (a reader that
matched late never got it). A graph's first cycle (after the start-up wait, ``tick``) is primed:
/clock t_0 goes out first and the state t_0 only once the motion of t_0 is here, so the
controller's wall-clock wait for its IMU sample of t_0 never overlaps the platform side's start-up.

Real time (``mode="realtime"``): ``tick(now_s)`` is the 2 ms wall timer. Each tick publishes the
state t_k, steps with the latest command on the motion stamped t_k (else the newest earlier one,
extrapolated up to 0.1 s) and publishes /clock. SAFE STOP: when no command answered any of the last
``command_timeout_periods`` states (t_k - stamp of the latest command > that many periods: 3 =
6 ms by default), the arm goes on its safe hold (``safe_command``: the servo's zero-velocity hold, or
zero torque) until commands come back;
each entry into the safe hold is counted (``safe_stops``) and the first one logged. Counters:
``late_answers`` (a state answered more than one period after it went out, or never) and
``overruns`` (a tick a whole period late) are ``deadline_misses``; ``lost_periods`` counts the
periods that passed without a tick (an overrun of n.m periods loses n: a loop that cannot keep up
runs slower than real time, which deadline_misses alone understates); ``held_ticks`` counts ticks at
which the previous state's answer was not there yet; loop latency p50/p99/max at the end.

A lab drives it per cycle: ``start(now)`` (no peer discovery), then for each cycle read ``t_ns``
and the state it published, call ``on_motion(t_ns, base, now)`` and ``on_command(t_ns, command, now)``
(lockstep), or ``tick(now)`` every period (real time); ``finished`` / ``exit_code`` say when it is
over.
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from pa10_dynamics import BaseMotion
from pa10_graph import NS_PER_S, STARTUP_GATE_TIMEOUT_S, step_count

from .plant import ArmCommand, ArmMeasurement, ArmPlant, PlantError

MODES = ("lockstep", "realtime")
SAFE_COMMANDS = ("hold", "zero_torque")
# Wall-clock wait for /platform/motion before /clock t_k is sent again; longer than the emulator's
# own wait for a late platform command, so it only fires when a tick was really lost.
CLOCK_RESEND_S = 3.0
# Platform motions kept ahead of the current cycle (the emulator leads by 10 cycles in `pa10 experiment`).
MOTION_BUFFER_SIZE = 64
# Lockstep on a moving base: the wall wait for the command of the run's first state (later states,
# and a fixed base: command_timeout_s). The controller answers t_0 once it has the base sensors'
# IMU sample of t_0, which their start-up gate may still hold when the motion of t_0 is here
# (pa10_graph.STARTUP_GATE_TIMEOUT_S; the controller waits as long for it); 2 s more for its answer.
FIRST_COMMAND_TIMEOUT_S = STARTUP_GATE_TIMEOUT_S + 2.0
# Real time: a state still unanswered after this long (wall) counts as a missed deadline.
UNANSWERED_S = 0.1
# Real time: the newest earlier motion is extrapolated to the tick when it is at most this old.
EXTRAPOLATE_NS = NS_PER_S // 10


class SimOutputs(Protocol):
    """Where the loop's messages go (the node's publishers, or a lab's recorder)."""

    def publish_state(self, t_ns: int, measurement: ArmMeasurement) -> None: ...

    def publish_clock(self, t_ns: int) -> None: ...

    def log(self, level: str, text: str) -> None:
        """level: 'info', 'warning' or 'error'."""


@dataclass(frozen=True)
class SimLoopConfig:
    """What the loop needs of the node's parameters (names as the parameters')."""

    mode: str = "lockstep"
    period_ns: int = 2_000_000
    duration_s: float = 0.0           # 0: forever
    clock_every: int = 1
    platform: bool = True
    command_timeout_s: float = 3.0    # lockstep: wall wait for a command (the node's default)
    command_timeout_periods: int = 3  # real time: safe stop after this many periods without a command
    startup_timeout_s: float = 30.0
    platform_timeout_s: float = 10.0
    safe_command: str = "hold"
    discovery_settle_s: float = 0.5   # extra wait once every peer is discovered

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise PlantError(f"mode must be one of {MODES}, got {self.mode!r}")
        if self.safe_command not in SAFE_COMMANDS:
            raise PlantError(f"safe_command must be one of {SAFE_COMMANDS}, got {self.safe_command!r}")
        if self.period_ns <= 0 or self.clock_every < 1 or self.command_timeout_periods < 1:
            raise PlantError("period_ns, clock_every and command_timeout_periods must be positive")

    @property
    def last_index(self) -> int | None:
        return step_count(self.duration_s, self.period_ns) if self.duration_s else None


class SimLoop:
    """See the module docstring. ``plant`` is reset by the caller; ``graph_ready()`` says whether
    every peer is discovered (default: always); ``held()`` whether the start is held back (the
    recorder is not ready yet; default: never): while it is, nothing goes out and the start-up
    timeout does not run, but the discovery settle does (a graph discovered during the hold starts
    as soon as it ends)."""

    def __init__(self, plant: ArmPlant, config: SimLoopConfig, outputs: SimOutputs, *,
                 graph_ready: Callable[[], bool] | None = None, held: Callable[[], bool] | None = None) -> None:
        self.plant, self.config, self.out = plant, config, outputs
        self.graph_ready = graph_ready or (lambda: True)
        self.held = held or (lambda: False)
        self.period_ns = config.period_ns
        self.period_s = config.period_ns / NS_PER_S
        self.last_index = config.last_index
        self.command_timeout_s = config.command_timeout_s        # settable at run time
        self.command_timeout_periods = config.command_timeout_periods
        self.safe_command = config.safe_command
        self._zero = np.zeros(6)
        self.counters: dict[str, int] = dict(
            cycles=0, missing_commands=0, bad_commands=0, stale_messages=0, bad_motion=0, deadline_misses=0,
            late_answers=0, overruns=0, lost_periods=0, held_ticks=0, clock_resends=0, safe_stops=0, no_motion_ticks=0)
        self.loop_latencies_s: list[float] = []  # real time: state published -> its command received, wall s
        self._state_wall: dict[int, float] = {}  # real time: stamp -> wall time its state went out
        self.finished = False
        self.exit_code = 0
        self.finish_reason = ""
        self.index = 0
        self.state = "starting"  # starting, priming and waiting (lockstep), running (real time), done
        self.safe_holding = False  # real time: on the safe hold since the last safe stop
        self._base: BaseMotion | None = None  # base motion of the current cycle (None: fixed level base)
        self._base_ns = 0
        self._motions: dict[int, BaseMotion] = {}  # stamp ns -> motion for this or a later cycle
        self._command: ArmCommand | None = None    # lockstep: the command answering t_k, once here
        self._latest_command: ArmCommand | None = None  # real time
        self._latest_command_ns = -1                     # stamp of the state the latest command answers
        self._started_s: float | None = None
        self._ready_s: float | None = None
        self._deadline_s = math.inf
        self._motion_deadline_s = math.inf
        self._clock_resend_s = math.inf
        self._tick_origin_s: float | None = None
        self._origin_index = 0  # the cycle of the first real-time tick
        self._tick_due_s = 0.0

    # -- common --------------------------------------------------------------------------------
    @property
    def t_ns(self) -> int:
        """Stamp of the current cycle's state t_k."""
        return self.index * self.period_ns

    def _count(self, key: str, text: str = "", level: str = "warning") -> None:
        """Count one event; log ``text`` on its first occurrence (further ones are only counted)."""
        self.counters[key] += 1
        if text and self.counters[key] == 1:
            self.out.log(level, text + " (logged once; further cases are counted)")

    def safe(self) -> ArmCommand:
        """The safe command: ``hold`` = zero velocity through the servo's own velocity loop (the
        arm stops and stays put whatever its load: the servo holds the position where it stopped,
        as the real arm's servo lock does); ``zero_torque``."""
        if self.safe_command == "hold":
            return ArmCommand.velocity(self._zero)
        return ArmCommand.torque(self._zero)

    def _finish(self, code: int, reason: str) -> None:
        self.finished, self.exit_code, self.state = True, code, "done"
        if self.loop_latencies_s:
            latencies = np.array(self.loop_latencies_s) * 1e6
            self.counters.update({f"loop_latency_{name}_us": int(np.percentile(latencies, q))
                                  for name, q in (("p50", 50), ("p99", 99), ("max", 100))})
        self.finish_reason = f"{reason}; counters: {self.counters}"
        self.out.log("info" if code == 0 else "error", self.finish_reason)

    def _startup_done(self, now_s: float) -> bool:
        """True once the hold is over and the peers are discovered (plus a settle time), or once
        startup_timeout is over after the hold."""
        ready = self.graph_ready()
        if ready and self._ready_s is None:
            self._ready_s = now_s
        if self.held():
            return False
        if self._started_s is None:
            self._started_s = now_s
        if ready and self._ready_s is not None:  # (set above whenever ready)
            return now_s - self._ready_s >= self.config.discovery_settle_s
        if now_s - self._started_s < self.config.startup_timeout_s:
            return False
        self.out.log("warning", "controller or platform not discovered within startup_timeout; starting anyway")
        return True

    def _publish_state(self) -> None:
        self.out.publish_state(self.t_ns, self.plant.measure())
        self.counters["cycles"] += 1

    def _publish_clock(self) -> None:
        """/clock = the latest multiple of clock_every steps at or before t_k."""
        self.out.publish_clock((self.index - self.index % self.config.clock_every) * self.period_ns)

    def start(self, now_s: float = 0.0) -> None:
        """Start at once, without waiting for peers (an in-process lab): lockstep publishes the
        state t_0 and waits for its command; real time runs from the next ``tick``."""
        if self.state != "starting":
            return
        if self.config.mode == "lockstep":
            self._begin_cycle(now_s)
        else:
            self.state = "running"

    def tick(self, now_s: float) -> None:
        """The watchdog (lockstep, ~every 20 ms) or the 2 ms timer (real time)."""
        if self.finished:
            return
        if self.config.mode == "lockstep":
            self._watchdog(now_s)
        else:
            self._realtime_tick(now_s)

    def on_bad_command(self, stamp_ns: int | None, error: Exception, now_s: float) -> None:
        """A malformed command message (wrong length, names, NaN/Inf) stamped ``stamp_ns`` (None:
        bytes that do not decode, answering no state): counted, never applied; in lockstep the
        answer to t_k is then the safe command."""
        self._count("bad_commands", f"malformed command dropped: {error}")
        if self.config.mode != "lockstep" or stamp_ns is None:
            return
        if self.state != "waiting" or self._command is not None or stamp_ns != self.t_ns:
            self.counters["stale_messages"] += 1
            return
        # a malformed answer to this state will not be followed by a good one: go safe now
        self._command = self.safe()
        self._try_advance(now_s)

    def on_bad_motion(self, error: Exception) -> None:
        self._count("bad_motion", f"platform motion dropped: {error}")

    def on_command(self, stamp_ns: int, command: ArmCommand, now_s: float) -> None:
        """The command answering the state stamped ``stamp_ns``, received at ``now_s`` (wall)."""
        if self.config.mode == "realtime":
            self._latest_command, self._latest_command_ns = command, stamp_ns
            if self.safe_holding:
                self.safe_holding = False
                self.out.log("info", f"commands back at t = {stamp_ns / NS_PER_S:.3f} s: safe hold released")
            sent = self._state_wall.pop(stamp_ns, None)
            if sent is not None:  # the control loop: state out -> its command in
                self.loop_latencies_s.append(now_s - sent)
                if now_s - sent > self.period_s:
                    self._count_late_answer()
            return
        if self.state != "waiting" or self._command is not None or stamp_ns != self.t_ns:
            self.counters["stale_messages"] += 1
            return
        self._command = command
        self._try_advance(now_s)

    def on_motion(self, stamp_ns: int, base: BaseMotion, now_s: float) -> None:
        """The platform motion stamped ``stamp_ns`` (as an arm-base motion)."""
        if self.config.mode == "realtime":
            # kept by stamp: a leading emulator's motion waits for its tick (_realtime_base)
            self._motions[stamp_ns] = base
            if len(self._motions) > MOTION_BUFFER_SIZE:
                del self._motions[min(self._motions)]
            return
        if stamp_ns < self.t_ns or (stamp_ns == self.t_ns and self.state not in ("starting", "priming", "waiting")):
            self.counters["stale_messages"] += 1
            return
        if stamp_ns in self._motions:
            return  # a repeated answer to a re-sent /clock tick
        if len(self._motions) >= MOTION_BUFFER_SIZE:
            self._count("stale_messages", f"/platform/motion runs more than {MOTION_BUFFER_SIZE} cycles ahead; "
                        "dropping the newest")
            return
        self._motions[stamp_ns] = base
        if self.state == "priming" and stamp_ns == self.t_ns:
            self._begin_cycle(now_s, clock=False)   # /clock t_0 went out when priming began
        elif self.state == "waiting" and stamp_ns == self.t_ns:
            self._start_command_wait(now_s)
            self._try_advance(now_s)

    # -- lockstep ------------------------------------------------------------------------------
    def _watchdog(self, now_s: float) -> None:
        if self.state == "starting":
            if self._startup_done(now_s):
                self._prime(now_s)
            return
        if self.state == "priming":
            self._watch_motion(now_s)
            return
        if self.state != "waiting":
            return
        if self._command is None and now_s > self._deadline_s:
            self._count("missing_commands", f"no command for t = {self.t_ns / NS_PER_S:.3f} s within "
                        "command_timeout; applying the safe command")
            self._command = self.safe()
            self._try_advance(now_s)
        else:
            self._watch_motion(now_s)

    def _prime(self, now_s: float) -> None:
        """A graph's first cycle: /clock t_0 alone, and the state t_0 only once the platform motion
        of t_0 is here. The platform side's first samples then come out of its start-up (its
        publishers hold them until their readers matched, pa10_ros.StartupGate) before the
        controller gets the state, so the controller's wait for the IMU sample of t_0
        (sensor_timeout_s, wall) never runs while the platform side is still coming up."""
        if not self._motion_missing():  # a fixed base, or the motion of t_0 already here
            self._begin_cycle(now_s)
            return
        self._publish_clock()
        self.state = "priming"
        self._motion_deadline_s = now_s + self.config.platform_timeout_s
        self._clock_resend_s = now_s + CLOCK_RESEND_S

    def _watch_motion(self, now_s: float) -> None:
        """The motion of t_k overdue: fail after platform_timeout, send /clock again every
        CLOCK_RESEND_S before that."""
        if self._motion_missing() and now_s > self._motion_deadline_s:
            every = self.config.clock_every
            hint = (f" (with clock_every = {every} the platform emulator's lead must be at least {every - 1} steps)"
                    if every > 1 else "")
            self._finish(1, f"no /platform/motion for t = {self.t_ns / NS_PER_S:.3f} s within platform_timeout{hint}")
        elif self._motion_missing() and now_s > self._clock_resend_s:
            # a /clock reader that matched just after t_k was sent never got it: send t_k again
            # (the platform answers a repeated stamp once more)
            self._count("clock_resends", f"no /platform/motion for t = {self.t_ns / NS_PER_S:.3f} s after "
                        f"{CLOCK_RESEND_S} s: /clock sent again")
            self._publish_clock()
            self._clock_resend_s = now_s + CLOCK_RESEND_S

    def _motion_missing(self) -> bool:
        return self.config.platform and self.t_ns not in self._motions

    def _begin_cycle(self, now_s: float, clock: bool = True) -> None:
        """joint_states t_k and /clock t_k, then wait for the command and the platform motion of t_k."""
        self._publish_state()  # first: the controller's answer to it is the loop's critical path
        if clock and self.index % self.config.clock_every == 0:
            self._publish_clock()
        self.state = "waiting"
        self._command = None
        self._motion_deadline_s = now_s + self.config.platform_timeout_s
        self._clock_resend_s = now_s + CLOCK_RESEND_S
        self._start_command_wait(now_s)

    def _start_command_wait(self, now_s: float) -> None:
        # The controller answers once it has the base sensors' reading of t_k, which follows the
        # platform motion of t_k: the command timeout runs from when that motion is here.
        first = self.index == 0 and self.config.platform
        timeout_s = max(self.command_timeout_s, FIRST_COMMAND_TIMEOUT_S) if first else self.command_timeout_s
        self._deadline_s = now_s + timeout_s if not self._motion_missing() else math.inf

    def _try_advance(self, now_s: float) -> None:
        if self._command is None or self._motion_missing():
            return
        self._base = self._motions.pop(self.t_ns) if self.config.platform else None
        command = self._command
        # Integrate t_k -> t_k+1 on the base motion of t_k; then the next cycle, or the end.
        self.plant.step(command, self._base, self.period_s)
        self.index += 1
        if self.last_index is not None and self.index > self.last_index:
            self._finish(0, f"run complete at t = {self.last_index * self.period_s:.3f} s")
            return
        self._begin_cycle(now_s)

    # -- real time -----------------------------------------------------------------------------
    def _realtime_tick(self, now_s: float) -> None:
        if self.state == "starting":
            if not self._startup_done(now_s):
                return
            self.state = "running"
        if self._tick_origin_s is None:
            self._tick_origin_s = self._tick_due_s = now_s
            self._origin_index = self.index
        else:
            # A tick a whole period late is an overrun (the timer skipped a tick; the schedule is
            # re-based so that one overrun counts once) and a missed deadline.
            self._tick_due_s += self.period_s
            if now_s - self._tick_due_s > self.period_s:
                self.counters["overruns"] += 1
                self.counters["deadline_misses"] += 1
                self._tick_due_s = now_s
            # the periods of wall time since the first tick that had no tick of their own
            self.counters["lost_periods"] = max(
                0, round((now_s - self._tick_origin_s) / self.period_s) - (self.index - self._origin_index))
            if self._latest_command_ns != self.t_ns - self.period_ns:
                self.counters["held_ticks"] += 1  # the previous state's answer is not here yet
            for stamp in [s for s, sent in self._state_wall.items() if now_s - sent > UNANSWERED_S]:
                del self._state_wall[stamp]
                self._count_late_answer()  # never answered
        self._publish_state()
        self._state_wall[self.t_ns] = now_s
        base = self._realtime_base() if self.config.platform else None
        self.plant.step(self._realtime_command(), base, self.period_s)
        if self.index % self.config.clock_every == 0:
            # after the state and the step: the ticks of every use_sim_time node (and the
            # platform side's work they start) come after the controller has the state
            self._publish_clock()
        self.index += 1
        if self.last_index is not None and self.index > self.last_index:
            self._finish(0, f"run complete at t = {self.last_index * self.period_s:.3f} s")

    def _realtime_command(self) -> ArmCommand:
        """The latest command, or the safe hold when none answered the last command_timeout_periods
        states (the safe stop)."""
        command = self._latest_command
        if command is not None and self.t_ns - self._latest_command_ns <= self.command_timeout_periods * self.period_ns:
            return command
        self.counters["missing_commands"] += 1
        if command is not None and not self.safe_holding:
            self.safe_holding = True
            self._count("safe_stops", f"SAFE STOP at t = {self.t_ns / NS_PER_S:.3f} s: no command for "
                        f"{self.command_timeout_periods} periods; arm on its safe hold ({self.safe_command})",
                        level="error")
        return self.safe()

    def _count_late_answer(self) -> None:
        """A state answered more than one period after it went out, or never: a missed deadline."""
        self.counters["late_answers"] += 1
        self.counters["deadline_misses"] += 1

    def _realtime_base(self) -> BaseMotion | None:
        """The platform motion of this tick: the sample stamped t_k, else the newest earlier one
        extrapolated to t_k (within 0.1 s), else a fixed base (logged once)."""
        t_ns = self.t_ns
        for stamp in sorted(s for s in self._motions if s <= t_ns):
            self._base, self._base_ns = self._motions.pop(stamp), stamp
        if self._base is None:
            self._count("no_motion_ticks", "no platform motion yet: level fixed base")
            return None
        behind = t_ns - self._base_ns
        return self._base.extrapolate(behind / NS_PER_S) if 0 < behind < EXTRAPOLATE_NS else self._base
