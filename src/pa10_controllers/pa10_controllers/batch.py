"""N runs' controllers answered in one call per 2 ms cycle: `BatchControlLoop` (issue 11).

    loop = BatchControlLoop([LoopSettings.defaults(controller=name, trajectory="sine", sim_time=True)
                             for name in names], model)
    command = loop.step(stamp_ns, q, qd, tau, specific_force, roll_pitch)   # (N, 6), (N, 3), (N, 2)
    command.torque_nm, command.velocity_radps, command.velocity_mode, command.answered, ...

Contract (tests/pa10_controllers/test_batch.py): row i of every step equals
`ControlLoop(settings[i], model).step(stamp_ns, q[i], qd[i], tau[i], specific_force[i],
roll_pitch[i])` to 1e-12, whatever the other rows are: the same command or the same safe command
with the same reason (a non-finite or absurd q, qd or specific force, a law error such as a
non-finite roll-pitch sample or a diverged adaptive estimate), the same reference and gravity,
the same log lines (with the row). That is the lockstep cycle of the in-process lab: the IMU
sample of each state comes with it, so the IMU pairing, the pending state and the watchdog of
ControlLoop do not arise (the node keeps ControlLoop around the same compiled laws). Stamps: as ControlLoop, per row (a re-sent
stamp repeats the last command, unanswered; a stamp that goes backwards restarts the row).

How: the runs are grouped by composition: the law family of their LawSpec (feedback x model x
model state; the gravity source and, for the inertia laws, the C+C terms are chosen per row) and
the structural options (velocity filter, anti-windup, push-back, skip-when-saturated). The rows
are kept in group order (each group a contiguous slice, its rows by gravity source), with the
references of all rows sampled at once (`trajectories.TrajectoryRows`: any mix of names, origins
and ramps); then ONE call of the compiled `law_kernel.law_rows` per cycle runs every row's law:
the chain of `laws` written per row (the terms' formulas in their order, the model terms by the
compiled G(q), RNEA and friction table of `pa10_dynamics.compiled`), each row with its group's
codes, its own gains and limits, and its state (integrals, adaptive estimates, filter buffers,
clocks) held in arrays per row (`_KernelRows`). This module keeps the loop around the laws:
stamps, the plausibility checks, the safe commands and their log lines, as ControlLoop.

Cost (bench/bench_batch_laws.py, bench/results/batch_laws.md): per cycle, a fixed number of numpy
calls for the loop's checks plus the kernel's ~1-4 us per row (the model laws' RNEA calls); at
N = 1 it is several times slower than ControlLoop, which therefore stays the node's and the single
run's loop (around the same kernel, with one row), bound to this one by the contract test.

Not in the batch: run-time switching (`request_switch` raises: a blend stays with ControlLoop
and LawSwitch), the wall-time watchdog, `update`. `tau` (the applied torque) only starts a blend
out of PA10_vel in ControlLoop, so the batch accepts and ignores it.
"""
from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from pa10_dynamics.compiled import kernel_array

from .config import ControllerConfig
from .errors import ControllerError
from .law_kernel import DIVERGED, NO_ERROR, SOURCE, kernel_model, law_rows
from .laws import default_model
from .loop import (
    MAX_POSITION_RAD,
    MAX_SPECIFIC_FORCE_MPS2,
    MAX_VELOCITY_RADPS,
    LogLevel,
    LoopSettings,
    _out_of_limits,
    _plausible,
)
from .registry import make_controller
from .safety import safe_torque
from .specs import LawSpec
from .specs import spec as law_spec
from .terms import Flags, Vec
from .trajectories import Trajectory, TrajectoryRows, make_trajectory

if TYPE_CHECKING:
    from pa10_dynamics import PA10Model

BatchLog = Callable[[int, LogLevel, str], None]
"""log(row, level, text): ControlLoop's log lines, with the row they are about."""


def _no_log(row: int, level: LogLevel, text: str) -> None:
    return None


