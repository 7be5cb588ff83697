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
ControlLoop do not arise (the node keeps ControlLoop). Stamps: as ControlLoop, per row (a re-sent
stamp repeats the last command, unanswered; a stamp that goes backwards restarts the row).

How: the runs are grouped by composition (the law's LawSpec and the structural options: velocity
filter, anti-windup, push-back, skip-when-saturated); each group runs its law ONCE per cycle on
its rows, with the gains and limits as (n, 6) arrays (runs of one law with different parameters
share a group), the trajectories sampled per row (`trajectories.TrajectoryRows`: any mix of
names, origins and ramps), per-row state (integrals, adaptive estimates, filter buffers, t0) and
the model terms of `batch_model.ModelRows`. The law itself is the scalar path's: the same
`laws._feedback_term`, `_adaptation_error`, `_feedforward` compositions bound to (n, 6) gains,
and the array forms of the saturation, push-back, anti-windup, gravity sources and filter that
the scalar path calls too (`terms`, `gravity`, `velocity_filter`).

Not in the batch: run-time switching (`request_switch` raises: a blend stays with ControlLoop
and LawSwitch), the wall-time watchdog, `update`. `tau` (the applied torque) only starts a blend
out of PA10_vel in ControlLoop, so the batch accepts and ignores it.
"""
from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from . import terms
from .batch_model import ModelRows
from .config import ControllerConfig
from .errors import ControllerError
from .gravity import adaptation_step, roll_pitch_gravity
from .laws import _adaptation_error, _feedback_term, _feedforward, _Gains, default_model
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
from .velocity_filter import filtered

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


def _stack_gains(gains: list[_Gains]) -> _Gains:
    return _Gains(*(np.stack(field) for field in zip(*gains)))


def _group_key(law: LawSpec, config: ControllerConfig) -> tuple[Any, ...]:
    """What runs of one group share: the law's family (feedback x model x model state; the
    gravity source is per row) and the structural options; the numbers are per row."""
    filtering = config.velocity_filter != "none" and config.velocity_filter_length > 1
    return (law.feedback, law.model, law.model_state, config.velocity_filter if filtering else "none",
            config.velocity_filter_length if filtering else 1, config.anti_windup, config.pushback,
            config.skip_adaptation_when_saturated)


class _Terms(NamedTuple):
    """A group's terms bound to the gains of some of its rows."""

    feedback: terms.FeedbackTerm | None
    model_terms: terms.Feedforward | None
    adaptation: terms.AdaptationError | None


