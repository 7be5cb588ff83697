"""The terms a control law is composed of, each a small pure function with its thesis equation.

Every factory here is called ONCE, when a law is built (`laws.Controller`): it binds the gains and
returns the per-cycle function, so a cycle calls a chain of plain functions and compares no
strings. Conventions of every term:

- joint order S1..W2; positions rad, velocities rad/s, accelerations rad/s^2, torques joint-side
  N m (the motor-scale gains of Tables 5.1 and 5.2 are multiplied by the gear ratio before they
  are bound here);
- e = q - q_d, e' = qd - qd_d (eq. 5.13): measured minus desired, so the feedback has a minus sign;
- gravity vectors g are (3,) m/s^2 in the arm base frame (axes of the platform frame, eq. 7.33),
  G(q) the (6, 3) gravity matrix of eq. 8.1 (joint N m per m/s^2), so the gravity torque is G g.

Shapes: one run's state (6,); the feedback terms, the adaptation errors, `clip_torque` and the
`velocity_limiter` command are elementwise. The model terms call a `RigidBodyModel`
(pa10_dynamics.PA10Model). The batched laws (`batch.BatchControlLoop`) run the same terms written
per row and compiled (`batch_kernel.law_rows`), bound to these by the contract test
(tests/pa10_controllers/test_batch.py, 1e-12). The saturation, push-back and anti-windup decisions
are taken on Python floats of the (6,) state (a numpy call costs 0.6-1 us on 6 elements, the
budget of a model-free law is 20 us); when one of them acts, it calls the array form
(`clip_torque`, `push_back_torque`, `anti_windup_step`).
"""
from __future__ import annotations

import math
import operator
from collections.abc import Callable
from typing import Any, Protocol

import numpy as np
import numpy.typing as npt

Vec = npt.NDArray[np.float64]
Flags = npt.NDArray[np.bool_]

# The saturation flags of a cycle that clipped no joint: one shared read-only array (a result's
# flags are only read; an in-place change raises).
NOT_SATURATED: Flags = np.zeros(6, dtype=bool)
NOT_SATURATED.setflags(write=False)

FeedbackTerm = Callable[[Vec, Vec, Vec, Vec], Vec]
"""(e, e', qdd_d, int e dt) -> feedback command: joint N m, or rad/s^2 for `linearised_pd`."""
AdaptationError = Callable[[Vec, Vec], tuple[Vec, bool]]
"""(e, e') -> (adaptation error (6,), the sliding variable left its boundary layer)."""
InertiaTerm = Callable[[Vec, Vec, Vec, Vec, Vec, Vec, Vec, Vec], Vec]
"""(G, q_m, v_m, qd_d, qdd_d, e, e', c) -> Q(q_m) a + C(q_m, v_m) v_r, joint N m."""
Saturation = Callable[[Vec], tuple[Vec, Flags, bool]]
"""u -> (u clipped at the torque limits, per-joint flags, any joint clipped)."""
PushBack = Callable[[Vec, Vec, Flags], "tuple[Vec, Flags] | None"]
"""(q, u, flags) -> (u, flags) with the limit torques, or None when every joint is in range."""
Integrator = Callable[[Vec, Vec, Vec, float, Flags, bool], Vec]
"""(int e dt, e, qd, dt, flags, any clipped) -> the next int e dt [rad s]."""


class RigidBodyModel(Protocol):
    """What the model terms call: PA10Model on a state (6,).

    gravity_matrix(q) -> G(q) of eq. 8.1; friction(qd) -> F(qd) of eq. 3.19; inverse_dynamics(q,
    qd, qdd) -> eq. 3.9 (level base, friction excluded)."""

    def gravity_matrix(self, q: Any) -> Any: ...

    def friction(self, qd: Any) -> Any: ...

    def inverse_dynamics(self, q: Any, qd: Any, qdd: Any) -> Any: ...