class BatchCommand(NamedTuple):
    """The commands of one cycle, a row per run (N runs).

    torque_nm (N, 6) N m: the torque command (0 where the command is a velocity; NaN on an
    inactive row). velocity_radps (N, 6) rad/s: PA10_vel's command (NaN where it is a torque).
    velocity_mode (N,): the row's command is a velocity (a safe command is always a torque).
    q_desired_rad, qd_desired_radps (N, 6), gravity_base_mps2 (N, 3): the law's reference and
    gravity in use (NaN where not answered). answered (N,): a law answered (False: the safe
    command, a re-sent stamp's repeated command, or an inactive row). safe_reason: per row, why
    the safe command was given (None otherwise).
    """

    torque_nm: Vec
    velocity_radps: Vec
    velocity_mode: Flags
    q_desired_rad: Vec
    qd_desired_radps: Vec
    gravity_base_mps2: Vec
    answered: Flags
    safe_reason: list[str | None]


def _group_key(law: LawSpec, config: ControllerConfig) -> tuple[Any, ...]:
    """What runs of one group share: the law's family (feedback x model x model state; the
    gravity source is per row) and the structural options; the numbers are per row."""
    filtering = config.velocity_filter != "none" and config.velocity_filter_length > 1
    model = "inertia" if law.model in ("full", "no_cc") else law.model     # with or without C+C per row
    return (law.feedback, model, law.model_state, config.velocity_filter if filtering else "none",
            config.velocity_filter_length if filtering else 1, config.anti_windup, config.pushback,
            config.skip_adaptation_when_saturated)


GRAVITY_ORDER = ("constant", "accelerometer", "roll_pitch", "adaptive")   # rows of a group, by source


class _Group:
    """The runs of one law family (their rows contiguous in the cycle's group order): each row's
    parameters are its own Controller's `LawRow` (the law bound once, as the node binds it)."""

    def __init__(self, laws: list[LawSpec], rows: list[int], settings: list[LoopSettings], model: PA10Model,
                 span: slice):
        self.names = [spec.name for spec in laws]
        self.rows = np.array(rows, dtype=np.intp)       # the runs (batch rows), in group order
        self.span = span                                # where they are in the cycle's group order
        kinds: list[str] = [spec.gravity for spec in laws]
        if kinds != sorted(kinds, key=GRAVITY_ORDER.index):
            raise ControllerError(f"_Group: rows not ordered by gravity source: {kinds}")
        controllers = [make_controller(spec.name, model, None, **dict(s.law_params))
                       for spec, s in zip(laws, settings)]
        self.law_rows = [c.row for c in controllers]
        self.velocity_limit = np.stack([c.velocity_limit_radps for c in controllers])
        self.filter_length = int(self.law_rows[0].codes[0, 4])


