"""The plant's one integrator of a 2 ms step (Appendix C), compiled, for one run or a batch.

``integrate(rows, ...)`` advances the runs ``rows`` of (N, 6) state arrays by one control period
under torques held over the step (or the servo's PI velocity loop), given each run's rigid-body
terms of the step (bias, inertia: ``ArmPlant._rigid_body_terms``). ``ArmPlant`` calls it with
N = 1 and ``BatchPlant`` with its N rows: one implementation, so a run's numbers do not depend on
whether it was stepped alone or in a batch, nor on its place in one (each row is its own loop).

Per run, the structure of the thesis' Matlab solver:
- C.1: 2^n sub-steps of h = dt / n, n doubled (the attempt discarded, the state restored) while a
  sub-step changes a state by more than the run's tolerance (rad, rad/s), up to substeps_max,
  where every sub-step runs and the step counts a limit hit; the next step starts at n / 2.
- rigid joints (``_substep_rigid``): friction implicit, linearised about the current velocity on
  its table segment, C.2's stiction (a joint at rest whose driving torque lies in its static
  band is held while the torque holding it stays in the band), the sign-change stop (C.1), the
  velocity limit (C.2), positions by the trapezoid rule.
- compliant joints (``_substep_compliant``): the two-mass joint with the transmission
  spring-damper at the end of the sub-step (backward Euler), the same friction, stiction on the
  motor, limits and trapezoid rule.
The per-run LU factors of (inertia + diag(added)), stuck rows and columns replaced by the
identity, are kept while their diagonal and stuck set stay the same (most sub-steps).

Units: rad, rad/s, N m, kg m^2, s. Compiled by numba (``pa10_dynamics.compiled.jit``: the
machine code is cached in ``__pycache__`` after the first use; ``PA10_NO_JIT=1`` in the
environment runs the same functions as plain Python, slow: for debugging).
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from pa10_dynamics import compiled
from pa10_dynamics.compiled import jit as _jit
from pa10_dynamics.compiled import segment_of

# STATUS_NOT_FINITE: ``step_row``'s rigid-body terms were not finite (the state left unchanged)
STATUS_OK, STATUS_SINGULAR, STATUS_NOT_FINITE = 0, 1, 2


@dataclass(frozen=True)
class SubstepConstants:
    """Each run's constants of the integrator, row i = run i (N runs).

    (N, 6): rated_torque N m, velocity_limit rad/s, kp N m s/rad and ki N m/rad (the velocity
    loop), static_neg / static_pos N m (the static band of C.2), stiffness N m/rad, damping
    N m s/rad and motor_inertia kg m^2 (compliance; zeros for rigid runs). (N,): compliant,
    friction_on (bool), stick_velocity rad/s, tolerance, substeps_min, substeps_max.
    The friction table (eq. 3.19) as line segments per joint (``friction_segments``):
    friction_velocity (T, 6, W + 1) breakpoints rad/s with (0, 0) inserted, friction_torque (T, 6,
    W + 1) N m, friction_slope (T, 6, W) and its positive part friction_implicit N m s/rad,
    friction_last (T, 6) the number of segments of each joint's table: rows of T distinct tables,
    run i using row friction_row[i] (N,) (runs share their tables: a batch's tables stay in cache).
    """

    compliant: np.ndarray
    friction_on: np.ndarray
    stick_velocity: np.ndarray
    tolerance: np.ndarray
    substeps_min: np.ndarray
    substeps_max: np.ndarray
    rated_torque: np.ndarray
    velocity_limit: np.ndarray
    kp: np.ndarray
    ki: np.ndarray
    static_neg: np.ndarray
    static_pos: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    motor_inertia: np.ndarray
    friction_velocity: np.ndarray
    friction_torque: np.ndarray
    friction_slope: np.ndarray
    friction_implicit: np.ndarray
    friction_last: np.ndarray
    friction_row: np.ndarray

    @classmethod
    def stack(cls, runs: Sequence[SubstepConstants]) -> SubstepConstants:
        """The rows of several runs' constants in one: the per-run fields concatenated, the distinct
        friction tables kept once each (padded to the widest) with each run's row."""
        width = max(r.friction_slope.shape[2] for r in runs)
        fields: dict[str, np.ndarray] = {}
        for name in cls.__dataclass_fields__:
            if name not in _TABLE_FIELDS and name != "friction_row":
                fields[name] = np.ascontiguousarray(np.concatenate([getattr(r, name) for r in runs]))
        tables: dict[bytes, int] = {}
        columns: list[list[np.ndarray]] = [[] for _ in _TABLE_FIELDS]
        rows = np.empty(sum(r.friction_row.size for r in runs), dtype=np.int64)
        k = 0
        for r in runs:
            for i in r.friction_row.tolist():
                parts = [getattr(r, name)[i:i + 1] for name in _TABLE_FIELDS]
                parts = [np.pad(p, ((0, 0), (0, 0), (0, width + (name in _POINT_FIELDS) - p.shape[2])))
                         if p.ndim == 3 else p for p, name in zip(parts, _TABLE_FIELDS)]
                key = b"".join(p.tobytes() for p in parts)
                if key not in tables:
                    tables[key] = len(tables)
                    for column, part in zip(columns, parts):
                        column.append(part)
                rows[k] = tables[key]
                k += 1
        for name, column in zip(_TABLE_FIELDS, columns):
            fields[name] = np.ascontiguousarray(np.concatenate(column))
        fields["friction_row"] = rows
        return cls(**fields)

    def as_tuple(self) -> tuple[np.ndarray, ...]:
        return tuple(getattr(self, name) for name in self.__dataclass_fields__)


_TABLE_FIELDS = ("friction_velocity", "friction_torque", "friction_slope", "friction_implicit", "friction_last")
_POINT_FIELDS = ("friction_velocity", "friction_torque")  # one more column than segments


def friction_segments(velocity: Sequence[Sequence[float]], torque: Sequence[Sequence[float]]
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """One run's friction arrays of ``SubstepConstants`` (shapes (1, 6, W + 1), (1, 6, W + 1),
    (1, 6, W), (1, 6, W), (1, 6), and its row (1,): 0) from each joint's sorted breakpoints (rad/s) and torques (N m),
    (0, 0) included. The slope of each segment is (f1 - f0) / (v1 - v0); its positive part is the
    implicit one (a falling, Stribeck, segment stays explicit: the solved matrix stays positive
    definite)."""
    width = max(len(v) for v in velocity) - 1
    v_out, f_out = np.zeros((1, 6, width + 1)), np.zeros((1, 6, width + 1))
    slope_out, implicit_out = np.zeros((1, 6, width)), np.zeros((1, 6, width))
    last = np.zeros((1, 6), dtype=np.int64)
    for j, (v, f) in enumerate(zip(velocity, torque)):
        slope = [(f1 - f0) / (v1 - v0) for v0, v1, f0, f1 in zip(v, v[1:], f, f[1:])]
        v_out[0, j, :len(v)], f_out[0, j, :len(f)] = v, f
        slope_out[0, j, :len(slope)] = slope
        implicit_out[0, j, :len(slope)] = [max(x, 0.0) for x in slope]
        last[0, j] = len(v) - 1
    return v_out, f_out, slope_out, implicit_out, last, np.zeros(1, dtype=np.int64)


class SubstepCounters:
    """Each run's counters (N,) int64, added to by ``integrate``: stuck_substeps (sub-steps with a
    joint stuck), velocity_clamps (sub-steps with a velocity clamped), substep_limit_hits (steps
    that went past the tolerance at substeps_max); and last_substeps, the n of the last step (set).
    Rows of one (4, N) array, so that zeroing them is one call."""

    def __init__(self, values: np.ndarray) -> None:
        self.values = values
        self.stuck_substeps, self.velocity_clamps, self.substep_limit_hits, self.last_substeps = values

    @classmethod
    def zeros(cls, n: int) -> SubstepCounters:
        return cls(np.zeros((4, n), dtype=np.int64))


def integrate(rows: np.ndarray, velocity_mode: np.ndarray, target: np.ndarray, noise: np.ndarray,
              bias: np.ndarray, inertia: np.ndarray, dt: float, state: tuple[np.ndarray, ...],
              substeps: np.ndarray, constants: tuple[np.ndarray, ...], counters: SubstepCounters) -> np.ndarray:
    """Step the runs ``rows`` (M,) int64 of the (N, ...) arrays by dt [s]; returns each row's
    status (M,) (``STATUS_OK``, ``STATUS_SINGULAR``: its inertia could not be inverted, its state
    left at the step's start).

    velocity_mode (M,) bool: the row's target is a joint velocity rad/s for the servo's PI loop
    (else a torque N m); target and noise (M, 6): the saturated command and the torque noise N m
    of the step; bias (M, 6) N m and inertia (M, 6, 6) kg m^2: the step's rigid-body terms (the
    link inertia Q(q) with compliance, Q(q) + Q_M without). state: (motor_q, motor_qd, link_q,
    link_qd, integral, applied, stuck), (N, 6) each, updated in place (link_* ignored for rigid
    runs: the caller mirrors them); substeps (N,) int64: each run's first n (set to the next's).
    constants: ``SubstepConstants.as_tuple()``.
    """
    status = np.zeros(rows.size, dtype=np.int64)
    c = compiled.kernel_array  # one compiled specialisation: C-contiguous, writable inputs
    _integrate_rows(c(rows, np.int64), c(velocity_mode, np.bool_), c(target), c(noise), c(bias), c(inertia),
                    float(dt), state, substeps,
                    constants, counters.stuck_substeps, counters.velocity_clamps, counters.substep_limit_hits,
                    counters.last_substeps, status)
    return status


class RowScratch:
    """The (1, ...) arrays ``step_row`` reads and writes for one run (``ArmPlant``), allocated
    once: the step's saturated target and torque noise (1, 6), its base (``moving`` (1,) bool,
    rotation (1, 3, 3), free-flyer twist and acceleration (1, 6)), the midpoint configuration,
    the rigid-body terms (bias (1, 6), inertia (1, 6, 6)), the velocity-mode flag, the status and
    the row index (0) of the one-run arrays."""

    def __init__(self) -> None:
        self.target, self.noise = np.zeros((1, 6)), np.zeros((1, 6))
        self.moving = np.zeros(1, dtype=np.bool_)
        self.rotation, self.ff_velocity, self.ff_acceleration = np.zeros((1, 3, 3)), np.zeros((1, 6)), np.zeros((1, 6))
        self.midpoint, self.bias, self.inertia = np.zeros((1, 6)), np.zeros((1, 6)), np.zeros((1, 6, 6))
        self.velocity_mode, self.status = np.zeros(1, dtype=np.bool_), np.zeros(1, dtype=np.int64)
        self.rows = np.zeros(1, dtype=np.int64)


def step_row(velocity_mode: bool, value: np.ndarray, limit: np.ndarray, dt: float, arm: tuple[np.ndarray, ...],
             link_inertia_offset: np.ndarray, state: tuple[np.ndarray, ...], substeps: np.ndarray,
             constants: tuple[np.ndarray, ...], counters: SubstepCounters, scratch: RowScratch) -> tuple[int, bool]:
    """One run's whole step in one compiled call (``ArmPlant.step``: N = 1): the command
    saturated at ``limit`` (6,) (rated torque N m, or rated velocity rad/s in velocity mode), the
    rigid-body terms at the step-midpoint configuration q + dt/2 q' and the step-start velocity
    q' (``pa10_dynamics.compiled.rigid_body_terms_rows`` on ``arm``; the base in ``scratch``: its
    ``moving`` flag and free-flyer form), their finiteness, the link side's inertia (diagonal
    minus ``link_inertia_offset`` (6,) kg m^2: the motor inertia with compliance, else zeros),
    then ``integrate``'s sub-steps with ``scratch.noise``. The same operations, in the same order,
    as those calls made one by one (bit for bit: BatchPlant makes them one by one,
    tests/pa10_sim/test_batch_plant.py).

    Returns (status, saturated): ``STATUS_OK``, ``STATUS_SINGULAR`` or ``STATUS_NOT_FINITE`` (the
    state unchanged), and whether the command was clipped. ``counters`` hold this step's counts."""
    k = compiled.kernel_array
    x = scratch
    status, saturated = _step_row(bool(velocity_mode), k(value), limit, float(dt), arm, link_inertia_offset, state,
                                  substeps, constants, counters.values, x.target, x.noise, x.moving, x.rotation,
                                  x.ff_velocity, x.ff_acceleration, x.midpoint, x.bias, x.inertia, x.velocity_mode,
                                  x.rows, x.status)
    return int(status), bool(saturated)


@_jit
def _step_row(velocity_mode, value, limit, dt, arm, offset, state, substeps, constants, counters, target, noise,
              moving, rotation, ff_velocity, ff_acceleration, midpoint, bias, inertia, modes, rows, status):
    saturated = False
    for j in range(6):  # np.minimum(np.maximum(value, -limit), limit), the values being finite
        low, high, v = -limit[j], limit[j], value[j]
        clipped = v if v >= low else low
        clipped = clipped if clipped <= high else high
        target[0, j] = clipped
        saturated = saturated or clipped != v
    link_q, link_qd = state[2], state[3]
    half_dt = 0.5 * dt
    for j in range(6):
        midpoint[0, j] = link_q[0, j] + half_dt * link_qd[0, j]
    compiled.rigid_body_terms_rows(midpoint, link_qd, rows, moving, rotation, ff_velocity, ff_acceleration, arm,
                                   bias, inertia)
    for j in range(6):
        if not np.isfinite(bias[0, j]):
            return STATUS_NOT_FINITE, saturated
        for i in range(6):
            if not np.isfinite(inertia[0, j, i]):
                return STATUS_NOT_FINITE, saturated
    for j in range(6):
        inertia[0, j, j] -= offset[j]
    counters[:] = 0
    modes[0] = velocity_mode
    status[0] = STATUS_OK
    _integrate_rows(rows, modes, target, noise, bias, inertia, dt, state, substeps, constants, counters[0],
                    counters[1], counters[2], counters[3], status)
    return status[0], saturated


def compile_ahead() -> None:
    """Compile the integrator now (or load it from numba's cache, ``__pycache__``): one step of a
    dummy rigid run (and pa10_dynamics' kernels). The first use after an install or an edit
    compiles for about 20 s; `make` calls this once so that no node or test pays it inside a
    start-up timeout."""
    compiled.compile_ahead()
    f = np.zeros
    constants = SubstepConstants(
        f(1, dtype=bool), f(1, dtype=bool), f(1), np.ones(1), np.ones(1, dtype=np.int64), np.ones(1, dtype=np.int64),
        np.ones((1, 6)), np.ones((1, 6)), f((1, 6)), f((1, 6)), -np.ones((1, 6)), np.ones((1, 6)), f((1, 6)),
        f((1, 6)), f((1, 6)), *friction_segments([[-1.0, 0.0, 1.0]] * 6, [[-1.0, 0.0, 1.0]] * 6))
    state = (f((1, 6)), f((1, 6)), f((1, 6)), f((1, 6)), f((1, 6)), f((1, 6)), f((1, 6), dtype=bool))
    integrate(np.zeros(1, dtype=np.int64), f(1, dtype=bool), f((1, 6)), f((1, 6)), f((1, 6)),
              np.eye(6)[None].copy(), 0.002, state, np.ones(1, dtype=np.int64), constants.as_tuple(),
              SubstepCounters.zeros(1))
    eye = np.tile(np.eye(3), (1, 6, 1, 1))
    arm = (eye, f((1, 6, 3)), np.ones((1, 6)), f((1, 6, 3)), eye.copy(), np.ones((1, 6)), np.ones(1))
    step_row(False, f(6), np.ones(6), 0.002, arm, f(6), state, np.ones(1, dtype=np.int64), constants.as_tuple(),
             SubstepCounters.zeros(1), RowScratch())
    friction_at(constants, 0, f(6))


def friction_at(constants: SubstepConstants, run: int, velocity: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(F (6,) N m, implicit slope (6,) N m s/rad) of run ``run``'s friction segments at six joint
    velocities rad/s: what the sub-steps use."""
    c = constants
    values, slopes = np.empty(6), np.empty(6)
    for j in range(6):
        values[j], slopes[j] = _friction(int(c.friction_row[run]), j, float(velocity[j]), c.friction_velocity,
                                         c.friction_torque, c.friction_slope, c.friction_implicit, c.friction_last)
    return values, slopes


@_jit
def _factor(matrix: np.ndarray, pivots: np.ndarray) -> bool:
    """LU factorisation with partial pivoting of a (6, 6) matrix in place (L unit lower, U upper,
    as LAPACK's dgetrf): row k was swapped with row pivots[k]. False when a pivot is exactly zero
    (singular, as dgesv reports it)."""
    for col in range(6):
        pivot_row = col
        largest = abs(matrix[col, col])
        for r in range(col + 1, 6):
            if abs(matrix[r, col]) > largest:
                largest, pivot_row = abs(matrix[r, col]), r
        pivots[col] = pivot_row
        if matrix[pivot_row, col] == 0.0:
            return False
        if pivot_row != col:
            for c in range(6):
                matrix[col, c], matrix[pivot_row, c] = matrix[pivot_row, c], matrix[col, c]
        pivot = matrix[col, col]
        for r in range(col + 1, 6):
            factor = matrix[r, col] / pivot
            matrix[r, col] = factor
            for c in range(col + 1, 6):
                matrix[r, c] -= factor * matrix[col, c]
    return True


@_jit
def _solve(inertia: np.ndarray, added: np.ndarray, stuck: np.ndarray, rhs: np.ndarray, out: np.ndarray,
           lu: np.ndarray, pivots: np.ndarray, key_added: np.ndarray, key_stuck: np.ndarray) -> bool:
    """out = (inertia + diag(added))^-1 rhs, the rows and columns of the ``stuck`` joints replaced
    by the identity (their out = rhs, which the callers zero). The LU factors are kept while
    ``added`` and ``stuck`` equal their key (key_added[0] NaN: none yet). False: singular."""
    fresh = False
    for j in range(6):
        if key_added[j] != added[j] or key_stuck[j] != stuck[j]:
            fresh = True
    if fresh:
        for r in range(6):
            for c in range(6):
                lu[r, c] = inertia[r, c]
            lu[r, r] += added[r]
        for j in range(6):
            if stuck[j]:
                for c in range(6):
                    lu[j, c] = 0.0
                    lu[c, j] = 0.0
                lu[j, j] = 1.0
        if not _factor(lu, pivots):
            key_added[0] = np.nan
            return False
        for j in range(6):
            key_added[j], key_stuck[j] = added[j], stuck[j]
    for r in range(6):
        out[r] = rhs[r]
    for r in range(6):  # P rhs (the row swaps in order), then L y = P rhs, then U out = y
        p = pivots[r]
        if p != r:
            out[r], out[p] = out[p], out[r]
    for r in range(1, 6):
        for c in range(r):
            out[r] -= lu[r, c] * out[c]
    for r in range(5, -1, -1):
        for c in range(r + 1, 6):
            out[r] -= lu[r, c] * out[c]
        out[r] /= lu[r, r]
    return True


@_jit
def _friction(t: int, j: int, velocity: float, fv: np.ndarray, ff: np.ndarray, fs: np.ndarray, fi: np.ndarray,
              last: np.ndarray) -> tuple[float, float]:
    """(F N m, implicit slope N m s/rad) of table t's joint j at ``velocity`` rad/s: the segment
    [v_k, v_k+1] holding it, the end segments extended (``bisect_right(v, x, 1, last) - 1``)."""
    k = segment_of(fv[t, j], last[t, j], velocity)
    return ff[t, j, k] + fs[t, j, k] * (velocity - fv[t, j, k]), fi[t, j, k]


@_jit
def _integrate_rows(rows, velocity_mode, target, noise, bias, inertia, dt, state, substeps,
                    constants, stuck_substeps, velocity_clamps, substep_limit_hits, last_substeps, status):
    motor_q, motor_qd, link_q, link_qd, integral, applied, stuck = state
    (compliant, friction_on, stick_velocity, tolerance, substeps_min, substeps_max, rated_torque, velocity_limit,
     kp, ki, static_neg, static_pos, stiffness, damping, motor_inertia, fv, ff, fs, fi, last, table) = constants
    # per-row work arrays, reused: the attempt's state and the solver's factors
    q, w, lq, lv, integ, u = np.empty(6), np.empty(6), np.empty(6), np.empty(6), np.empty(6), np.empty(6)
    held_now, no_stuck = np.zeros(6, dtype=np.bool_), np.zeros(6, dtype=np.bool_)
    driving, rhs, added, acc, masked = np.empty(6), np.empty(6), np.empty(6), np.empty(6), np.empty(6)
    r_m, a_m, s, b_h = np.empty(6), np.empty(6), np.empty(6), np.empty(6)
    lu, pivots = np.empty((6, 6)), np.zeros(6, dtype=np.int64)
    key_added, key_stuck = np.empty(6), np.zeros(6, dtype=np.bool_)
    for m in range(rows.size):
        i = rows[m]
        key_added[0] = np.nan  # a new inertia: no factors yet
        n = max(substeps[i], substeps_min[i])
        mode = velocity_mode[m]
        singular = False
        while True:
            h = dt / n
            half = 0.5 * h
            at_limit = n >= substeps_max[i]
            for j in range(6):
                q[j], w[j], integ[j] = motor_q[i, j], motor_qd[i, j], integral[i, j]
                lq[j], lv[j] = link_q[i, j], link_qd[i, j]
                if compliant[i]:
                    s[j] = h * stiffness[i, j] + damping[i, j]
                    b_h[j] = motor_inertia[i, j] / h
            finished, exceeded = True, False
            for _ in range(n):
                # the applied torque of the sub-step: held, or the servo's PI velocity loop on the
                # motor velocity (anti-windup: no integration while saturated)
                for j in range(6):
                    if mode:
                        error = target[m, j] - w[j]
                        increment = ki[i, j] * error * h
                        raw = kp[i, j] * error + integ[j] + increment
                        rated = rated_torque[i, j]
                        if raw >= rated or raw <= -rated:
                            u[j] = (rated if raw > 0.0 else -rated) + noise[m, j]
                        else:
                            u[j] = raw + noise[m, j]
                            integ[j] = integ[j] + increment
                    else:
                        u[j] = target[m, j] + noise[m, j]
                if compliant[i]:
                    change, any_stuck, clamped, ok = _substep_compliant(
                        i, m, h, half, q, w, lq, lv, u, bias, inertia, s, b_h, held_now, no_stuck, r_m, a_m, rhs,
                        added, acc,
                        friction_on, stick_velocity, static_neg, static_pos, stiffness, damping, velocity_limit,
                        fv, ff, fs, fi, last, table, lu, pivots, key_added, key_stuck)
                else:
                    change, any_stuck, clamped, ok = _substep_rigid(
                        i, m, h, half, q, w, u, bias, inertia, held_now, driving, rhs, added, acc, masked,
                        friction_on, stick_velocity, static_neg, static_pos, velocity_limit,
                        fv, ff, fs, fi, last, table, lu, pivots, key_added, key_stuck)
                if not ok:
                    singular = True
                    break
                stuck_substeps[i] += any_stuck
                velocity_clamps[i] += clamped
                if change > tolerance[i]:
                    if not at_limit:
                        finished = False
                        break
                    exceeded = True
            if singular or finished or at_limit:
                break
            n *= 2
        if singular:
            status[m] = 1
            continue
        for j in range(6):  # the last attempt's end state; applied and stuck: its last sub-step's
            motor_q[i, j], motor_qd[i, j], integral[i, j] = q[j], w[j], integ[j]
            applied[i, j], stuck[i, j] = u[j], held_now[j]
            link_q[i, j], link_qd[i, j] = (lq[j], lv[j]) if compliant[i] else (q[j], w[j])
        substep_limit_hits[i] += exceeded
        last_substeps[i] = n
        substeps[i] = max(n // 2, substeps_min[i])  # C.1: the next step tries half


@_jit
def _substep_rigid(i, m, h, half, q, w, u, bias, inertia, held, driving, rhs, added, acc, masked,
                   friction_on, stick_velocity, static_neg, static_pos, velocity_limit,
                   fv, ff, fs, fi, last, table, lu, pivots, key_added, key_stuck):
    """One rigid sub-step, friction implicit (linearised about the current velocity v = w):
        (Q + Q_M + h F'(v)) (v' - v) / h = u - bias - F(v),   q' = q + h (v + v') / 2
    with C.2's stiction: joints at rest whose driving torque u - bias lies in the static band are
    held (v' = 0) as long as the torque holding them, given the free joints' accelerations, stays
    in the band. Returns (largest change of a state, any joint stuck, a velocity clamped, not singular)."""
    on = friction_on[i]
    at_rest = stick_velocity[i]
    any_held = False
    for j in range(6):
        driving[j] = u[j] - bias[m, j]  # the "internal part" of C.2: all but friction
        if on:
            f, slope = _friction(table[i], j, w[j], fv, ff, fs, fi, last)
            held[j] = (-at_rest < w[j]) and (w[j] < at_rest) and (static_neg[i, j] < driving[j]) \
                and (driving[j] < static_pos[i, j])
            rhs[j] = driving[j] - f
            added[j] = h * slope
        else:
            held[j] = False
            rhs[j] = driving[j]
            added[j] = 0.0
        any_held = any_held or held[j]
    while True:  # terminates: every pass either stops or releases at least one joint
        for j in range(6):
            masked[j] = 0.0 if held[j] else rhs[j]
        if not _solve(inertia[m], added, held, masked, acc, lu, pivots, key_added, key_stuck):
            return 0.0, False, False, False
        if not any_held:
            break
        # torque friction must supply to keep the stuck joints still, given the free joints'
        # accelerations; a joint whose holding torque leaves the static band breaks away
        breaking = False
        for j in range(6):
            if held[j]:
                holding = driving[j] - (inertia[m, j, 0] * acc[0] + inertia[m, j, 1] * acc[1]
                                        + inertia[m, j, 2] * acc[2] + inertia[m, j, 3] * acc[3]
                                        + inertia[m, j, 4] * acc[4] + inertia[m, j, 5] * acc[5])
                if holding <= static_neg[i, j] or holding >= static_pos[i, j]:
                    held[j], breaking = False, True
        if not breaking:
            break
        any_held = False
        for j in range(6):
            any_held = any_held or held[j]
    change, clamped = 0.0, False
    for j in range(6):
        w_new = 0.0 if held[j] else w[j] + h * acc[j]
        if on and w[j] * w_new < 0.0:
            w_new = 0.0  # C.1 (stop_vect > 6): a sign change within one sub-step stops the joint there
        lim = velocity_limit[i, j]
        if w_new > lim or w_new < -lim:  # C.2 velocity limit
            w_new, clamped = (lim if w_new > 0.0 else -lim), True
        x_new = q[j] + half * (w[j] + w_new)  # trapezoid: exact for the velocity's linear ramp
        change = max(change, abs(w_new - w[j]), abs(x_new - q[j]))
        q[j], w[j] = x_new, w_new
    return change, any_held, clamped, True


@_jit
def _substep_compliant(i, m, h, half, theta, vm, q, vl, u, bias, inertia, s, b_h, held, no_stuck, r_m, a_m, r_l,
                       added, acc, friction_on, stick_velocity, static_neg, static_pos, stiffness, damping,
                       velocity_limit, fv, ff, fs, fi, last, table, lu, pivots, key_added, key_stuck):
    """Two-mass joint: B th'' = u - F(th') - tau_s; Q(q) q'' + bias(q, q') = tau_s,
    tau_s = K (th - q) + D (th' - q'); the spring-damper at the end of the sub-step (backward
    Euler), friction linearised about the motor velocity (implicit). Implicit in the new
    velocities (w = th', v = q', d = th - q, s = h K + D, f = F'(w)):
        B (w' - w) / h = u - F(w) - f (w' - w) - K d - s (w' - v')
        Q (v' - v) / h + bias = K d + s (w' - v')
    The motor row gives w' = (r_m + s v') / a_m with r_m = B w / h + u - F + f w - K d,
    a_m = B / h + s + f (a stuck motor: w' = 0); put in the link row it leaves
        (Q + h S) (v' - v) / h = K d - bias + free s r_m / a_m - S v,   S = s - free s^2 / a_m.
    Positions by the trapezoid rule. Returns (largest change, any motor stuck, clamped, not singular)."""
    on = friction_on[i]
    at_rest = stick_velocity[i]
    any_held = False
    for j in range(6):
        if on:
            f, slope = _friction(table[i], j, vm[j], fv, ff, fs, fi, last)
        else:
            f, slope = 0.0, 0.0
        k_deflection = stiffness[i, j] * (theta[j] - q[j])
        net = u[j] - (k_deflection + damping[i, j] * (vm[j] - vl[j]))
        # C.2: a motor at rest whose net driving torque u - tau_s lies in the static band sticks
        held[j] = on and (-at_rest < vm[j]) and (vm[j] < at_rest) and (static_neg[i, j] < net) \
            and (net < static_pos[i, j])
        if held[j]:
            any_held = True
            r_m[j], a_m[j] = 0.0, 1.0
            r_l[j] = k_deflection - bias[m, j] - s[j] * vl[j]
            added[j] = h * s[j]
        else:
            a = b_h[j] + s[j] + slope
            r = b_h[j] * vm[j] + (u[j] - f) + slope * vm[j] - k_deflection
            s_free = s[j] - s[j] * s[j] / a
            r_m[j], a_m[j] = r, a
            r_l[j] = k_deflection - bias[m, j] + s[j] * r / a - s_free * vl[j]
            added[j] = h * s_free
    if not _solve(inertia[m], added, no_stuck, r_l, acc, lu, pivots, key_added, key_stuck):
        return 0.0, False, False, False
    change, clamped = 0.0, False
    for j in range(6):
        v_new = vl[j] + h * acc[j]
        w_new = 0.0 if held[j] else (r_m[j] + s[j] * v_new) / a_m[j]
        if on and vm[j] * w_new < 0.0:
            w_new = 0.0  # C.1: a sign change within one sub-step stops the motor there
        lim = velocity_limit[i, j]
        if w_new > lim or w_new < -lim:  # C.2 velocity limit
            w_new, clamped = (lim if w_new > 0.0 else -lim), True
        th_new, x_new = theta[j] + half * (vm[j] + w_new), q[j] + half * (vl[j] + v_new)
        change = max(change, abs(th_new - theta[j]), abs(w_new - vm[j]), abs(x_new - q[j]), abs(v_new - vl[j]))
        theta[j], vm[j], q[j], vl[j] = th_new, w_new, x_new, v_new
    return change, any_held, clamped, True
