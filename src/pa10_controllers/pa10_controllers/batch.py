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

How: the runs are grouped by composition: the law family of their LawSpec (feedback x model x
model state; the gravity source and, for the inertia laws, the C+C terms are chosen per row) and
the structural options (velocity filter, anti-windup, push-back, skip-when-saturated); each group
runs its law ONCE per cycle on all its rows, with the gains and limits as (n, 6) arrays (runs of
one law with different parameters share a group), per-row state (integrals, adaptive estimates,
filter buffers, t0, stamps) and the references of all rows sampled at once
(`trajectories.TrajectoryRows`: any mix of names, origins and ramps). The rows are kept in group
order (each group a contiguous slice, its rows by gravity source), so a group's inputs are views;
G(q) and F(qd) of all rows (and at the reference, for the Wen-Bayard rows) are one call each per
cycle, shared by the groups (`_SharedTerms`); the model terms are `batch_model.ModelRows`. The
law itself is the scalar path's: the same `laws._feedback_term`, `_adaptation_error`,
`_feedforward` compositions bound to (n, 6) gains, and the array forms of the saturation,
push-back, anti-windup, gravity sources, clock and filter that the scalar path calls too
(`terms`, `gravity`, `trajectories`, `velocity_filter`).

Cost (bench/bench_batch_laws.py, bench/results/batch_laws.md): a cycle is a fixed number of numpy
calls per group plus a per-row part, so the batch wins from a few tens of rows on; at N = 1 it is
several times slower than ControlLoop (Python floats), which therefore stays the node's and the
single run's implementation, bound to this one by the contract test.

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
    model = "inertia" if law.model in ("full", "no_cc") else law.model     # with or without C+C per row
    return (law.feedback, model, law.model_state, config.velocity_filter if filtering else "none",
            config.velocity_filter_length if filtering else 1, config.anti_windup, config.pushback,
            config.skip_adaptation_when_saturated)


GRAVITY_ORDER = ("constant", "accelerometer", "roll_pitch", "adaptive")   # rows of a group, by source


def _span_of(kinds: list[str], kind: str) -> slice | None:
    """The slice of the (sorted) rows whose gravity source is `kind`, None if there is none."""
    where = [i for i, k in enumerate(kinds) if k == kind]
    return slice(where[0], where[-1] + 1) if where else None


class _SharedTerms:
    """G and F of every row of a cycle, computed once, at the first group that asks: at the
    measured state (q, qd) of every row (group order) and at the reference (q_d, qd_d) of the
    rows whose law evaluates its model along the reference (Wen-Bayard), stacked in one call."""

    def __init__(self, rows: ModelRows, reference_rows: Vec):
        self.rows = rows
        self.reference_rows = reference_rows      # group-order rows of the reference laws
        self._states: tuple[Vec, Vec, Vec, Vec] | None = None
        self._gravity: Vec | None = None
        self._friction: Vec | None = None

    def begin(self, q: Vec, qd: Vec, q_d: Vec, qd_d: Vec) -> None:
        self._states = (q, qd, q_d, qd_d)
        self._gravity = self._friction = None

    def _stacked(self, measured: Vec, reference: Vec) -> Vec:
        if len(self.reference_rows) == 0:
            return measured
        return np.concatenate([measured, reference[self.reference_rows]])

    def gravity_matrix(self) -> Vec:
        """G (N + n_ref, 6, 3): the rows' G(q), then G(q_d) of the reference rows."""
        if self._gravity is None:
            assert self._states is not None
            self._gravity = self.rows.gravity_matrix(self._stacked(self._states[0], self._states[2]))
        return self._gravity

    def friction(self) -> Vec:
        """F (N + n_ref, 6): the rows' F(qd), then F(qd_d) of the reference rows."""
        if self._friction is None:
            assert self._states is not None
            self._friction = self.rows.friction(self._stacked(self._states[1], self._states[3]))
        return self._friction