class _KernelRows:
    """Every group's rows in group order, as the arrays of ONE `law_kernel.law_rows` call per
    cycle: the rows' `LawRow` parameters concatenated, and their state."""

    def __init__(self, groups: list[_Group], model: tuple[Any, ...], g_level: Vec):
        def rows_of(name: str, axis: int = 0) -> Any:
            return np.ascontiguousarray(np.concatenate([getattr(r, name) for g in groups for r in g.law_rows],
                                                       axis=axis))
        self.model = model
        self.names = [name for g in groups for name in g.names]
        self.codes, self.source, self.full = rows_of("codes"), rows_of("source"), rows_of("full")
        self.period, self.gain_joint = rows_of("period"), rows_of("gain_joint")
        self.gains, self.limits = rows_of("gains", axis=1), rows_of("limits", axis=1)
        self.gravity_start = rows_of("gravity_start")
        self.adaptive = self.source == SOURCE["adaptive"]
        n = len(self.names)
        self._g_level = g_level
        # per-row state (each row's ControllerState)
        self.has_prev, self.t_prev, self.integral = np.zeros(n, dtype=bool), np.zeros(n), np.zeros((n, 6))
        self.estimate, self.last_gravity = self.gravity_start.copy(), np.tile(g_level, (n, 1))
        self.buffer = np.zeros((n, max(g.filter_length for g in groups), 6))
        self.count = np.zeros(n, dtype=np.int64)
        self._command, self._gravity = np.empty((n, 6)), np.empty((n, 3))
        self._good, self._error = np.zeros(n, dtype=bool), np.zeros(n, dtype=np.int64)
        self._bad_estimate = np.empty((n, 3))
        self._saturated, self._updated = np.zeros((n, 6), dtype=bool), np.zeros(n, dtype=bool)

    def start(self, j: int) -> None:
        """Row j's law built afresh (Controller.reset)."""
        self.has_prev[j] = False
        self.integral[j] = 0.0
        self.estimate[j] = self.gravity_start[j]
        self.last_gravity[j] = self._g_level     # every source before its first cycle
        self.count[j] = 0

    def gravity_estimate(self, j: int) -> Vec:
        """Controller.gravity_estimate_mps2 of row j."""
        value: Vec = (self.estimate[j] if self.adaptive[j] else self.last_gravity[j]).copy()
        return value

    def compute(self, running: Flags, t: Vec, q: Vec, qd: Vec, specific_force: Vec, roll_pitch: Vec,
                reference: tuple[Vec, Vec, Vec]) -> tuple[Vec, Vec, Flags, dict[int, str]]:
        """Controller.compute on the rows `running` (n,) (group order: t (n,) s, q, qd (n, 6), the
        IMU samples, the references (q_d, qd_d, qdd_d)); only their state changes. Returns
        (command (torque or velocity) (n, 6), g (n, 3), answered (n,): running without a law
        error, errors {row: reason}); the other rows' values are undefined."""
        k = kernel_array
        q_d, qd_d, qdd_d = reference
        law_rows(k(running, np.bool_), k(t), k(q), k(qd), k(specific_force), k(roll_pitch), k(q_d), k(qd_d),
                 k(qdd_d), self.codes, self.source, self.full, self.gains, self.limits, self.period,
                 self.gain_joint, self.model, self.has_prev, self.t_prev, self.integral, self.estimate,
                 self.last_gravity, self.buffer, self.count, self._command, self._gravity, self._good,
                 self._error, self._bad_estimate, self._saturated, self._updated)
        errors: dict[int, str] = {}
        failed = running & (self._error != NO_ERROR)
        if failed.any():
            for j in np.flatnonzero(failed).tolist():
                if self._error[j] == DIVERGED:
                    errors[j] = f"adaptive gravity: update diverged to {self._bad_estimate[j].tolist()}"
                else:
                    errors[j] = (f"{self.names[j]}: non-finite command {self._command[j].tolist()} "
                                 f"(gravity {self._gravity[j].tolist()})")
        return self._command, self._gravity, self._good & running, errors


def _batch(name: str, value: Any, n: int, width: int) -> Vec:
    try:
        array: Vec = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ControllerError(f"{name}: expected ({n}, {width}) numbers") from exc
    if array.shape != (n, width):
        raise ControllerError(f"{name}: expected shape ({n}, {width}), got {array.shape}")
    return array


def _plausible_rows(values: Vec, bound: float) -> Flags:
    """Rows of finite values within +-bound (ControlLoop's _plausible is None exactly there)."""
    within: Flags = np.logical_and.reduce(np.abs(values) <= bound, axis=1)   # False for NaN, +-Inf too
    return within