def _matvec(model: RigidBodyModel) -> Callable[[Vec, Vec], Vec]:
    """G g: (6, 3) @ (3,)."""
    return operator.matmul


def _coriolis_times(model: RigidBodyModel) -> Callable[[Vec, Vec, Vec], Vec]:
    """C(q, v) w with C the Christoffel form of PA10Model.coriolis_matrix."""
    coriolis_matrix = model.coriolis_matrix  # type: ignore[attr-defined]

    def coriolis_times(q: Vec, v: Vec, w: Vec) -> Vec:
        result: Vec = coriolis_matrix(q, v) @ w
        return result
    return coriolis_times


class Feedforward(Protocol):
    """The model feedforward of a law: (q, qd_model, q_d, qd_d, qdd_d, e, e', c, g) -> (u, G).

    u [N m] is the command before saturation (the feedback c included, except for the
    linearised law whose c is an acceleration inside Q(q) c); G the (6, 3) gravity matrix at the
    model state (the adaptive update uses it)."""

    def __call__(self, q: Vec, qd_model: Vec, q_d: Vec, qd_d: Vec, qdd_d: Vec, e: Vec, ed: Vec,
                 c: Vec, g: Vec) -> tuple[Vec, Vec]: ...


# -- error feedback (chapter 5) --------------------------------------------------------------------
def pd(kp: Vec, kd: Vec) -> FeedbackTerm:
    """Eq. 5.3 (and the feedback of 5.9, 5.10, 5.17, 8.13): c = -Kp e - Kd e'  [N m].

    kp [N m/rad], kd [N m s/rad] (6,) joint scale."""
    neg_kp, neg_kd = -kp, -kd

    def pd_term(e: Vec, ed: Vec, qdd_d: Vec, integral: Vec) -> Vec:
        return neg_kp * e + neg_kd * ed
    return pd_term


def pid(kp: Vec, ki: Vec, kd: Vec) -> FeedbackTerm:
    """Eq. 5.5: c = -Kp e - Kd e' - Ki int(e) dt  [N m] (the integral with the anti-windup of eq.
    5.6, see `anti_windup_integrator`). kp [N m/rad], ki [N m/(rad s)], kd [N m s/rad] joint scale."""
    neg_kp, neg_kd, neg_ki = -kp, -kd, -ki

    def pid_term(e: Vec, ed: Vec, qdd_d: Vec, integral: Vec) -> Vec:
        return neg_kp * e + neg_kd * ed + neg_ki * integral
    return pid_term


def sat_sliding(lam: Vec, phi: Vec, k: Vec) -> FeedbackTerm:
    """Eqs. 5.7, 5.8 (and 8.15): c = -K sat(s / phi), s = e' + Lambda e  [N m].

    lam Lambda [1/s], phi the boundary layer [rad/s], k [N m] joint scale; sat clips at +-1."""
    neg_k = -k

    def sat_sliding_term(e: Vec, ed: Vec, qdd_d: Vec, integral: Vec) -> Vec:
        ratio = (ed + lam * e) / phi
        return neg_k * np.minimum(np.maximum(ratio, -1.0), 1.0)
    return sat_sliding_term


def sliding(lam: Vec, kd: Vec) -> FeedbackTerm:
    """Eq. 5.20 (the feedback of 5.21, 8.14): c = -Kd s, s = e' + Lambda e  [N m].

    lam Lambda [1/s], kd [N m s/rad] joint scale."""
    neg_kd = -kd

    def sliding_term(e: Vec, ed: Vec, qdd_d: Vec, integral: Vec) -> Vec:
        return neg_kd * (ed + lam * e)
    return sliding_term


def linearised_pd(kp: Vec, kd: Vec) -> FeedbackTerm:
    """Eq. 5.12 (Table 5.4): v = qdd_d - Kd e' - Kp e  [rad/s^2], the outer loop of the feedback
    linearisation; it enters the torque as Q(q) v (eq. 5.11, `linearisation_inertia`).

    kp [1/s^2], kd [1/s] (acceleration units, not scaled by the gear)."""
    def linearised_pd_term(e: Vec, ed: Vec, qdd_d: Vec, integral: Vec) -> Vec:
        return qdd_d - kd * ed - kp * e
    return linearised_pd_term


