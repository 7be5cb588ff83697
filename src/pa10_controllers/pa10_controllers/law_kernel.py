"""Every control law's cycle, compiled per row: what `laws.Controller.compute` calls with one row
and `batch.BatchControlLoop` with all its rows (issue 11: one implementation).

`law_rows` runs, row by row, the chain of `laws` (the module docstring's steps 1-8), each row with
its law's codes (feedback x model x model state, the structural options) and numbers (gains,
limits, gravity source, the C+C terms) as bound once in a `LawRow`, each step the formula of the
term it names (`terms` has them one by one with their equations):

  1. model velocity: the velocity filter (mean, median, (mean + median) / 2 of the last L samples
     per joint, the buffer filled with the first sample; `velocity_filter`);
  2. gravity g (3,) m/s^2, base frame: constant (0, 0, -g), accelerometer -f (eq. 8.3), roll-pitch
     g (sin b, -sin a cos b, -cos a cos b) (eq. 8.2), adaptive: the estimate;
  3. feedback c from e = q - q_d, e' = qd - qd_d (eq. 5.13): PD -Kp e - Kd e' (5.3), PID
     - Ki int e (5.5), saturated sliding -K sat(s / phi) (5.7), sliding -Kd s (5.20) with
     s = e' + Lambda e, linearised PD qdd_d - Kd e' - Kp e (5.12, an acceleration);
  4. model: u = G(q_m) g + F(v_m) + inertia + c (eqs. 5.9, 5.10, 5.14, 5.17, 5.21), inertia the
     linearisation Q(q) c + C qd (5.11), Wen-Bayard Q(q_d) qdd_d + C(q_d, qd_d) qd_d (5.17) or
     Slotine-Li Q(q) qdd_r + C(q, v_m) qd_r (5.19-5.21), each by RNEA minus its G g_level;
  5. u clipped at the torque limits (Appendix D);
  6. the adaptive estimate g_hat - Gamma/k dt G(q_m)^T err (Appendix D, eqs. 8.9-8.15) unless the
     cycle saturated (section 8.2.4);
  7. joint-limit push-back: -+limit at or beyond a limit (Appendix D);
  8. int e dt += e dt, held where saturated or |qd| > the anti-windup speed (eq. 5.6).
The velocity law (PA10_vel) runs 1, 2 and qd_d clipped at the velocity limits.

Units as `terms`: rad, rad/s, rad/s^2, joint-side N m, m/s^2 in the arm base frame. The model
terms: G(q) by `pa10_dynamics.compiled.gravity_matrix_rows`, inverse dynamics by its
`inverse_dynamics_row` (RNEA on the level base; a model with ModelTerms switched off composes
PA10Model's terms: unity or armature-only inertia, Coriolis and gravity as switched), friction
by the model's table (`segment_of`, the search of `FrictionTable.evaluate`). A row's numbers do
not depend on the other rows (tests/pa10_controllers/test_batch.py).

Codes: `FEEDBACK`, `MODEL`, `STATE`, `SOURCE`, `FILTER` below; errors per row: `NO_ERROR`,
`DIVERGED` (the adaptive update is not finite: the estimate is kept, `bad_estimate` holds the
update), `NON_FINITE` (the command u is not finite).
"""
from __future__ import annotations

import math
import weakref
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from pa10_dynamics.compiled import (
    arm_arrays,
    chain_arrays,
    gravity_matrix_rows,
    inverse_dynamics_row,
    jit,
    rnea_work,
    segment_of,
)

from .config import ControllerConfig
from .specs import LawSpec

if TYPE_CHECKING:
    from pa10_dynamics import PA10Model

FEEDBACK = {"pd": 0, "pid": 1, "sat_sliding": 2, "sliding": 3, "linearised_pd": 4, "velocity": 5}
MODEL = {"none": 0, "gravity": 1, "gravity_friction": 2, "full": 3, "no_cc": 3}   # 3: with inertia
STATE = {"measured": 0, "reference": 1, "sliding": 2}
SOURCE = {"constant": 0, "accelerometer": 1, "roll_pitch": 2, "adaptive": 3}
FILTER = {"none": 0, "mean": 1, "median": 2, "mean_median": 3}
NO_ERROR, DIVERGED, NON_FINITE = 0, 1, 2

