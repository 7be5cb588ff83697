"""The controller node's policy without ROS: `ControlLoop`, one call per message, time explicit.

What the node (`pa10_controllers.node`) and the in-process lab call per cycle:

    loop = ControlLoop(LoopSettings(controller="W-B_FULL_adap", trajectory="sine", sim_time=True))
    loop.on_imu(now_s, stamp_ns, specific_force, roll_pitch)        -> list[Command]
    loop.on_state(now_s, stamp_ns, q, qd, tau)                      -> list[Command]
    loop.tick(now_s)                                                -> list[Command]  (watchdog)
    loop.request_switch(name, params)                               (taken at the next cycle)

`now_s` is a steady clock [s] (the node passes time.monotonic()); it only measures waits: the
IMU sample a state waits for (sensor_timeout_s) and, in wall time, the gap between states
(state_timeout_s). Stamps are integers in ns, in the time base of the states. Every returned
Command is stamped with the state it answers, or, for the wall-time watchdog, the last state's
stamp plus the wall time since it: never a stamp of another clock.

Policy (the node's, moved here unchanged unless marked):
- IMU pairing: 'stamp' uses the sample with the state's stamp, waiting for it (lockstep);
  'latest' the newest sample stamped at or before the state and at most sensor_timeout_s older
  (real time); 'auto' is stamp under sim time, latest otherwise. A law that needs base sensors
  and has no sample waits (stamp) or gets the safe command (latest). The sample is passed to
  every law, even one that does not need it (the outgoing law of a blend may).
- Switching: `request_switch` is taken at the next cycle; the old and the new law are blended
  over switch_blend_time_s (`LawSwitch`); leaving PA10_vel the blend starts from the applied
  torque `tau` of the state (new).
- Stamps: a re-sent state (same stamp) gets the same command again; a stamp that goes backwards
  restarts the trajectory and the law (now answered once; the node published it twice).
- Safe command (safe_command 'gravity_hold': gravity torque at the last plausible position with
  the gravity last in use; 'zero'): for a malformed, non-finite or absurd input (new: |q| beyond
  MAX_POSITION_RAD, |qd| beyond MAX_VELOCITY_RADPS, |specific force| beyond
  MAX_SPECIFIC_FORCE_MPS2), a law error, a missing IMU sample, and in wall time no state for
  state_timeout_s (every tick). A command that is not finite or exceeds the torque or velocity
  limits is never returned (new: checked on every command, blends included).
- Logging: `log(level, text)` once per fault, once on recovery, on each switch and restart.
"""
from __future__ import annotations

import dataclasses
import math
import operator
from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, Any, Literal, NamedTuple

import numpy as np

from pa10_dynamics import JOINT_NAMES
from pa10_graph import STARTUP_GATE_TIMEOUT_S

from .config import ControllerConfig, load_data
from .errors import ControllerError
from .laws import Controller, ControlResult, default_model
from .registry import make_controller
from .safety import SAFE_COMMANDS, safe_torque
from .specs import Need, canonical_name
from .specs import spec as law_spec
from .switching import LawSwitch
from .terms import Vec
from .trajectories import make_trajectory, trajectory_names

if TYPE_CHECKING:
    from pa10_dynamics import PA10Model

IMU_PAIRINGS = ("auto", "stamp", "latest")
IMU_BUFFER_SIZE = 500                   # IMU samples kept by stamp (1 s at 500 Hz)
# Measurements beyond these are absurd (a broken sensor or message), not a state of the arm:
# the largest joint range is +-255 deg (4.45 rad), the largest velocity limit ~9.6 rad/s, the
# platform's accelerations a few m/s^2.
MAX_POSITION_RAD = 2.0 * math.pi
MAX_VELOCITY_RADPS = 30.0
MAX_SPECIFIC_FORCE_MPS2 = 100.0
NS_PER_S = 1_000_000_000
# The first state of a run waits this long (wall s) for its IMU sample (the later ones
# sensor_timeout_s): when the clock source sends it, the base sensors' start-up gate may still
# hold the sample (pa10_graph.STARTUP_GATE_TIMEOUT_S).
FIRST_SENSOR_TIMEOUT_S = STARTUP_GATE_TIMEOUT_S