class _GroupModel:
    """ModelRows for one group (`terms.RigidBodyModel`): G and F asked at the group's own views of
    the cycle's states (q, qd, or the reference q_d, qd_d) are slices of the shared values;
    anything else is computed."""

    def __init__(self, shared: _SharedTerms, span: slice, reference_span: slice | None):
        rows = shared.rows
        self.terms = rows.terms
        self.inverse_dynamics = rows.inverse_dynamics
        self.coriolis_times = rows.coriolis_times
        self.matvec = rows.matvec
        self._rows, self._shared, self._span = rows, shared, span
        self._reference_span = reference_span   # where its reference rows are in the shared values
        # this cycle's q, qd, q_d, qd_d of the group when they are views of the cycle's arrays
        self.views: tuple[Vec, Vec, Vec, Vec] | None = None

    def gravity_matrix(self, q: Vec) -> Vec:
        views = self.views
        if views is not None:
            if q is views[0]:
                return self._shared.gravity_matrix()[self._span]
            if q is views[2] and self._reference_span is not None:
                return self._shared.gravity_matrix()[self._reference_span]
        return self._rows.gravity_matrix(q)

    def friction(self, qd: Vec) -> Vec:
        views = self.views
        if views is not None:
            if qd is views[1]:
                return self._shared.friction()[self._span]
            if qd is views[3] and self._reference_span is not None:
                return self._shared.friction()[self._reference_span]
        return self._rows.friction(qd)