_PD, _PID, _SAT_SLIDING, _SLIDING, _LINEARISED, _VELOCITY = range(6)


class LawRow(NamedTuple):
    """One law's parameters as `law_rows` reads them, each with a leading row axis of 1 (a batch
    concatenates its runs' rows): codes (1, 8) (`group_codes`), source (1,) (`SOURCE`), full (1,)
    (the C+C terms), gains (8, 1, 6) joint scale, limits (5, 1, 6) (torque N m, velocity rad/s,
    anti-windup speed rad/s, push-back lower and upper rad), period (1,) s, gain_joint (1, 3)
    Gamma / k and gravity_start (1, 3) m/s^2 of the adaptive estimate."""

    codes: np.ndarray
    source: np.ndarray
    full: np.ndarray
    gains: np.ndarray
    limits: np.ndarray
    period: np.ndarray
    gain_joint: np.ndarray
    gravity_start: np.ndarray

    @classmethod
    def of(cls, law: LawSpec, model: PA10Model, config: ControllerConfig, gains: Any, torque_limit_nm: np.ndarray,
           velocity_limit_radps: np.ndarray, gravity_start_mps2: np.ndarray, gain_joint: np.ndarray) -> LawRow:
        """The row of a law built with `config` (`gains`: its joint-scale `laws._Gains`)."""
        rated_velocity = np.asarray(model.params.rated_velocity, dtype=float)
        # the C+C terms: the inertia laws' "full" against "no_cc"; Slotine-Li's velocity term also
        # needs the model's Coriolis term (its Christoffel form ignores ModelTerms otherwise)
        full = law.model == "full"
        if law.feedback != "linearised_pd" and law.model_state != "reference":
            full = full and bool(model.terms.coriolis)
        codes = group_codes(law, config.velocity_filter, int(config.velocity_filter_length), bool(config.anti_windup),
                            bool(config.pushback), bool(config.skip_adaptation_when_saturated))
        return cls(codes[None].copy(), np.array([SOURCE[law.gravity]], dtype=np.int64), np.array([full]),
                   np.ascontiguousarray(np.array(gains)[:, None, :], dtype=float),
                   np.ascontiguousarray(np.stack([torque_limit_nm, velocity_limit_radps,
                                                  rated_velocity * config.antiwindup_velocity_zone,
                                                  config.pushback_lower_rad, config.pushback_upper_rad])[:, None, :],
                                        dtype=float),
                   np.array([float(config.control_period_s)]), np.array(gain_joint, dtype=float).reshape(1, 3),
                   np.array(gravity_start_mps2, dtype=float).reshape(1, 3))


class KernelModel(NamedTuple):
    """The law model's arrays for `law_rows`: the G(q) chain (`chain_arrays`), the arm for RNEA
    (`arm_arrays`), gravity g m/s^2, the friction table's padded curves (v, f, slope) and its
    last segment, and the ModelTerms flags as an int array: (full, gravity, friction,
    link_inertia, unity_inertia, coriolis)."""

    chain: tuple[np.ndarray, ...]
    arm: tuple[np.ndarray, ...]
    gravity: float
    friction: tuple[np.ndarray, np.ndarray, np.ndarray]
    friction_last: int
    terms: np.ndarray

    @classmethod
    def of(cls, model: PA10Model) -> KernelModel:
        t = model.terms
        v, f, slope = model.friction_table.segment_arrays
        flags = np.array([t.is_full, t.gravity, t.friction, t.link_inertia, t.unity_inertia, t.coriolis],
                         dtype=np.int64)
        return cls(chain_arrays(model.pin_model), arm_arrays(model.pin_model, model.params.gravity),
                   float(model.params.gravity), (v, f, slope), v.shape[1] - 1, flags)


_MODELS: weakref.WeakKeyDictionary[Any, tuple[Any, ...]] = weakref.WeakKeyDictionary()