LogLevel = Literal["info", "warn"]
Log = Callable[[LogLevel, str], None]


class Command(NamedTuple):
    """One command for the arm, stamped in the time base of the states [ns].

    torque_nm: joint torques N m (None: a velocity command); velocity_radps: PA10_vel command
    rad/s (None: a torque command); result: the law's whole output (None for a safe command and
    for a re-sent answer: publish the command only); safe_reason: why the safe command was given.
    """

    stamp_ns: int
    torque_nm: Vec | None
    velocity_radps: Vec | None
    result: ControlResult | None
    safe_reason: str | None = None


def _no_log(level: LogLevel, text: str) -> None:
    return None


@dataclasses.dataclass(frozen=True)
class LoopSettings:
    """The node's parameters as the loop uses them (defaults = the node's defaults).

    law_params: ControllerConfig overrides (its field names: kp_motor, ...). trajectory,
    trajectory_joint, trajectory_origin ('start': offset by the first measured position, 'zero'),
    ramp_time_s: the reference, built at the first state. sim_time: the states carry simulated
    stamps (no wall-time watchdog; 'auto' pairing by stamp); fixed for the loop's life.
    """

    controller: str = "grv_PD"
    law_params: Mapping[str, Any] = dataclasses.field(default_factory=dict)
    trajectory: str = "hold"
    trajectory_joint: str = "E1"
    trajectory_origin: str = "start"
    ramp_time_s: float = 1.0
    safe_command: str = "gravity_hold"
    state_timeout_s: float = 0.1
    sensor_timeout_s: float = 0.5
    switch_blend_time_s: float = 0.05
    imu_pairing: str = "auto"
    sim_time: bool = False

    @classmethod
    def defaults(cls, **values: Any) -> LoopSettings:
        """The data file's defaults (trajectory joint, ramp, blend time) with `values` over them."""
        data = load_data()
        base: dict[str, Any] = {"trajectory_joint": str(data["trajectories"]["asinestep_joint"]),
                "ramp_time_s": float(data["trajectories"]["ramp_time_s"]),
                "switch_blend_time_s": float(data["switching"]["blend_time_s"])}
        base.update(values)
        return cls(**base).validated()

    def validated(self) -> LoopSettings:
        """Self with the law name canonical, or ControllerError naming the bad setting."""
        _one_of("trajectory", self.trajectory, trajectory_names())
        _one_of("trajectory_joint", self.trajectory_joint, JOINT_NAMES)
        _one_of("trajectory_origin", self.trajectory_origin, ("start", "zero"))
        _one_of("safe_command", self.safe_command, SAFE_COMMANDS)
        _one_of("imu_pairing", self.imu_pairing, IMU_PAIRINGS)
        for name in ("state_timeout_s", "sensor_timeout_s"):
            value = float(getattr(self, name))
            if not 0.001 <= value <= 10.0:
                raise ControllerError(f"{name}: {value} outside [0.001, 10.0]")
        if not 0.0 <= float(self.switch_blend_time_s) <= 10.0:
            raise ControllerError(f"switch_blend_time_s: {self.switch_blend_time_s} outside [0.0, 10.0]")
        ControllerConfig.defaults().replace(**dict(self.law_params))   # raises on a bad value
        return dataclasses.replace(self, controller=canonical_name(self.controller))


def _one_of(name: str, value: object, valid: tuple[str, ...]) -> None:
    if value not in valid:
        raise ControllerError(f"{name}: unknown {value!r}; valid: {', '.join(valid)}")