# -- adaptation errors of the adaptive gravity (chapter 8, Appendix D) ------------------------------
def pd_adaptation(ka: Vec) -> AdaptationError:
    """Eqs. 8.9, 8.13: the adaptation error of a PD law, e' + K_A e with K_A = Kp / Kd [1/s]
    (the eps of eq. 8.9) [rad/s]."""
    def pd_adaptation_error(e: Vec, ed: Vec) -> tuple[Vec, bool]:
        return ed + ka * e, False
    return pd_adaptation_error


def sat_sliding_adaptation(lam: Vec, phi: Vec) -> AdaptationError:
    """Eq. 8.15: the adaptation error of saturated sliding, sat(s / phi), s = e' + Lambda e
    (dimensionless); the flag says |s / phi| >= 1 for a joint (the boundary layer was left: the
    law saturated, section 8.2.4)."""
    def sat_sliding_adaptation_error(e: Vec, ed: Vec) -> tuple[Vec, bool]:
        ratio = (ed + lam * e) / phi
        left = max(map(abs, ratio.ravel().tolist())) >= 1.0
        return np.minimum(np.maximum(ratio, -1.0), 1.0), left
    return sat_sliding_adaptation_error


def sliding_adaptation(lam: Vec) -> AdaptationError:
    """Eqs. 8.11, 8.14: the adaptation error of Slotine-Li sliding, s = e' + Lambda e [rad/s]."""
    def sliding_adaptation_error(e: Vec, ed: Vec) -> tuple[Vec, bool]:
        return ed + lam * e, False
    return sliding_adaptation_error


# -- model feedforward (eqs. 5.9, 5.10, 5.14, 5.17, 5.21) -------------------------------------------
def linearisation_inertia(model: RigidBodyModel, full: bool, g_level: Vec | None) -> InertiaTerm:
    """Eqs. 5.11, 5.14: Q(q) v + C(q, qd_m) qd_m [N m] with v = c the outer loop's acceleration
    (`linearised_pd`); `full` False drops C (no C+C).
    Q a + C v is inverse_dynamics(q, v, a) minus its level-base gravity torque G(q) g_level (eq.
    3.9); g_level None: the model has no gravity."""
    zero6 = np.zeros(6)
    matvec, inverse_dynamics = _matvec(model), model.inverse_dynamics

    def linearisation_inertia_term(G: Vec, qm: Vec, vm: Vec, qd_d: Vec, qdd_d: Vec, e: Vec, ed: Vec,
                                   c: Vec) -> Vec:
        velocity = vm if full else zero6
        term: Vec = inverse_dynamics(qm, velocity, c)
        return term if g_level is None else term - matvec(G, g_level)
    return linearisation_inertia_term


def wen_bayard_inertia(model: RigidBodyModel, full: bool, g_level: Vec | None) -> InertiaTerm:
    """Eq. 5.17: Q(q_d) qdd_d + C(q_d, qd_d) qd_d [N m], the model along the reference (q_m = q_d,
    v_m = qd_d); `full` False drops C. Inverse dynamics minus G g_level as `linearisation_inertia`."""
    zero6 = np.zeros(6)
    matvec, inverse_dynamics = _matvec(model), model.inverse_dynamics

    def wen_bayard_inertia_term(G: Vec, qm: Vec, vm: Vec, qd_d: Vec, qdd_d: Vec, e: Vec, ed: Vec,
                                c: Vec) -> Vec:
        velocity = vm if full else zero6
        term: Vec = inverse_dynamics(qm, velocity, qdd_d)
        return term if g_level is None else term - matvec(G, g_level)
    return wen_bayard_inertia_term