def kernel_model(model: PA10Model) -> tuple[Any, ...]:
    """`KernelModel.of(model)` as the plain tuple `law_rows` takes (numba types a plain tuple
    faster than a NamedTuple: 8 against 12 us a call), built once per model."""
    arrays = _MODELS.get(model)
    if arrays is None:
        arrays = _MODELS[model] = tuple(KernelModel.of(model))
    return arrays


def group_codes(law: LawSpec, filter_kind: str, filter_length: int, anti_windup: bool, pushback: bool,
                skip_when_saturated: bool) -> np.ndarray:
    """The structural codes of a group (its key): feedback, model, model state, filter kind and
    length, anti-windup, push-back, skip-when-saturated, as `law_rows` reads them."""
    filtering = filter_kind != "none" and filter_length > 1
    return np.array([FEEDBACK[law.feedback], MODEL[law.model], STATE[law.model_state],
                     FILTER[filter_kind] if filtering else 0, filter_length if filtering else 1,
                     int(anti_windup), int(pushback), int(skip_when_saturated)], dtype=np.int64)


@jit
def _clip(x: float, low: float, high: float) -> float:
    """x clipped to [low, high], a NaN kept (numpy's minimum(maximum(x, low), high))."""
    if x < low:
        return low
    if x > high:
        return high
    return x


@jit
def _inverse_dynamics(q: np.ndarray, v: np.ndarray, a: np.ndarray, model: Any, level_z: float,
                      G: np.ndarray, work: Any, scratch: np.ndarray, out: np.ndarray) -> None:
    """out (6,) = PA10Model.inverse_dynamics(q, v, a) on the level base (eq. 3.9, friction
    excluded), ModelTerms as the model's: every term on, one RNEA with gravity; otherwise the
    inertial term (unity: a; no link inertia: Q_M a; else RNEA(q, 0, a) without gravity) plus
    C(q, v) v and G(q) g_level as switched. G: G(q) (6, 3), used for the gravity term; scratch:
    a (2, 6) work array (a zero vector, the bias)."""
    chain, arm, gravity, friction, last, terms = model
    if terms[0]:
        inverse_dynamics_row(q, v, a, arm, 0, level_z, work, out)
        return
    armature = arm[5]
    zero, bias = scratch[0], scratch[1]
    for j in range(6):
        zero[j] = 0.0
        bias[j] = 0.0
    if terms[4]:
        for j in range(6):
            out[j] = a[j]
    elif not terms[3]:
        for j in range(6):
            out[j] = armature[0, j] * a[j]
    else:
        inverse_dynamics_row(q, zero, a, arm, 0, 0.0, work, out)
    if terms[5]:
        inverse_dynamics_row(q, v, zero, arm, 0, 0.0, work, bias)
    if terms[1]:
        for j in range(6):
            bias[j] = bias[j] + (G[j, 0] * 0.0 + G[j, 1] * 0.0 + G[j, 2] * -gravity)
    for j in range(6):
        out[j] = out[j] + bias[j]