class _Group:
    """The runs of one law family: its terms evaluated once per cycle on all its rows, the
    gravity source (constant, roll-pitch, accelerometer, adaptive) chosen per row."""

    def __init__(self, laws: list[LawSpec], rows: list[int], settings: list[LoopSettings],
                 configs: list[ControllerConfig], model: PA10Model, shared: _SharedTerms, span: slice,
                 reference_span: slice | None):
        law = laws[0]
        self.spec = law
        self.names = [spec.name for spec in laws]
        self.rows = np.array(rows, dtype=np.intp)       # the runs (batch rows), in group order
        self.span = span                                # where they are in the cycle's group order
        n = len(rows)
        self.every_row = np.arange(n)
        p = model.params
        k = float(p.gear_ratio)
        config = configs[0]
        self._model = _GroupModel(shared, span, reference_span)
        self._g_level = np.array([0.0, 0.0, -float(p.gravity)])
        self._g = float(p.gravity)
        # per-row numbers, from the scalar Controller of each row (its checks and conversions)
        controllers = [make_controller(spec.name, model, None, **dict(s.law_params))
                       for spec, s in zip(laws, settings)]
        self.gains = _stack_gains([_Gains.of(c, k) for c in configs])
        self.torque_limit = np.stack([c.torque_limit_nm for c in controllers])
        self.velocity_limit = np.stack([c.velocity_limit_radps for c in controllers])
        self.period = np.array([c.control_period_s for c in configs])
        rated_velocity = np.asarray(p.rated_velocity, dtype=float)
        self.windup_speed = np.stack([rated_velocity * c.antiwindup_velocity_zone for c in configs])
        self.lower = np.stack([c.pushback_lower_rad for c in configs])
        self.upper = np.stack([c.pushback_upper_rad for c in configs])
        sources = [c._adaptive_gravity for c in controllers]
        self.gain_joint = np.stack([s.gain_joint if s is not None else np.zeros(3) for s in sources])
        self.gravity_start = np.stack([s.start if s is not None else self._g_level for s in sources])
        kinds: list[str] = [spec.gravity for spec in laws]
        if kinds != sorted(kinds, key=GRAVITY_ORDER.index):
            raise ControllerError(f"_Group: rows not ordered by gravity source: {kinds}")
        self.adaptive = np.array(kinds) == "adaptive"
        self._accelerometer_rows = _span_of(kinds, "accelerometer")
        self._roll_pitch_rows = _span_of(kinds, "roll_pitch")
        self._adaptive_rows = _span_of(kinds, "adaptive")
        self.velocity_mode = law.command == "velocity"
        self.pid = law.feedback == "pid"
        self.anti_windup = bool(config.anti_windup)
        self.pushback = bool(config.pushback)
        self.skip_when_saturated = bool(config.skip_adaptation_when_saturated)
        self.filter_kind = config.velocity_filter
        self.filter_length = int(config.velocity_filter_length)
        self.filtering = self.filter_kind != "none" and self.filter_length > 1
        self.left_boundary = law.feedback == "sat_sliding"
        # the adaptation error of the family's adaptive law, on its adaptive rows
        self._feedback = _feedback_term(law, self.gains)
        full = np.array([spec.model == "full" for spec in laws])
        self._model_terms = _feedforward(law, self._model, self.gains, self._g_level,  # type: ignore[arg-type]
                                         full if law.model in ("full", "no_cc") else None)
        self._adaptation = (None if self._adaptive_rows is None else
                            _adaptation_error(dataclasses.replace(law, gravity="adaptive"),
                                              _Gains(*(field[self._adaptive_rows] for field in self.gains))))
        self._velocity_command = terms.velocity_limiter(self.velocity_limit)
        # per-row state (ControllerState of each row's law)
        self.has_prev = np.zeros(n, dtype=bool)
        self.t_prev = np.zeros(n)
        self.integral = np.zeros((n, 6))
        self.estimate = self.gravity_start.copy()
        self.last_gravity = np.tile(self._g_level, (n, 1))
        self._g_level_rows = np.tile(self._g_level, (n, 1))
        self.buffer = np.zeros((n, self.filter_length, 6))
        self.count = np.zeros(n, dtype=np.intp)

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
    def compute(self, running: Flags, t: Vec, q: Vec, qd: Vec, specific_force: Vec, roll_pitch: Vec,
                reference: tuple[Vec, Vec, Vec]) -> tuple[Vec, Vec, Vec, Vec, Flags, dict[int, str]]:
        """Controller.compute on every row of the group (views of the cycle's arrays, group
        order: t (n,) s, q, qd (n, 6), the IMU samples, the references (q_d, qd_d, qdd_d)); the
        state of the rows `running` (n,) only changes (the others' inputs are zeros: computed,
        never used). Returns (command (torque or velocity) (n, 6), q_d, qd_d (n, 6), g (n, 3),
        answered (n,): running without a law error, errors {group row: reason})."""
        errors: dict[int, str] = {}
        every = bool(running.all())
        q_d, qd_d, qdd_d = reference
        self._model.views = (q, qd, q_d, qd_d)
        dt = np.where(self.has_prev, t - self.t_prev, self.period)
        qd_model = self._filter(running, every, qd)
        g = self._gravity(specific_force, roll_pitch)
        if self.velocity_mode:
            command, _ = self._velocity_command(qd_d)
            self._commit(running, every, t, g)
            return command, q_d, qd_d, g, running, errors
        e = q - q_d
        ed = qd - qd_d
        integral = self.integral
        c = self._feedback(e, ed, qdd_d, integral)  # type: ignore[misc]  # torque laws have one
        if self._model_terms is None:
            u, G = c, None
        else:
            u, G = self._model_terms(q, qd_model, q_d, qd_d, qdd_d, e, ed, c, g)
        u, saturated = terms.clip_torque(u, self.torque_limit)
        good: Flags = running.copy()
        a = self._adaptive_rows
        if a is not None and self._adaptation is not None and G is not None:
            error, _ = self._adaptation(e[a], ed[a])
            update: Flags = running[a]
            if self.skip_when_saturated:
                stopped: Flags = np.logical_or.reduce(saturated[a], axis=1)
                if self.left_boundary:
                    stopped = stopped | terms.sat_sliding_left_boundary(error)
                update = update & ~stopped
            estimate = adaptation_step(self.estimate[a], self.gain_joint[a], dt[a, None], G[a], error)
            diverged = update & ~np.isfinite(estimate.sum(axis=1))
            if diverged.any():
                for j in np.flatnonzero(diverged).tolist():
                    errors[a.start + j] = f"adaptive gravity: update diverged to {estimate[j].tolist()}"
                good[a] &= ~diverged
                update = update & ~diverged
            self.estimate[a] = np.where(update[:, None], estimate, self.estimate[a])
        if self.pushback:
            u, saturated = terms.push_back_torque(q, u, saturated, self.lower, self.upper, self.torque_limit)
        bad = good & ~np.logical_and.reduce(np.isfinite(u), axis=1)
        if bad.any():
            for j in np.flatnonzero(bad).tolist():
                errors[j] = f"{self.names[j]}: non-finite command {u[j].tolist()} (gravity {g[j].tolist()})"
            good &= ~bad
            every = False
        if self.pid:
            if self.anti_windup:
                new_integral = terms.anti_windup_step(integral, e, qd, dt[:, None], saturated, self.windup_speed)
            else:
                new_integral = integral + e * dt[:, None]
            self.integral = new_integral if every else np.where(good[:, None], new_integral, integral)
        self._commit(good, every, t, g)
        return u, q_d, qd_d, g, good, errors

    def _commit(self, rows: Flags, every: bool, t: Vec, g: Vec) -> None:
        """The end of a cycle that answered (the rows `rows`): its clock and the gravity it used."""
        if every:
            self.t_prev, self.last_gravity = t.copy(), g.copy()
            self.has_prev[:] = True
            return
        self.t_prev = np.where(rows, t, self.t_prev)
        self.has_prev |= rows
        self.last_gravity = np.where(rows[:, None], g, self.last_gravity)

    def _filter(self, running: Flags, every: bool, qd: Vec) -> Vec:
        """VelocityFilter.push on the running rows: the filtered velocity [rad/s] of the model
        terms (the other rows' filters unchanged)."""
        if not self.filtering:
            return qd
        index = self.every_row if every else np.flatnonzero(running)
        count = self.count[index]
        first = count == 0
        if first.any():
            self.buffer[index[first]] = qd[index[first]][:, None, :]
        later = ~first
        if later.any():
            self.buffer[index[later], count[later] % self.filter_length] = qd[index[later]]
        self.count[index] = count + 1
        return filtered(self.buffer, self.filter_kind, 1)

    def _gravity(self, specific_force: Vec, roll_pitch: Vec) -> Vec:
        """The gravity source's value per row (gravity.py), (n, 3) m/s^2 base frame, a fresh
        array: the rows are ordered by source (constant, accelerometer, roll-pitch, adaptive)."""
        g = self._g_level_rows.copy()
        sensed = self._accelerometer_rows
        if sensed is not None:
            g[sensed] = -specific_force[sensed]
        sensed = self._roll_pitch_rows
        if sensed is not None:
            rp = roll_pitch[sensed]
            g[sensed] = np.stack(roll_pitch_gravity(self._g, rp[:, 0], rp[:, 1], np.sin, np.cos), axis=1)
        if self._adaptive_rows is not None:
            g[self._adaptive_rows] = self.estimate[self._adaptive_rows]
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
        self._model_rows = ModelRows(self.model)
        self._rated = np.asarray(self.model.params.rated_torque, dtype=float)
        self._rated_list: list[float] = self._rated.tolist()
        configs = [ControllerConfig.defaults().replace(**dict(s.law_params)) for s in self.settings]
        by_key: dict[tuple[Any, ...], list[int]] = {}
        for i, (s, config) in enumerate(zip(self.settings, configs)):
            by_key.setdefault(_group_key(law_spec(s.controller), config), []).append(i)
        for rows in by_key.values():     # each group's rows by gravity source: one slice per source
            rows.sort(key=lambda i: GRAVITY_ORDER.index(law_spec(self.settings[i].controller).gravity))
        self._groups: list[_Group] = []
        self._group_of = np.zeros(self.n, dtype=np.intp)
        self._local_of = np.zeros(self.n, dtype=np.intp)
        # group order: the rows of each group contiguous, so a group's inputs are views
        self._order = np.array([i for rows in by_key.values() for i in rows], dtype=np.intp)
        along_reference = [law_spec(self.settings[rows[0]].controller).model_state == "reference"
                           for rows in by_key.values()]
        reference_rows: list[int] = []
        start = 0
        for rows, reference in zip(by_key.values(), along_reference):
            if reference:
                reference_rows += range(start, start + len(rows))
            start += len(rows)
        self._shared = _SharedTerms(self._model_rows, np.array(reference_rows, dtype=np.intp))
        start, reference_start = 0, self.n
        for rows, reference in zip(by_key.values(), along_reference):
            span = slice(start, start + len(rows))
            start += len(rows)
            reference_span = None
            if reference:
                reference_span = slice(reference_start, reference_start + len(rows))
                reference_start += len(rows)
            group = _Group([law_spec(self.settings[i].controller) for i in rows], rows,
                           [self.settings[i] for i in rows], [configs[i] for i in rows], self.model,
                           self._shared, span, reference_span)
            self._group_of[rows] = len(self._groups)
            self._local_of[rows] = np.arange(len(rows))
            self._groups.append(group)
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
        self._shared.begin(q_g, qd_g, reference[0], reference[1])
        command_g, q_d_g, qd_d_g = np.full((n, 6), np.nan), np.full((n, 6), np.nan), np.full((n, 6), np.nan)
        gravity_g, done_g = np.full((n, 3), np.nan), np.zeros(n, dtype=bool)
        for group in self._groups:
            span = group.span
            running = run_g[span]
            if not running.any():
                continue
            command, q_d, qd_d, g, done, errors = group.compute(
                running, t_g[span], q_g[span], qd_g[span], force_g[span], rp_g[span],
                (reference[0][span], reference[1][span], reference[2][span]))
            for j, reason in errors.items():
                self._safe(int(group.rows[j]), stamp, reason, out)
            command_g[span], q_d_g[span], qd_d_g[span], gravity_g[span], done_g[span] = command, q_d, qd_d, g, done
        # back to batch order; the loop's output checks (ControlLoop._answer)
        done = np.zeros(n, dtype=bool)
        done[order] = done_g
        command_b = np.empty((n, 6))
        command_b[order] = command_g
        q_des[order], qd_des[order], gravity[order] = q_d_g, qd_d_g, gravity_g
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
        self._groups[self._group_of[i]].start(int(self._local_of[i]))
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
        gravity = (self._groups[self._group_of[i]].gravity_estimate(int(self._local_of[i]))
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