def slotine_li_inertia(model: RigidBodyModel, coriolis: bool, lam: Vec, g_level: Vec | None) -> InertiaTerm:
    """Eqs. 5.19-5.21: Q(q) qdd_r + C(q, qd_m) qd_r [N m] with the reference velocity
    qd_r = qd_d - Lambda e and qdd_r = qdd_d - Lambda e'; `coriolis` False drops C (no C+C, or a
    model without Coriolis terms). Q(q) qdd_r is
    inverse_dynamics(q, 0, qdd_r) - G(q) g_level."""
    zero6 = np.zeros(6)
    matvec, inverse_dynamics = _matvec(model), model.inverse_dynamics
    coriolis_times = _coriolis_times(model) if coriolis else None

    def slotine_li_inertia_term(G: Vec, qm: Vec, vm: Vec, qd_d: Vec, qdd_d: Vec, e: Vec, ed: Vec,
                                c: Vec) -> Vec:
        term: Vec = inverse_dynamics(qm, zero6, qdd_d - lam * ed)
        if coriolis_times is not None:
            term = term + coriolis_times(qm, vm, qd_d - lam * e)
        return term if g_level is None else term - matvec(G, g_level)
    return slotine_li_inertia_term


def model_feedforward(model: RigidBodyModel, *, reference: bool, gravity: bool, friction: bool,
                      inertia: InertiaTerm | None, add_feedback: bool) -> Feedforward:
    """The model terms of a law summed in the thesis' order, u = G(q_m) g [+ F(v_m)] [+ inertia]
    [+ c] [N m] (eqs. 5.9, 5.10, 5.14, 5.17, 5.21):

    - q_m, v_m: the measurement (q, filtered qd) or, `reference` (Wen-Bayard, eq. 5.17), the
      desired (q_d, qd_d);
    - G(q_m) g: the gravity torque for the gravity vector g in use (eqs. 8.1-8.3); `gravity` False
      (a model without gravity): zero;
    - F(v_m): the friction table (eq. 3.19) when `friction`;
    - inertia: Q a + C v_r of the law (`linearisation_inertia`, `wen_bayard_inertia`,
      `slotine_li_inertia`), or None;
    - c: the feedback torque, unless the law is the linearisation (its c is inside Q(q) c).
    """
    zero6 = np.zeros(6)
    gravity_matrix, friction_table, matvec = model.gravity_matrix, model.friction, _matvec(model)

    def feedforward(q: Vec, qd_model: Vec, q_d: Vec, qd_d: Vec, qdd_d: Vec, e: Vec, ed: Vec, c: Vec,
                    g: Vec) -> tuple[Vec, Vec]:
        qm, vm = (q_d, qd_d) if reference else (q, qd_model)
        G: Vec = gravity_matrix(qm)
        u: Vec = matvec(G, g) if gravity else zero6
        if friction:
            u = u + friction_table(vm)
        if inertia is not None:
            u = u + inertia(G, qm, vm, qd_d, qdd_d, e, ed, c)
        if add_feedback:
            u = u + c
        return u, G
    return feedforward


# -- limits (Appendix D) ----------------------------------------------------------------------------
def clip_torque(u: Vec, limit: Vec) -> tuple[Vec, Flags]:
    """Appendix D saturation: u clipped at +-limit [N m] and the flags of the clipped joints
    (array form; (6,) or (N, 6))."""
    clipped = np.minimum(np.maximum(u, -limit), limit)
    return clipped, clipped != u


def torque_saturation(limit: Vec) -> Saturation:
    """Appendix D: every command saturates at the torque limits (rated torques by default) [N m].

    The usual cycle clips nothing: that is decided on Python floats (NaN fails the test and takes
    the numpy path), where u itself is the clipped command and the flags are the shared all-False
    NOT_SATURATED; otherwise `clip_torque`."""
    limit_list, neg_limit_list = limit.tolist(), (-limit).tolist()
    le = operator.le

    def saturate(u: Vec) -> tuple[Vec, Flags, bool]:
        u_list = u.tolist()
        if all(map(le, neg_limit_list, u_list)) and all(map(le, u_list, limit_list)):
            return u, NOT_SATURATED, False
        clipped, saturated = clip_torque(u, limit)
        return clipped, saturated, any(saturated.tolist())
    return saturate