@jit
def law_rows(running: np.ndarray, t: np.ndarray, q: np.ndarray, qd: np.ndarray, force: np.ndarray,
             roll_pitch: np.ndarray, q_d: np.ndarray, qd_d: np.ndarray, qdd_d: np.ndarray, codes: np.ndarray,
             source: np.ndarray, full: np.ndarray, gains: np.ndarray, limits: np.ndarray, period: np.ndarray,
             gain_joint: np.ndarray, model: Any, has_prev: np.ndarray, t_prev: np.ndarray, integral: np.ndarray,
             estimate: np.ndarray, last_gravity: np.ndarray, buffer: np.ndarray, count: np.ndarray,
             command: np.ndarray, gravity_out: np.ndarray, good: np.ndarray, error: np.ndarray,
             bad_estimate: np.ndarray, saturated_out: np.ndarray, updated: np.ndarray) -> None:
    """One cycle of a group's law on its rows (module docstring), in place.

    Inputs (n rows): running (n,) bool (the other rows are skipped: their state is unchanged,
    their outputs undefined), t (n,) s, q, qd (n, 6), force (n, 3) specific force, roll_pitch (n,
    2) rad, the reference q_d, qd_d, qdd_d (n, 6). Parameters: codes (n, 8) (`group_codes` of each row's group), source (n,)
    (`SOURCE`), full (n,) bool: the C+C terms (the inertia laws; Slotine-Li: and the model's
    Coriolis term), gains (8, n, 6): Kp, Ki, Kd, Lambda, phi, K_sl, Kp_lin, Kd_lin (joint scale),
    limits (5, n, 6): torque limit N m, velocity limit rad/s, anti-windup speed rad/s, push-back
    lower and upper rad, period (n,) s, gain_joint (n, 3) Gamma/k, model (`KernelModel`). State
    (updated for the rows that answer): has_prev, t_prev (n,), integral (n, 6), estimate,
    last_gravity (n, 3), buffer (n, L, 6) (L: the longest filter), count (n,). Outputs: command (n, 6) (torque N m, or
    velocity rad/s for PA10_vel), gravity_out (n, 3), good (n,) the row answered, error (n,),
    bad_estimate (n, 3), saturated_out (n, 6) the joints clipped (torque, push-back; PA10_vel:
    velocity), updated (n,) the adaptive estimate was updated (or, with error DIVERGED, tried)."""
    chain, arm, g, friction, last, terms = model
    placed, levers, masses, tail = chain
    fv, ff, fs = friction
    has_gravity = terms[1] != 0
    kp, ki, kd, lam, phi, k_sl, kp_lin, kd_lin = (gains[0], gains[1], gains[2], gains[3], gains[4], gains[5],
                                                   gains[6], gains[7])
    torque_limit, velocity_limit, windup_speed, lower, upper = limits[0], limits[1], limits[2], limits[3], limits[4]
    work = rnea_work()
    G = np.empty((1, 6, 3))
    vm_model, e, ed, c, u, term, w, plus, minus, h_plus, h_minus, zero, acc = (
        np.empty(6), np.empty(6), np.empty(6), np.empty(6), np.empty(6), np.empty(6), np.empty(6), np.empty(6),
        np.empty(6), np.empty(6), np.empty(6), np.zeros(6), np.empty(6))
    scratch = np.empty((2, 6))
    saturated = np.zeros(6, dtype=np.bool_)
    gv, err, new_estimate = np.empty(3), np.empty(6), np.empty(3)
    ordered = np.empty(buffer.shape[1])
    for n in range(running.size):
        if not running[n]:
            continue
        error[n] = NO_ERROR
        updated[n] = False
        feedback, kind, state, filter_kind, length = codes[n, 0], codes[n, 1], codes[n, 2], codes[n, 3], codes[n, 4]
        anti_windup, pushback, skip = codes[n, 5] != 0, codes[n, 6] != 0, codes[n, 7] != 0
        friction_on = terms[2] != 0 and kind >= 2
        dt = t[n] - t_prev[n] if has_prev[n] else period[n]
        # 1. the model velocity
        if filter_kind != 0:
            if count[n] == 0:
                for s in range(length):
                    for j in range(6):
                        buffer[n, s, j] = qd[n, j]
            else:
                slot = count[n] % length
                for j in range(6):
                    buffer[n, slot, j] = qd[n, j]
            count[n] += 1
            for j in range(6):
                total = 0.0
                for s in range(length):
                    total += buffer[n, s, j]
                mean = total / length
                if filter_kind == 1:
                    vm_model[j] = mean
                    continue
                for s in range(length):
                    ordered[s] = buffer[n, s, j]
                ordered[:length].sort()
                half = length // 2
                median = ordered[half] if length % 2 else 0.5 * (ordered[half - 1] + ordered[half])
                vm_model[j] = median if filter_kind == 2 else 0.5 * (mean + median)
        else:
            for j in range(6):
                vm_model[j] = qd[n, j]
        # 2. the gravity vector
        if source[n] == 0:
            gv[0], gv[1], gv[2] = 0.0, 0.0, -g
        elif source[n] == 1:
            gv[0], gv[1], gv[2] = -force[n, 0], -force[n, 1], -force[n, 2]
        elif source[n] == 2:
            roll, pitch = roll_pitch[n, 0], roll_pitch[n, 1]
            cos_p = math.cos(pitch)
            gv[0], gv[1], gv[2] = g * math.sin(pitch), g * (-math.sin(roll) * cos_p), g * (-math.cos(roll) * cos_p)
        else:
            gv[0], gv[1], gv[2] = estimate[n, 0], estimate[n, 1], estimate[n, 2]
        for i in range(3):
            gravity_out[n, i] = gv[i]
        if feedback == _VELOCITY:
            for j in range(6):
                limit = velocity_limit[n, j]
                command[n, j] = _clip(qd_d[n, j], -limit, limit)
                saturated_out[n, j] = command[n, j] != qd_d[n, j]
            good[n] = True
            has_prev[n], t_prev[n] = True, t[n]
            for i in range(3):
                last_gravity[n, i] = gv[i]
            continue
        # 3. the error feedback
        for j in range(6):
            e[j] = q[n, j] - q_d[n, j]
            ed[j] = qd[n, j] - qd_d[n, j]
            if feedback == _PD:
                c[j] = -kp[n, j] * e[j] + -kd[n, j] * ed[j]
            elif feedback == _PID:
                c[j] = -kp[n, j] * e[j] + -kd[n, j] * ed[j] + -ki[n, j] * integral[n, j]
            elif feedback == _SAT_SLIDING:
                ratio = (ed[j] + lam[n, j] * e[j]) / phi[n, j]
                c[j] = -k_sl[n, j] * _clip(ratio, -1.0, 1.0)
            elif feedback == _SLIDING:
                c[j] = -kd[n, j] * (ed[j] + lam[n, j] * e[j])
            else:
                c[j] = qdd_d[n, j] - kd_lin[n, j] * ed[j] - kp_lin[n, j] * e[j]
        # 4. the model feedforward
        if kind == 0:
            for j in range(6):
                u[j] = c[j]
        else:
            qm = q_d[n] if state == 1 else q[n]
            vm = qd_d[n] if state == 1 else vm_model
            gravity_matrix_rows(qm.reshape((1, 6)), placed, levers, masses, tail, G)
            Gm = G[0]
            for j in range(6):
                u[j] = (Gm[j, 0] * gv[0] + Gm[j, 1] * gv[1] + Gm[j, 2] * gv[2]) if has_gravity else 0.0
            if friction_on:
                for j in range(6):
                    k = segment_of(fv[j], last, vm[j])
                    u[j] = u[j] + (ff[j, k] + fs[j, k] * (vm[j] - fv[j, k]))
            if kind == 3:
                if feedback == _LINEARISED or state == 1:
                    for j in range(6):
                        w[j] = vm[j] if full[n] else 0.0
                    _inverse_dynamics(qm, w, c if feedback == _LINEARISED else qdd_d[n], model, g, Gm, work, scratch,
                                      term)
                else:   # Slotine-Li: the reference velocity qd_r = qd_d - Lambda e
                    for j in range(6):
                        acc[j] = qdd_d[n, j] - lam[n, j] * ed[j]
                    _inverse_dynamics(qm, zero, acc, model, g, Gm, work, scratch, term)
                    if full[n]:
                        # C(q, v) w by the polarisation (h(v + w) - h(v - w)) / 4, h(x) = C(q, x) x
                        for j in range(6):
                            w[j] = qd_d[n, j] - lam[n, j] * e[j]
                            plus[j] = vm[j] + w[j]
                            minus[j] = vm[j] - w[j]
                        inverse_dynamics_row(qm, plus, zero, arm, 0, 0.0, work, h_plus)
                        inverse_dynamics_row(qm, minus, zero, arm, 0, 0.0, work, h_minus)
                        for j in range(6):
                            term[j] = term[j] + (h_plus[j] - h_minus[j]) * 0.25
                if has_gravity:
                    for j in range(6):
                        term[j] = term[j] - (Gm[j, 0] * 0.0 + Gm[j, 1] * 0.0 + Gm[j, 2] * -g)
                for j in range(6):
                    u[j] = u[j] + term[j]
            if feedback != _LINEARISED:
                for j in range(6):
                    u[j] = u[j] + c[j]
        # 5. saturation
        clipped = False
        for j in range(6):
            limit = torque_limit[n, j]
            value = _clip(u[j], -limit, limit)
            saturated[j] = value != u[j]
            clipped = clipped or saturated[j]
            u[j] = value
        answered = True
        # 6. the adaptive gravity estimate
        if source[n] == 3 and kind != 0:
            left = False
            for j in range(6):
                if feedback == _PD:
                    err[j] = ed[j] + (kp[n, j] / kd[n, j]) * e[j]
                elif feedback == _SAT_SLIDING:
                    err[j] = _clip((ed[j] + lam[n, j] * e[j]) / phi[n, j], -1.0, 1.0)
                    left = left or abs(err[j]) >= 1.0
                else:
                    err[j] = ed[j] + lam[n, j] * e[j]
            update = not (skip and (clipped or left))
            updated[n] = update
            for i in range(3):
                correlation = 0.0
                for j in range(6):
                    correlation += Gm[j, i] * err[j]
                new_estimate[i] = estimate[n, i] - (gain_joint[n, i] * dt) * correlation
            if update and not math.isfinite(new_estimate[0] + new_estimate[1] + new_estimate[2]):
                error[n] = DIVERGED
                for i in range(3):
                    bad_estimate[n, i] = new_estimate[i]
                answered = False
                update = False
            if update:
                for i in range(3):
                    estimate[n, i] = new_estimate[i]
        # 7. joint-limit push-back
        if pushback:
            for j in range(6):
                if q[n, j] >= upper[n, j]:
                    u[j] = -torque_limit[n, j]
                    saturated[j] = True
                elif q[n, j] <= lower[n, j]:
                    u[j] = torque_limit[n, j]
                    saturated[j] = True
        for j in range(6):
            command[n, j] = u[j]
            saturated_out[n, j] = saturated[j]
        if answered and not math.isfinite(u[0] + u[1] + u[2] + u[3] + u[4] + u[5]):
            error[n] = NON_FINITE
            answered = False
        good[n] = answered
        if not answered:
            continue
        # 8. the PID integrator
        if feedback == _PID:
            for j in range(6):
                hold = anti_windup and (saturated[j] or abs(qd[n, j]) > windup_speed[n, j])
                if not hold:
                    integral[n, j] = integral[n, j] + e[j] * dt
        has_prev[n], t_prev[n] = True, t[n]
        for i in range(3):
            last_gravity[n, i] = gv[i]