class _Group:
    """The runs of one law family: its terms evaluated once per cycle on all its rows, the
    gravity source (constant, roll-pitch, accelerometer, adaptive) chosen per row."""

    def __init__(self, laws: list[LawSpec], rows: list[int], settings: list[LoopSettings],
                 configs: list[ControllerConfig], model: PA10Model, model_rows: ModelRows):
        law = laws[0]
        self.spec = law
        self.names = [spec.name for spec in laws]
        self.rows = np.array(rows, dtype=np.intp)
        n = len(rows)
        p = model.params
        k = float(p.gear_ratio)
        config = configs[0]
        self._model_rows = model_rows
        self._g_level = np.array([0.0, 0.0, -float(p.gravity)])
        self._g = float(p.gravity)
        # per-row numbers, from the scalar Controller of each row (its checks and conversions)
        controllers = [make_controller(spec.name, model, None, **dict(s.law_params))
                       for spec, s in zip(laws, settings)]
        self.gains = _stack_gains([_Gains.of(c, k) for c in configs])
        self.torque_limit = np.stack([c.torque_limit_nm for c in controllers])
        self.velocity_limit = np.stack([c.velocity_limit_radps for c in controllers])
        self.velocity_limit_lists = [row.tolist() for row in self.velocity_limit]
        self.period = np.array([c.control_period_s for c in configs])
        rated_velocity = np.asarray(p.rated_velocity, dtype=float)
        self.windup_speed = np.stack([rated_velocity * c.antiwindup_velocity_zone for c in configs])
        self.lower = np.stack([c.pushback_lower_rad for c in configs])
        self.upper = np.stack([c.pushback_upper_rad for c in configs])
        sources = [c._adaptive_gravity for c in controllers]
        self.gain_joint = np.stack([s.gain_joint if s is not None else np.zeros(3) for s in sources])
        self.gravity_start = np.stack([s.start if s is not None else self._g_level for s in sources])
        kinds = np.array([spec.gravity for spec in laws])
        self.adaptive = kinds == "adaptive"
        self.roll_pitch = kinds == "roll_pitch"
        self.accelerometer = kinds == "accelerometer"
        self.any_adaptive = bool(self.adaptive.any())
        self.all_adaptive = bool(self.adaptive.all())
        self.velocity_mode = law.command == "velocity"
        self.pid = law.feedback == "pid"
        self.anti_windup = bool(config.anti_windup)
        self.pushback = bool(config.pushback)
        self.skip_when_saturated = bool(config.skip_adaptation_when_saturated)
        self.filter_kind = config.velocity_filter
        self.filter_length = int(config.velocity_filter_length)
        self.filtering = self.filter_kind != "none" and self.filter_length > 1
        self.left_boundary = law.feedback == "sat_sliding"
        # the adaptation error of the family's adaptive law (its rows only use it)
        self._adaptive_spec = dataclasses.replace(law, gravity="adaptive") if self.any_adaptive else None
        self._all_terms = self._bind(slice(None))
        # per-row state (ControllerState of each row's law)
        self.has_prev = np.zeros(n, dtype=bool)
        self.t_prev = np.zeros(n)
        self.integral = np.zeros((n, 6))
        self.estimate = self.gravity_start.copy()
        self.last_gravity = np.tile(self._g_level, (n, 1))
        self.buffer = np.zeros((n, self.filter_length, 6))
        self.count = np.zeros(n, dtype=np.intp)

    def _bind(self, rows: Any) -> _Terms:
        gains = _Gains(*(field[rows] for field in self.gains))
        adaptation = None if self._adaptive_spec is None else _adaptation_error(self._adaptive_spec, gains)
        return _Terms(_feedback_term(self.spec, gains),
                      _feedforward(self.spec, self._model_rows, gains, self._g_level),  # type: ignore[arg-type]
                      adaptation)

    # -- state --------------------------------------------------------------------------------
    def start(self, i: int) -> None:
        """Row i's law built afresh (Controller.reset)."""
        self.has_prev[i] = False
        self.integral[i] = 0.0
        self.estimate[i] = self.gravity_start[i]
        self.last_gravity[i] = self._g_level     # every source before its first cycle
        self.count[i] = 0

    def gravity_estimate(self, i: int) -> Vec:
        """Controller.gravity_estimate_mps2 of row i."""
        value: Vec = (self.estimate[i] if self.adaptive[i] else self.last_gravity[i]).copy()
        return value

    # -- one cycle ----------------------------------------------------------------------------
    def compute(self, local: Any, t: Any, q: Vec, qd: Vec, specific_force: Vec, roll_pitch: Vec,
                reference: tuple[Vec, Vec, Vec]) -> tuple[Any, Vec, Vec, Vec, Vec, dict[int, str]]:
        """Controller.compute on the group rows `local` (their states q, qd (n, 6), t (n,) s, the
        IMU samples, the references (q_d, qd_d, qdd_d) (n, 6)): (rows computed, command (torque
        or velocity) (m, 6), q_d, qd_d (m, 6), g (m, 3), errors {group row: reason})."""
        errors: dict[int, str] = {}
        index = np.asarray(local, dtype=np.intp)       # the group rows computed
        everything = len(index) == len(self.rows)      # all of them, in order: index by slice
        rows: Any = slice(None) if everything else index
        q_d, qd_d, qdd_d = reference
        # Controller's sensor check: a non-finite sample raises before any state changes
        needs_rp, needs_force = self.roll_pitch[rows], self.accelerometer[rows]
        if needs_rp.any() or needs_force.any():
            bad = ((needs_rp & ~np.all(np.isfinite(roll_pitch), axis=1))
                   | (needs_force & ~np.all(np.isfinite(specific_force), axis=1)))
            if bad.any():
                for j in np.flatnonzero(bad).tolist():
                    name, sample = (("roll_pitch", roll_pitch[j]) if needs_rp[j]
                                    else ("specific_force", specific_force[j]))
                    errors[int(index[j])] = f"{name}: non-finite value in {sample.tolist()}"
                keep = ~bad
                index = index[keep]
                everything, rows = False, index
                t, q, qd = t[keep], q[keep], qd[keep]
                specific_force, roll_pitch = specific_force[keep], roll_pitch[keep]
                q_d, qd_d, qdd_d = q_d[keep], qd_d[keep], qdd_d[keep]
        bound = self._all_terms if everything else self._bind(rows)
        dt = np.where(self.has_prev[rows], t - self.t_prev[rows], self.period[rows])
        qd_model = self._filter(rows, qd)
        g = self._gravity(rows, specific_force, roll_pitch)
        if self.velocity_mode:
            command, _ = terms.velocity_limiter(self.velocity_limit[rows])(qd_d)
            self._commit(rows, t, g)
            return index, command, q_d, qd_d, g, errors
        e = q - q_d
        ed = qd - qd_d
        integral = self.integral[rows]
        c = bound.feedback(e, ed, qdd_d, integral)  # type: ignore[misc]  # torque laws have one
        if bound.model_terms is None:
            u, G = c, None
        else:
            u, G = bound.model_terms(q, qd_model, q_d, qd_d, qdd_d, e, ed, c, g)
        limit = self.torque_limit[rows]
        u, saturated = terms.clip_torque(u, limit)
        m = len(u)
        good: Flags = np.ones(m, dtype=bool)
        if bound.adaptation is not None and G is not None:
            error, _ = bound.adaptation(e, ed)
            update: Flags = self.adaptive[rows]
            if self.skip_when_saturated:
                stopped: Flags = np.any(saturated, axis=1)
                if self.left_boundary:
                    stopped = stopped | terms.sat_sliding_left_boundary(error)
                update = update & ~stopped
            if update.any():
                at = np.flatnonzero(update)
                updated = index[at]
                estimate = adaptation_step(self.estimate[updated], self.gain_joint[updated], dt[at, None], G[at],
                                           error[at])
                diverged = ~np.isfinite(estimate.sum(axis=1))
                if diverged.any():
                    for j, value in zip(at[diverged].tolist(), estimate[diverged]):
                        errors[int(index[j])] = f"adaptive gravity: update diverged to {value.tolist()}"
                        good[j] = False
                self.estimate[updated[~diverged]] = estimate[~diverged]
        if self.pushback:
            u, saturated = terms.push_back_torque(q, u, saturated, self.lower[rows], self.upper[rows], limit)
        finite: Flags = np.all(np.isfinite(u), axis=1)
        if not finite.all():
            for j in np.flatnonzero(good & ~finite).tolist():
                errors[int(index[j])] = (f"{self.names[int(index[j])]}: non-finite command {u[j].tolist()} "
                                         f"(gravity {g[j].tolist()})")
                good[j] = False
        if self.pid:
            if self.anti_windup:
                new_integral = terms.anti_windup_step(integral, e, qd, dt[:, None], saturated,
                                                      self.windup_speed[rows])
            else:
                new_integral = integral + e * dt[:, None]
        if good.all():
            if self.pid:
                self.integral[rows] = new_integral
            self._commit(rows, t, g)
            return index, u, q_d, qd_d, g, errors
        done = index[good]
        if self.pid:
            self.integral[done] = new_integral[good]
        self._commit(done, t[good], g[good])
        return done, u[good], q_d[good], qd_d[good], g[good], errors

    def _commit(self, rows: Any, t: Vec, g: Vec) -> None:
        """The end of a cycle that answered: its clock and the gravity it used."""
        self.t_prev[rows] = t
        self.has_prev[rows] = True
        self.last_gravity[rows] = g

    def _filter(self, rows: Any, qd: Vec) -> Vec:
        """VelocityFilter.push on the rows: the filtered velocity [rad/s] of the model terms."""
        if not self.filtering:
            return qd
        index = np.arange(len(self.rows))[rows]     # (a fancy index: the writes below must land)
        count = self.count[index]
        first = count == 0
        if first.any():
            self.buffer[index[first]] = qd[first][:, None, :]
        later = ~first
        if later.any():
            self.buffer[index[later], count[later] % self.filter_length] = qd[later]
        self.count[index] = count + 1
        return filtered(self.buffer[index], self.filter_kind, 1)

    def _gravity(self, rows: Any, specific_force: Vec, roll_pitch: Vec) -> Vec:
        """The gravity source's value per row (gravity.py), (m, 3) m/s^2 base frame: a fresh array."""
        g = np.tile(self._g_level, (len(specific_force), 1))
        accelerometer = self.accelerometer[rows]
        if accelerometer.any():
            g[accelerometer] = -specific_force[accelerometer]
        clinometer = self.roll_pitch[rows]
        if clinometer.any():
            rp = roll_pitch[clinometer]
            g[clinometer] = np.stack(roll_pitch_gravity(self._g, rp[:, 0], rp[:, 1], np.sin, np.cos), axis=1)
        if self.any_adaptive:
            adaptive = self.adaptive[rows]
            g[adaptive] = self.estimate[rows][adaptive]
        return g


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
    finite: Flags = np.all(np.isfinite(values), axis=1)
    within: Flags = np.all(np.abs(values) <= bound, axis=1)
    return finite & within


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
        self._model_rows = ModelRows(self.model)
        self._rated = np.asarray(self.model.params.rated_torque, dtype=float)
        self._rated_list: list[float] = self._rated.tolist()
        configs = [ControllerConfig.defaults().replace(**dict(s.law_params)) for s in self.settings]
        by_key: dict[tuple[Any, ...], list[int]] = {}
        for i, (s, config) in enumerate(zip(self.settings, configs)):
            by_key.setdefault(_group_key(law_spec(s.controller), config), []).append(i)
        self._groups: list[_Group] = []
        self._group_of = np.zeros(self.n, dtype=np.intp)
        self._local_of = np.zeros(self.n, dtype=np.intp)
        for rows in by_key.values():
            group = _Group([law_spec(self.settings[i].controller) for i in rows], rows,
                           [self.settings[i] for i in rows], [configs[i] for i in rows], self.model,
                           self._model_rows)
            self._group_of[rows] = len(self._groups)
            self._local_of[rows] = np.arange(len(rows))
            self._groups.append(group)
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
        self._cmd_reason: list[str | None] = [None] * self.n

    @property
    def groups(self) -> list[tuple[tuple[str, ...], int]]:
        """(the law names, the number of runs) of each group, in evaluation order."""
        return [(tuple(sorted(set(g.names))), len(g.rows)) for g in self._groups]

    def request_switch(self, name: str, params: Mapping[str, Any] | None = None) -> None:
        """Refused: run-time switching (a blend of two laws) is ControlLoop's only."""
        raise ControllerError("BatchControlLoop: run-time law switching is not batched; "
                              "use ControlLoop.request_switch for a run that switches")

    def step(self, stamp_ns: int, q: Any, qd: Any, tau: Any = None, specific_force: Any = None,
             roll_pitch: Any = None, active: Any = None) -> BatchCommand:
        """One lockstep cycle of every active row: ControlLoop.step(stamp_ns, q[i], qd[i], tau[i],
        specific_force[i], roll_pitch[i]) per row (module docstring). q rad, qd rad/s (N, 6);
        specific_force (N, 3) m/s^2 platform frame; roll_pitch (N, 2) rad (None: zeros, for
        laws that need neither); tau ignored (see module docstring); active (N,) bool (None:
        all): inactive rows are not stepped."""
        n = self.n
        stamp = int(stamp_ns)
        q, qd = _batch("q", q, n, 6), _batch("qd", qd, n, 6)
        force = np.zeros((n, 3)) if specific_force is None else _batch("specific_force", specific_force, n, 3)
        rp = np.zeros((n, 2)) if roll_pitch is None else _batch("roll_pitch", roll_pitch, n, 2)
        act = np.ones(n, dtype=bool) if active is None else np.asarray(active, dtype=bool).reshape(n)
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
            velocity_mode[i], reasons[i] = self._cmd_velocity_mode[i], self._cmd_reason[i]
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
        t_all = (stamp - self._t0_ns) * 1e-9
        if self._trajectory_rows is None:
            self._trajectory_rows = TrajectoryRows(self._trajectories)
        running = np.flatnonzero(run)
        if len(running) == n:
            reference = self._trajectory_rows.sample(t_all)
        else:
            reference = (np.zeros((n, 6)), np.zeros((n, 6)), np.zeros((n, 6)))
            for whole, part in zip(reference, self._trajectory_rows.sample(t_all[running], running)):
                whole[running] = part
        for group in self._groups:
            rows = group.rows[run[group.rows]]
            if len(rows) == 0:
                continue
            local = self._local_of[rows]
            done, command, q_d, qd_d, g, errors = group.compute(
                local, t_all[rows], q[rows], qd[rows], force[rows], rp[rows],
                (reference[0][rows], reference[1][rows], reference[2][rows]))
            for j, reason in errors.items():
                self._safe(int(group.rows[j]), stamp, reason, out)
            if len(done) == 0:
                continue
            rows = group.rows[done]
            q_des[rows], qd_des[rows], gravity[rows] = q_d, qd_d, g
            if group.velocity_mode:
                within = (np.abs(command) <= group.velocity_limit[done]).all(axis=1)
                velocity[rows], torque[rows], velocity_mode[rows] = command, 0.0, True
                name, limits = "velocity", [group.velocity_limit_lists[j] for j in done.tolist()]
            else:
                within = (np.abs(command) <= self._rated).all(axis=1)
                torque[rows] = command
                name, limits = "torque", [self._rated_list] * len(rows)
            for j in np.flatnonzero(~within).tolist():
                i = int(rows[j])
                reason = _out_of_limits(name, command[j], limits[j])
                q_des[i], qd_des[i], gravity[i] = np.nan, np.nan, np.nan
                velocity[i], velocity_mode[i] = np.nan, False
                self._safe(i, stamp, str(reason), out)
            ok_rows = rows[within]
            answered[ok_rows] = True
            for i in ok_rows.tolist():
                if self.fault[i] is not None:
                    self._log(i, "info", f"recovered from: {self.fault[i]}")
                    self.fault[i] = None
            self._remember(ok_rows, stamp, torque, velocity, velocity_mode, None)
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
        self._groups[self._group_of[i]].start(int(self._local_of[i]))
        self._started[i] = True
        self._t0_ns[i] = stamp_ns
        self._log(i, "info", f"running {s.controller} on trajectory {s.trajectory}")

    def _remember(self, rows: Vec, stamp: int, torque: Vec, velocity: Vec, velocity_mode: Flags,
                  reason: str | None) -> None:
        self._cmd_stamp[rows] = stamp
        self._cmd_torque[rows] = torque[rows]
        self._cmd_velocity[rows] = velocity[rows]
        self._cmd_velocity_mode[rows] = velocity_mode[rows]
        for i in np.asarray(rows, dtype=np.intp).reshape(-1).tolist():
            self._cmd_reason[int(i)] = reason

    def _safe(self, i: int, stamp: int, reason: str,
              out: tuple[Vec, Vec, Flags, list[str | None]]) -> None:
        """Row i gets the safe torque (never NaN), logged once per fault (ControlLoop._safe)."""
        torque, velocity, velocity_mode, reasons = out
        s = self.settings[i]
        if self.fault[i] != reason:
            self._log(i, "warn", f"safe command ({s.safe_command}): {reason}")
            self.fault[i] = reason
        gravity = (self._groups[self._group_of[i]].gravity_estimate(int(self._local_of[i]))
                   if self._started[i] else None)
        held = self._last_plausible_q[i] if self._has_plausible[i] else None
        torque[i] = safe_torque(s.safe_command, self.model, held, gravity)
        velocity[i], velocity_mode[i], reasons[i] = np.nan, False, reason
        self._remember(np.array([i]), stamp, torque, velocity, velocity_mode, reason)


def settings_of(controllers: Sequence[str], **common: Any) -> list[LoopSettings]:
    """LoopSettings.defaults(controller=name, **common) for each name (a convenience of tests
    and benchmarks)."""
    return [LoopSettings.defaults(controller=name, **common) for name in controllers]