def joint_limit_push_back(lower: Vec, upper: Vec, limit: Vec) -> PushBack:
    """Appendix D angle-limit control: a joint at or beyond its limit (lower, upper [rad]) gets the
    full limit torque [N m] back towards its range, and is flagged as saturated."""
    lower_list, upper_list = lower.tolist(), upper.tolist()
    lt = operator.lt

    def push_back(q: Vec, u: Vec, saturated: Flags) -> tuple[Vec, Flags] | None:
        q_list = q.tolist()
        if all(map(lt, lower_list, q_list)) and all(map(lt, q_list, upper_list)):
            return None
        return push_back_torque(q, u, saturated, lower, upper, limit)
    return push_back


def push_back_torque(q: Vec, u: Vec, saturated: Flags, lower: Vec, upper: Vec,
                     limit: Vec) -> tuple[Vec, Flags]:
    """Appendix D angle-limit control in array form ((6,) or (N, 6), bounds alike): joints at or
    beyond lower / upper [rad] get -+limit [N m] and are flagged; the others keep u."""
    above = q >= upper
    below = q <= lower
    return np.where(above, -limit, np.where(below, limit, u)), saturated | above | below


def anti_windup_integrator(windup_speed: Vec) -> Integrator:
    """Eq. 5.6: int(e) dt [rad s] grows by e dt, except for a joint whose torque is saturated or
    whose speed |qd| exceeds windup_speed (zone x rated velocity) [rad/s]."""
    speed_list = windup_speed.tolist()
    le = operator.le

    def integrate(integral: Vec, e: Vec, qd: Vec, dt: float, saturated: Flags, any_saturated: bool) -> Vec:
        if not any_saturated and all(map(le, map(abs, qd.tolist()), speed_list)):
            return integral + e * dt
        return anti_windup_step(integral, e, qd, dt, saturated, windup_speed)
    return integrate


def anti_windup_step(integral: Vec, e: Vec, qd: Vec, dt: Any, saturated: Flags, windup_speed: Vec) -> Vec:
    """Eq. 5.6 in array form ((6,) or (N, 6); dt [s] a float or (N, 1)): int(e) dt + e dt,
    held on the joints that saturated or move faster than windup_speed [rad/s]."""
    hold = saturated | (np.abs(qd) > windup_speed)
    result: Vec = np.where(hold, integral, integral + e * dt)
    return result


def plain_integrator(integral: Vec, e: Vec, qd: Vec, dt: float, saturated: Flags, any_saturated: bool) -> Vec:
    """Eq. 5.5 without anti-windup: int(e) dt [rad s] grows by e dt on every joint."""
    return integral + e * dt


def velocity_limiter(limit: Vec) -> Callable[[Vec], tuple[Vec, Flags]]:
    """PA10_vel (section 5.2.2 footnote 3, Appendix D): the command is the desired velocity qd_d
    clipped at the servo's velocity limits `limit` [rad/s] (rated velocities x
    velocity_limit_scale, section 5.3); returns (command, flags of the clipped joints)."""
    neg_limit = -limit

    def velocity_command(qd_d: Vec) -> tuple[Vec, Flags]:
        command = np.minimum(np.maximum(qd_d, neg_limit), limit)
        return command, command != qd_d
    return velocity_command


def all_finite(values: list[float]) -> bool:
    """Every element finite (a Python sum is finite iff every element is: NaN and +-Inf propagate;
    several times cheaper than np.isfinite(...).all() on 6 elements)."""
    return math.isfinite(sum(values))