def compile_ahead() -> None:
    """Compile `law_rows` now (or load it from numba's cache) for the argument types the batch
    passes: `make` calls it with the plant's kernels, so no test or campaign compiles it."""
    from pa10_dynamics import PA10Model
    model = kernel_model(PA10Model())
    n = 1
    z6, z3 = np.zeros((n, 6)), np.zeros((n, 3))
    law_rows(np.ones(n, dtype=np.bool_), np.zeros(n), z6, z6, z3, np.zeros((n, 2)), z6, z6, z6,
             np.array([[0, 3, 0, 1, 2, 1, 1, 1]], dtype=np.int64), np.zeros(n, dtype=np.int64), np.ones(n, dtype=np.bool_),
             np.ones((8, n, 6)), np.ones((5, n, 6)), np.ones(n), z3.copy(), model, np.zeros(n, dtype=np.bool_),
             np.zeros(n), z6.copy(), z3.copy(), z3.copy(), np.zeros((n, 2, 6)), np.zeros(n, dtype=np.int64),
             np.empty((n, 6)), np.empty((n, 3)), np.zeros(n, dtype=np.bool_), np.zeros(n, dtype=np.int64),
             np.empty((n, 3)), np.zeros((n, 6), dtype=np.bool_), np.zeros(n, dtype=np.bool_))