class BatchControlLoop:
    """N runs' ControlLoops stepped in one call (module docstring)."""

    def __init__(self, settings: Sequence[LoopSettings], model: PA10Model | None = None,
                 log: BatchLog | None = None):
        if len(settings) == 0:
            raise ControllerError("BatchControlLoop: no run")
        self.settings = [s.validated() for s in settings]
        self.n = len(self.settings)
        self.model = default_model() if model is None else model
        self._log = log or _no_log
        self._rated = np.asarray(self.model.params.rated_torque, dtype=float)
        self._rated_list: list[float] = self._rated.tolist()
        configs = [ControllerConfig.defaults().replace(**dict(s.law_params)) for s in self.settings]
        by_key: dict[tuple[Any, ...], list[int]] = {}
        for i, (s, config) in enumerate(zip(self.settings, configs)):
            by_key.setdefault(_group_key(law_spec(s.controller), config), []).append(i)
        for rows in by_key.values():     # each group's rows by gravity source: one slice per source
            rows.sort(key=lambda i: GRAVITY_ORDER.index(law_spec(self.settings[i].controller).gravity))
        self._groups: list[_Group] = []
        # group order: the rows of each group contiguous, so a group's inputs are views
        self._order = np.array([i for rows in by_key.values() for i in rows], dtype=np.intp)
        start = 0
        for rows in by_key.values():
            span = slice(start, start + len(rows))
            start += len(rows)
            group = _Group([law_spec(self.settings[i].controller) for i in rows], rows,
                           [self.settings[i] for i in rows], self.model, span)
            self._groups.append(group)
        self._rows = _KernelRows(self._groups, kernel_model(self.model),
                                 np.array([0.0, 0.0, -float(self.model.params.gravity)]))
        self._position = np.empty(self.n, dtype=np.intp)     # each run's row in group order
        self._position[self._order] = np.arange(self.n)
        self._velocity_limit = np.zeros((self.n, 6))
        for group in self._groups:
            self._velocity_limit[group.rows] = group.velocity_limit
        self._faulty = np.zeros(self.n, dtype=bool)      # fault[i] is not None
        self._needs_roll_pitch = np.array([law_spec(s.controller).needs == "roll_pitch" for s in self.settings])
        self._needs_force = np.array([law_spec(s.controller).needs == "specific_force" for s in self.settings])
        self._velocity_law = np.array([law_spec(s.controller).command == "velocity" for s in self.settings])
        # the references, a row per run (rows not started yet hold a placeholder, never sampled)
        hold = make_trajectory("hold", ramp_time_s=0.0)
        self._trajectories: list[Trajectory] = [hold] * self.n
        self._trajectory_rows: TrajectoryRows | None = None
        # per-row loop state (ControlLoop's)
        self._started = np.zeros(self.n, dtype=bool)
        self._t0_ns = np.zeros(self.n, dtype=np.int64)
        self._has_last = np.zeros(self.n, dtype=bool)
        self._last_stamp = np.zeros(self.n, dtype=np.int64)
        self._has_plausible = np.zeros(self.n, dtype=bool)
        self._last_plausible_q = np.zeros((self.n, 6))
        self.fault: list[str | None] = [None] * self.n
        # the last command per row (a re-sent stamp gets it again)
        self._cmd_stamp = np.full(self.n, -1, dtype=np.int64)
        self._cmd_torque = np.full((self.n, 6), np.nan)
        self._cmd_velocity = np.full((self.n, 6), np.nan)
        self._cmd_velocity_mode = np.zeros(self.n, dtype=bool)
        self._cmd_reason: list[str | None] = [None] * self.n     # valid where _cmd_safe
        self._cmd_safe = np.zeros(self.n, dtype=bool)

    @property
    def groups(self) -> list[tuple[tuple[str, ...], int]]:
        """(the law names, the number of runs) of each group, in evaluation order."""
        return [(tuple(sorted(set(g.names))), len(g.rows)) for g in self._groups]

    def request_switch(self, name: str, params: Mapping[str, Any] | None = None) -> None:
        """Refused: run-time switching (a blend of two laws) is ControlLoop's only."""
        raise ControllerError("BatchControlLoop: run-time law switching is not batched; "
                              "use ControlLoop.request_switch for a run that switches")

    def step(self, stamp_ns: int, q: Any, qd: Any, tau: Any, specific_force: Any, roll_pitch: Any,
             active: Any = None) -> BatchCommand:
        """One lockstep cycle of every active row: ControlLoop.step(stamp_ns, q[i], qd[i], tau[i],
        specific_force[i], roll_pitch[i]) per row (module docstring). q rad, qd rad/s (N, 6);
        specific_force (N, 3) m/s^2 platform frame and roll_pitch (N, 2) rad: the IMU sample of
        the state (every cycle, as the lab's lockstep); tau (N, 6) N m or None, not used (module
        docstring); active (N,) bool (None: all): inactive rows are not stepped. A wrong shape
        raises ControllerError (the caller's bug, not a run's fault)."""
        n = self.n
        stamp = int(stamp_ns)
        q, qd = _batch("q", q, n, 6), _batch("qd", qd, n, 6)
        force, rp = _batch("specific_force", specific_force, n, 3), _batch("roll_pitch", roll_pitch, n, 2)
        act = np.ones(n, dtype=bool) if active is None else np.asarray(active, dtype=bool)
        if act.shape != (n,):
            raise ControllerError(f"active: expected shape ({n},), got {act.shape}")
        torque, velocity = np.full((n, 6), np.nan), np.full((n, 6), np.nan)
        velocity_mode, answered = np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
        q_des, qd_des, gravity = np.full((n, 6), np.nan), np.full((n, 6), np.nan), np.full((n, 3), np.nan)
        reasons: list[str | None] = [None] * n
        out = (torque, velocity, velocity_mode, reasons)

        q_ok = _plausible_rows(q, MAX_POSITION_RAD)
        qd_ok = _plausible_rows(qd, MAX_VELOCITY_RADPS)
        keep = act & q_ok
        self._last_plausible_q[keep] = q[keep]
        self._has_plausible |= keep
        # stamps (ControlLoop._cycle): a re-sent stamp repeats, a backwards one restarts the row
        started = act & self._started
        backwards = started & self._has_last & (stamp < self._last_stamp)
        for i in np.flatnonzero(backwards).tolist():
            self._log(i, "warn", "joint state stamp went backwards: restarting the trajectory")
        self._started[backwards] = False
        self._has_last[backwards] = False
        resent = started & ~backwards & self._has_last & (stamp == self._last_stamp)
        for i in np.flatnonzero(resent & (self._cmd_stamp == stamp)).tolist():
            torque[i], velocity[i] = self._cmd_torque[i], self._cmd_velocity[i]
            velocity_mode[i] = self._cmd_velocity_mode[i]
            reasons[i] = self._cmd_reason[i] if self._cmd_safe[i] else None
        starting = act & ~self._started
        for i in np.flatnonzero(starting).tolist():
            if not q_ok[i]:
                self._safe(i, stamp, "non-finite joint position before the first cycle", out)
            else:
                self._start(i, stamp, q[i])
        proceed = act & ~resent & self._started
        self._last_stamp[proceed] = stamp
        self._has_last |= proceed
        # ControlLoop._answer: implausible input, then the law
        force_ok = ~self._needs_force | _plausible_rows(force, MAX_SPECIFIC_FORCE_MPS2)
        bad = proceed & ~(q_ok & qd_ok & force_ok)
        for i in np.flatnonzero(bad).tolist():
            reason = (_plausible("q", q[i], MAX_POSITION_RAD) or _plausible("qd", qd[i], MAX_VELOCITY_RADPS)
                      or _plausible("specific_force", force[i], MAX_SPECIFIC_FORCE_MPS2))
            self._safe(i, stamp, str(reason), out)
        run = proceed & ~bad
        # Controller.compute's sensor check: a non-finite sample the law needs raises before any
        # state changes (ControlLoop answers the law error with the safe command)
        sensor_bad = run & ((self._needs_roll_pitch & ~np.all(np.isfinite(rp), axis=1))
                            | (self._needs_force & ~np.all(np.isfinite(force), axis=1)))
        if sensor_bad.any():
            for i in np.flatnonzero(sensor_bad).tolist():
                name, sample = ("roll_pitch", rp[i]) if self._needs_roll_pitch[i] else ("specific_force", force[i])
                self._safe(i, stamp, f"{name}: non-finite value in {sample.tolist()}", out)
            run = run & ~sensor_bad
        t_all: Vec = np.asarray((stamp - self._t0_ns) * 1e-9, dtype=float)   # as ControlLoop: int ns * 1e-9
        # the laws, group by group, on the cycle's inputs in group order (rows that do not run
        # are zeroed: they are computed by no group, and stay finite in the shared terms)
        order = self._order
        run_g = run[order]
        live = run_g[:, None]
        q_g, qd_g = np.where(live, q[order], 0.0), np.where(live, qd[order], 0.0)
        force_g, rp_g, t_g = np.where(live, force[order], 0.0), np.where(live, rp[order], 0.0), t_all[order]
        if self._trajectory_rows is None:
            self._trajectory_rows = TrajectoryRows([self._trajectories[i] for i in order])
        reference = self._trajectory_rows.sample(t_g)
        command_g, gravity_g, done_g, errors = self._rows.compute(run_g, t_g, q_g, qd_g, force_g, rp_g, reference)
        for j, reason in errors.items():
            self._safe(int(order[j]), stamp, reason, out)
        # back to batch order; the loop's output checks (ControlLoop._answer)
        done = np.zeros(n, dtype=bool)
        done[order] = done_g
        command_b = np.empty((n, 6))
        command_b[order] = command_g
        q_des[order], qd_des[order], gravity[order] = reference[0], reference[1], gravity_g
        velocity_rows = done & self._velocity_law
        torque_rows = done & ~self._velocity_law
        within = np.where(self._velocity_law[:, None], np.abs(command_b) <= self._velocity_limit,
                          np.abs(command_b) <= self._rated).all(axis=1)
        velocity[velocity_rows] = command_b[velocity_rows]
        torque[velocity_rows] = 0.0
        velocity_mode[velocity_rows] = True
        torque[torque_rows] = command_b[torque_rows]
        for i in np.flatnonzero(done & ~within).tolist():
            name, limit = (("velocity", self._velocity_limit[i].tolist()) if self._velocity_law[i]
                           else ("torque", self._rated_list))
            reason = _out_of_limits(name, command_b[i], limit)
            velocity[i], velocity_mode[i] = np.nan, False
            self._safe(i, stamp, str(reason), out)
        ok = done & within
        answered[ok] = True
        unanswered = ~ok
        q_des[unanswered], qd_des[unanswered], gravity[unanswered] = np.nan, np.nan, np.nan
        for i in np.flatnonzero(ok & self._faulty).tolist():
            self._log(i, "info", f"recovered from: {self.fault[i]}")
            self.fault[i] = None
        self._faulty[ok] = False
        self._remember(ok, stamp, torque, velocity, velocity_mode, None)
        return BatchCommand(torque, velocity, velocity_mode, q_des, qd_des, gravity, answered, reasons)

    # -- rows -------------------------------------------------------------------------------------
    def _start(self, i: int, stamp_ns: int, q: Vec) -> None:
        """Row i's first state (or first after a restart): trajectory and law (ControlLoop._start)."""
        s = self.settings[i]
        origin = q.copy() if (s.trajectory_origin == "start" or s.trajectory == "hold") else np.zeros(6)
        trajectory = make_trajectory(s.trajectory, joint=s.trajectory_joint, q0_rad=origin,
                                     ramp_time_s=s.ramp_time_s)
        self._trajectories[i] = trajectory
        self._trajectory_rows = None
        self._rows.start(int(self._position[i]))
        self._started[i] = True
        self._t0_ns[i] = stamp_ns
        self._log(i, "info", f"running {s.controller} on trajectory {s.trajectory}")

    def _remember(self, rows: Any, stamp: int, torque: Vec, velocity: Vec, velocity_mode: Flags,
                  reason: str | None) -> None:
        """The last command of the rows (a mask, or one row with its reason): what a re-sent
        stamp repeats."""
        self._cmd_stamp[rows] = stamp
        self._cmd_torque[rows] = torque[rows]
        self._cmd_velocity[rows] = velocity[rows]
        self._cmd_velocity_mode[rows] = velocity_mode[rows]
        self._cmd_safe[rows] = reason is not None
        if reason is not None:
            self._cmd_reason[int(rows)] = reason

    def _safe(self, i: int, stamp: int, reason: str,
              out: tuple[Vec, Vec, Flags, list[str | None]]) -> None:
        """Row i gets the safe torque (never NaN), logged once per fault (ControlLoop._safe)."""
        torque, velocity, velocity_mode, reasons = out
        s = self.settings[i]
        if self.fault[i] != reason:
            self._log(i, "warn", f"safe command ({s.safe_command}): {reason}")
            self.fault[i] = reason
        gravity = (self._rows.gravity_estimate(int(self._position[i]))
                   if self._started[i] else None)
        held = self._last_plausible_q[i] if self._has_plausible[i] else None
        torque[i] = safe_torque(s.safe_command, self.model, held, gravity)
        velocity[i], velocity_mode[i], reasons[i] = np.nan, False, reason
        self._faulty[i] = True
        self._remember(i, stamp, torque, velocity, velocity_mode, reason)


def settings_of(controllers: Sequence[str], **common: Any) -> list[LoopSettings]:
    """LoopSettings.defaults(controller=name, **common) for each name (a convenience of tests
    and benchmarks)."""
    return [LoopSettings.defaults(controller=name, **common) for name in controllers]