def _plausible(name: str, value: Vec, bound: float) -> str | None:
    """None if every element is finite and within +-bound, else the reason."""
    values = value.tolist()
    finite = math.isfinite(sum(values))     # NaN and +-Inf propagate through a sum
    if finite and -bound <= min(values) and max(values) <= bound:
        return None
    if not finite:
        return f"non-finite {name} {values}"
    return f"absurd {name} {values} (beyond +-{bound})"


def _as_state(value: Any) -> Vec:
    """A float (6,) copy of a measured vector (no conversion for the usual float array)."""
    if type(value) is np.ndarray and value.dtype == np.float64:
        return value.reshape(-1).copy()
    array: Vec = np.array(value, dtype=float).reshape(-1)
    return array


class _Pending(NamedTuple):
    stamp_ns: int
    q: Vec
    qd: Vec
    tau: Vec | None
    since_s: float
    bad_input: str | None


class ControlLoop:
    """The controller node's policy (module docstring), one call per message, time explicit."""

    def __init__(self, settings: LoopSettings | None = None, model: PA10Model | None = None,
                 log: Log | None = None):
        self.settings = (settings or LoopSettings.defaults()).validated()
        self.model = default_model() if model is None else model
        self._log = log or _no_log
        # the law built from the settings now, so a bad combination fails at construction
        make_controller(self.settings.controller, self.model, None, **dict(self.settings.law_params))
        self._rated = np.asarray(self.model.params.rated_torque, dtype=float)
        self._rated_list: list[float] = self._rated.tolist()
        self._imu: dict[int, tuple[Vec, Vec]] = {}   # stamp ns -> (specific force, roll-pitch)
        self._pending: _Pending | None = None        # a state waiting for its IMU sample
        self._switch: LawSwitch | None = None        # built at the first state
        self._request: tuple[str, dict[str, Any]] | None = None
        self._t0_ns = 0
        self._last_stamp_ns: int | None = None       # the last state a law answered
        self._seen_stamp_ns: int | None = None       # the last state received
        self._first_stamp_ns: int | None = None      # the first state received
        self._last_command: Command | None = None
        self._last_state_s: float | None = None
        self._last_plausible_q: Vec | None = None
        self.fault: str | None = None
        self.stale = False

    # -- settings ----------------------------------------------------------------------------------
    @property
    def controller(self) -> Controller | None:
        """The running law (None before the first state)."""
        return None if self._switch is None else self._switch.active

    def request_switch(self, name: str, params: Mapping[str, Any] | None = None) -> None:
        """Switch to the law `name` with ControllerConfig overrides `params` at the next cycle
        (blended); a bad name or value raises ControllerError and changes nothing."""
        params = dict(params or {})
        canonical = canonical_name(name)
        make_controller(canonical, self.model, None, **params)      # refuse now, not mid-run
        self._request = (canonical, params)
        self.settings = dataclasses.replace(self.settings, controller=canonical, law_params=params)

    def update(self, **values: Any) -> None:
        """Change the dynamic settings (safe_command, state_timeout_s, sensor_timeout_s,
        switch_blend_time_s, imu_pairing); validated together, nothing changes on an error."""
        fixed = set(values) - {"safe_command", "state_timeout_s", "sensor_timeout_s", "switch_blend_time_s",
                               "imu_pairing"}
        if fixed:
            raise ControllerError(f"{sorted(fixed)}: not changeable at run time (request_switch for the law)")
        self.settings = dataclasses.replace(self.settings, **values).validated()
        if self._switch is not None:
            self._switch.blend_time_s = float(self.settings.switch_blend_time_s)

    def _pair_by_stamp(self) -> bool:
        pairing = self.settings.imu_pairing
        return pairing == "stamp" or (pairing == "auto" and self.settings.sim_time)

    def _needs(self) -> tuple[Need, ...]:
        """Base-sensor inputs of the law(s) of the next cycle (a requested law included)."""
        if self._request is None and self._switch is not None:
            return self._switch.needs
        needs: set[Need | None] = set()
        if self._request is not None:
            needs.add(law_spec(self._request[0]).needs)
        if self._switch is not None:
            needs |= set(self._switch.needs)
        elif self._request is None:
            needs.add(law_spec(self.settings.controller).needs)
        return tuple(sorted(need for need in needs if need))

    # -- inputs ------------------------------------------------------------------------------------
    def on_imu(self, now_s: float, stamp_ns: int, specific_force: Vec, roll_pitch: Vec) -> list[Command]:
        """An IMU sample (specific force (3,) m/s^2 platform frame, (roll, pitch) rad); answers the
        state that waited for this stamp, if any."""
        self._imu[stamp_ns] = (np.asarray(specific_force, dtype=float), np.asarray(roll_pitch, dtype=float))
        if len(self._imu) > IMU_BUFFER_SIZE:
            del self._imu[next(iter(self._imu))]
        pending = self._pending
        if pending is None or pending.stamp_ns != stamp_ns:
            return []
        self._pending = None
        return self._cycle(pending.stamp_ns, pending.q, pending.qd, pending.tau, self._imu[stamp_ns],
                           pending.bad_input)

    def on_state(self, now_s: float, stamp_ns: int, q: Any, qd: Any, tau: Any = None) -> list[Command]:
        """A joint state (q rad, qd rad/s, tau the applied torque N m or None); the commands it
        causes: usually one, none while it waits for its IMU sample, two when it ends the wait of
        the previous state."""
        self._last_state_s = now_s
        self._seen_stamp_ns = stamp_ns
        if self._first_stamp_ns is None:
            self._first_stamp_ns = stamp_ns
        if self.stale:
            self.stale = False
            self._log("info", "joint states are back")
        out: list[Command] = []
        if self._pending is not None:
            out.append(self._safe(self._pending.stamp_ns, "no IMU sample with the stamp of the previous state"))
            self._pending = None
        try:
            q, qd = _as_state(q), _as_state(qd)
        except (TypeError, ValueError):
            return [*out, self._safe(stamp_ns, "bad joint state: not numbers")]
        if q.shape != (6,) or qd.shape != (6,):
            return [*out, self._safe(stamp_ns, f"bad joint state: {q.size} positions, {qd.size} velocities")]
        bad_input = _plausible("q", q, MAX_POSITION_RAD)
        if bad_input is None:
            self._last_plausible_q = q            # where a gravity-hold safe command holds the arm
            bad_input = _plausible("qd", qd, MAX_VELOCITY_RADPS)
        sample = self._imu.get(stamp_ns) if self._pair_by_stamp() else self._latest_imu(stamp_ns)
        if sample is None and self._needs():
            if self._pair_by_stamp():
                self._pending = _Pending(stamp_ns, q, qd, self._applied(tau), now_s, bad_input)
                return out
            return [*out, self._safe(stamp_ns, "no recent IMU sample")]
        return out + self._cycle(stamp_ns, q, qd, self._applied(tau), sample, bad_input)

    def on_bad_state(self, now_s: float, stamp_ns: int, reason: str) -> list[Command]:
        """A joint state message that could not be read (missing joints or fields): the safe
        command with its stamp."""
        self._last_state_s = now_s
        self._seen_stamp_ns = stamp_ns
        out: list[Command] = []
        if self._pending is not None:
            out.append(self._safe(self._pending.stamp_ns, "no IMU sample with the stamp of the previous state"))
            self._pending = None
        return [*out, self._safe(stamp_ns, f"bad joint state: {reason}")]

    def step(self, stamp_ns: int, q: Any, qd: Any, tau: Any = None, specific_force: Vec | None = None,
             roll_pitch: Vec | None = None, now_s: float = 0.0) -> Command | None:
        """One lockstep cycle as the graph runs it: the IMU sample of the state (if given), then the
        state; the command that answers the state (None if it still waits for its IMU sample)."""
        if specific_force is not None and roll_pitch is not None:
            self.on_imu(now_s, stamp_ns, specific_force, roll_pitch)
        commands = self.on_state(now_s, stamp_ns, q, qd, tau)
        return commands[-1] if commands and commands[-1].stamp_ns == stamp_ns else None

    def tick(self, now_s: float) -> list[Command]:
        """The watchdog (call it every few tens of ms): a state that waited longer than
        sensor_timeout_s for its IMU sample (the run's first state: FIRST_SENSOR_TIMEOUT_S) gets
        the safe command; in wall time (not sim_time), no state for state_timeout_s gives the
        safe command on every tick."""
        out: list[Command] = []
        pending = self._pending
        timeout_s = self.settings.sensor_timeout_s
        if pending is not None and pending.stamp_ns == self._first_stamp_ns:
            timeout_s = max(timeout_s, FIRST_SENSOR_TIMEOUT_S)
        if pending is not None and now_s - pending.since_s > timeout_s:
            self._pending = None
            out.append(self._safe(pending.stamp_ns, "no IMU sample with the state's stamp within sensor_timeout_s"))
        last = self._last_state_s
        if self.settings.sim_time or last is None or self._seen_stamp_ns is None:
            return out   # sim time: the simulator stops time itself; nothing to guard before the first state
        if now_s - last > self.settings.state_timeout_s:
            self.stale = True
            stamp = self._seen_stamp_ns + round((now_s - last) * NS_PER_S)
            out.append(self._safe(stamp, f"no joint state for {self.settings.state_timeout_s} s"))
        return out

    def _applied(self, tau: Any) -> Vec | None:
        """The measured applied torque (6,) N m clamped at the rated torques (it starts the blend
        out of PA10_vel), or None when absent, malformed or not finite."""
        torque = _torque_or_none(tau)
        if torque is None:
            return None
        values = torque.tolist()
        if all(map(operator.le, map(abs, values), self._rated_list)):
            return torque
        if not math.isfinite(sum(values)):
            return None
        clipped: Vec = np.minimum(np.maximum(torque, -self._rated), self._rated)
        return clipped

    def _latest_imu(self, stamp_ns: int) -> tuple[Vec, Vec] | None:
        """The newest IMU sample stamped at or before stamp_ns and at most sensor_timeout_s older
        (a platform emulator may publish ahead of the arm: a later sample is not the state's)."""
        oldest = stamp_ns - self.settings.sensor_timeout_s * 1e9
        for sample_ns in reversed(self._imu):   # stamps arrive in increasing order
            if sample_ns <= stamp_ns:
                return self._imu[sample_ns] if sample_ns >= oldest else None
        return None

    # -- one cycle ---------------------------------------------------------------------------------
    def _start(self, stamp_ns: int, q: Vec) -> None:
        """First state: build the trajectory (origin at q or zero) and the law."""
        s = self.settings
        origin = q if (s.trajectory_origin == "start" or s.trajectory == "hold") else np.zeros(6)
        trajectory = make_trajectory(s.trajectory, joint=s.trajectory_joint, q0_rad=origin,
                                     ramp_time_s=s.ramp_time_s)
        law = make_controller(s.controller, self.model, trajectory, **dict(s.law_params))
        self._switch = LawSwitch(law, s.switch_blend_time_s)
        self._request = None
        self._t0_ns = stamp_ns
        self._log("info", f"running {s.controller} on trajectory {s.trajectory}")

    def _cycle(self, stamp_ns: int, q: Vec, qd: Vec, tau: Vec | None, sample: tuple[Vec, Vec] | None,
               bad_input: str | None) -> list[Command]:
        """The answer to a state whose IMU sample is there (bad_input: why q or qd is not
        plausible, None if they are)."""
        if self._switch is None:
            if _plausible("q", q, MAX_POSITION_RAD) is not None:
                return [self._safe(stamp_ns, "non-finite joint position before the first cycle")]
            self._start(stamp_ns, q)
        last = self._last_stamp_ns
        if last is not None and stamp_ns <= last:
            if stamp_ns < last:
                self._log("warn", "joint state stamp went backwards: restarting the trajectory")
                self._switch = None
                self._last_stamp_ns = None
                return self._cycle(stamp_ns, q, qd, tau, sample, bad_input)
            previous = self._last_command
            if previous is not None and previous.stamp_ns == stamp_ns:
                return [previous._replace(result=None)]   # a re-sent state: the same answer
            return []
        self._last_stamp_ns = stamp_ns
        switch = self._switch
        assert switch is not None
        if self._request is not None:
            name, params = self._request
            self._request = None
            new = make_controller(name, self.model, switch.active.trajectory, **params)
            old_name = switch.active.name
            switch.switch(new)
            # the sim time of the first cycle of the new law: where a bag's commands start to change
            self._log("info", f"controller {old_name} -> {new.name} at t = {stamp_ns / 1e9:.3f} s")
        return [self._answer(switch, stamp_ns, q, qd, tau, sample, bad_input)]

    def _answer(self, switch: LawSwitch, stamp_ns: int, q: Vec, qd: Vec, tau: Vec | None,
                sample: tuple[Vec, Vec] | None, reason: str | None) -> Command:
        """The law's command for a state, or the safe command (absurd input, law error, a command
        out of the limits)."""
        specific_force, roll_pitch = (None, None) if sample is None else sample
        if reason is None and specific_force is not None and switch.needs and "specific_force" in switch.needs:
            reason = _plausible("specific_force", specific_force, MAX_SPECIFIC_FORCE_MPS2)
        if reason is not None:
            return self._safe(stamp_ns, reason)
        try:
            result = switch.compute((stamp_ns - self._t0_ns) * 1e-9, q, qd, specific_force, roll_pitch, tau)
        except ValueError as exc:   # ControllerError, or a DynamicsError of the model
            return self._safe(stamp_ns, str(exc))
        velocity = result.velocity_command_radps
        if velocity is not None and switch.active.spec.command == "velocity":
            command = Command(stamp_ns, None, velocity, result)
            reason = _out_of_limits("velocity", velocity, switch.active.velocity_limit_radps.tolist())
        else:
            command = Command(stamp_ns, result.torque_nm, None, result)
            reason = _out_of_limits("torque", result.torque_nm, self._rated_list)
        if reason is not None:
            return self._safe(stamp_ns, reason)
        if self.fault is not None:
            self._log("info", f"recovered from: {self.fault}")
            self.fault = None
        self._last_command = command
        return command

    def _safe(self, stamp_ns: int, reason: str) -> Command:
        """The safe torque (never NaN) for a state, logged once per fault."""
        if self.fault != reason:
            self._log("warn", f"safe command ({self.settings.safe_command}): {reason}")
            self.fault = reason
        gravity = None if self._switch is None else self._switch.active.gravity_estimate_mps2
        torque = safe_torque(self.settings.safe_command, self.model, self._last_plausible_q, gravity)
        command = Command(stamp_ns, torque, None, None, reason)
        self._last_command = command
        return command


def _out_of_limits(name: str, value: Vec, limit: list[float]) -> str | None:
    """None if the command is finite and within +-limit, else the reason (NaN fails the test)."""
    values = value.tolist()
    if all(map(operator.le, map(abs, values), limit)):
        return None
    if not math.isfinite(sum(values)):
        return f"non-finite {name} command {values}"
    return f"{name} command {values} beyond its limits {limit}"


def _torque_or_none(tau: Any) -> Vec | None:
    """A measured applied torque (6,) N m, or None when absent or malformed."""
    if tau is None:
        return None
    if type(tau) is np.ndarray and tau.dtype == np.float64 and tau.shape == (6,):
        return tau
    try:
        array = np.array(tau, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        return None
    return array if array.shape == (6,) else None
