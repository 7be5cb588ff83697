"""Every control law of the thesis as one composition: error feedback x model feedforward x
gravity source (chapters 5 and 8, Appendix D), bound once when the law is built.

`Controller` is the one shape every law has. Building it picks the terms of its `LawSpec` (see
`terms` for each term's equation, units and frames) and binds their gains; one cycle then runs
the chain, following the C code of Appendix D:
  1. desired state from the trajectory; raw velocity into the velocity filter (model terms only);
  2. gravity vector from the source (constant, eq. 8.2 roll+pitch, eq. 8.3 accelerometer, or
     the adaptive estimate: `gravity`);
  3. error feedback from the raw measurement, e = q - q_d (eq. 5.13): `terms.pd`, `pid`,
     `sat_sliding`, `sliding`, `linearised_pd`;
  4. model feedforward (`terms.model_feedforward`) at the measurement, along the reference
     (Wen-Bayard) or with the Slotine-Li reference velocity;
  5. saturation at the torque limits (`terms.torque_saturation`);
  6. adaptive gravity update unless the cycle saturated (section 8.2.4), with the adaptation
     error of the feedback (`terms.*_adaptation`);
  7. joint-limit push-back (`terms.joint_limit_push_back`);
  8. PID integrator with the anti-windup of eq. 5.6 (`terms.anti_windup_integrator`).
PA10_vel runs steps 1, 2 and the velocity command (`terms.velocity_limiter`) only.
Gains of Tables 5.1 and 5.2 are on the motor scale: they are multiplied by the gear ratio (50).
"""
from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, NamedTuple, Protocol

import numpy as np

from . import _checks, terms
from .config import ControllerConfig
from .errors import ControllerError
from .gravity import AdaptiveGravity, GravitySource, make_gravity_source
from .specs import LawSpec, Need
from .terms import Flags, Vec
from .velocity_filter import VelocityFilter

if TYPE_CHECKING:
    from pa10_dynamics import PA10Model

_FLOAT64 = np.dtype(np.float64)


class Trajectory(Protocol):
    """A reference: sample(t [s]) -> (q_d rad, qd_d rad/s, qdd_d rad/s^2), each (6,)."""

    def sample(self, t: float) -> tuple[Vec, Vec, Vec]: ...


class ControlResult(NamedTuple):
    """One cycle's output. Joint order S1..W2; torques joint side."""

    torque_nm: Vec                        # (6,) command N m (PA10_vel: zero)
    velocity_command_radps: Vec | None    # (6,) rad/s for PA10_vel, else None
    q_desired_rad: Vec
    qd_desired_radps: Vec
    qdd_desired_radps2: Vec
    gravity_base_mps2: Vec                # (3,) gravity vector in use, arm base frame
    saturated: Flags                      # (6,) bool: joint torque (PA10_vel: velocity) clipped
    adaptation_updated: bool              # the adaptive estimate was updated this cycle
    name: str


_new_tuple = tuple.__new__


@dataclasses.dataclass
class ControllerState:
    """What a law carries from cycle to cycle, and what `reset_from` hands over."""

    t_prev_s: float | None
    integral_error_rad_s: Vec               # PID integrator, int(e) dt
    gravity_base_mps2: Vec                  # gravity in use last cycle (adaptive: the estimate)
    filter_samples: Vec | None              # velocity filter buffer (length, 6) rad/s


_DEFAULT_MODEL: PA10Model | None = None


def default_model() -> PA10Model:
    """A shared PA10Model() with the thesis parameters (built on first use)."""
    global _DEFAULT_MODEL
    if _DEFAULT_MODEL is None:
        from pa10_dynamics import PA10Model
        _DEFAULT_MODEL = PA10Model()
    return _DEFAULT_MODEL


SensorCheck = Callable[[Any, Any], tuple[Any, Any]]


def _sensor_check(law: LawSpec) -> SensorCheck | None:
    """The check of the base-sensor input a law needs (None: it needs none)."""
    name = law.name
    if law.needs == "specific_force":
        def check_specific_force(specific_force: Any, roll_pitch: Any) -> tuple[Any, Any]:
            if specific_force is None:
                raise ControllerError(f"{name}: specific_force (accelerometer) is required")
            return _checks.state("specific_force", specific_force, 3), roll_pitch
        return check_specific_force
    if law.needs == "roll_pitch":
        def check_roll_pitch(specific_force: Any, roll_pitch: Any) -> tuple[Any, Any]:
            if roll_pitch is None:
                raise ControllerError(f"{name}: roll_pitch (clinometer) is required")
            return specific_force, _checks.state("roll_pitch", roll_pitch, 2)
        return check_roll_pitch
    return None


class _Gains(NamedTuple):
    """The joint-scale gains of a config (Tables 5.1, 5.2 are motor scale: x gear ratio)."""

    kp: Vec
    ki: Vec
    kd: Vec
    lam: Vec
    phi: Vec
    k_sl: Vec
    kp_lin: Vec
    kd_lin: Vec

    @classmethod
    def of(cls, config: ControllerConfig, gear_ratio: float) -> _Gains:
        k = gear_ratio
        return cls(config.kp_motor * k, config.ki_motor * k, config.kd_motor * k,
                   config.sliding_lambda.copy(), config.sliding_phi.copy(), config.sliding_k_motor * k,
                   config.lin_kp.copy(), config.lin_kd.copy())


def _feedback_term(law: LawSpec, gains: _Gains) -> terms.FeedbackTerm | None:
    """The error feedback of the law (None: PA10_vel has none)."""
    fb = law.feedback
    if fb == "pd":
        return terms.pd(gains.kp, gains.kd)
    if fb == "pid":
        return terms.pid(gains.kp, gains.ki, gains.kd)
    if fb == "sat_sliding":
        return terms.sat_sliding(gains.lam, gains.phi, gains.k_sl)
    if fb == "sliding":
        return terms.sliding(gains.lam, gains.kd)
    if fb == "linearised_pd":
        return terms.linearised_pd(gains.kp_lin, gains.kd_lin)
    return None


def _adaptation_error(law: LawSpec, gains: _Gains) -> terms.AdaptationError | None:
    """The adaptation error of an adaptive law's feedback (None: the law does not adapt)."""
    if law.gravity != "adaptive":
        return None
    if law.feedback == "pd":
        return terms.pd_adaptation(gains.kp / gains.kd)     # K_A = Kp / Kd (eq. 8.13)
    if law.feedback == "sat_sliding":
        return terms.sat_sliding_adaptation(gains.lam, gains.phi)
    return terms.sliding_adaptation(gains.lam)


def _feedforward(law: LawSpec, model: PA10Model, gains: _Gains, g_level: Vec) -> terms.Feedforward | None:
    """The model feedforward of the law (None: a model-free law)."""
    if law.model == "none":
        return None
    has_gravity = bool(model.terms.gravity)
    level = g_level if has_gravity else None
    full = law.model == "full"
    inertia: terms.InertiaTerm | None = None
    if law.model in ("full", "no_cc"):
        if law.feedback == "linearised_pd":
            inertia = terms.linearisation_inertia(model, full, level)
        elif law.model_state == "reference":
            inertia = terms.wen_bayard_inertia(model, full, level)
        else:
            inertia = terms.slotine_li_inertia(model, full and bool(model.terms.coriolis), gains.lam, level)
    return terms.model_feedforward(model, reference=law.model_state == "reference", gravity=has_gravity,
                                   friction=law.model != "gravity", inertia=inertia,
                                   add_feedback=law.feedback != "linearised_pd")


class Controller:
    """One named control law. Build with `make_controller`; step with `compute`."""

    def __init__(self, law: LawSpec, model: PA10Model, trajectory: Trajectory, config: ControllerConfig):
        self.spec = law
        self.name = law.name
        self.model = model
        self.trajectory = trajectory
        self.config = config
        p = model.params
        k = float(p.gear_ratio)
        self.gear_ratio = k
        gains = _Gains.of(config, k)
        rated = np.asarray(p.rated_torque, dtype=float)
        limit = rated if config.torque_limit_nm is None else np.asarray(config.torque_limit_nm, dtype=float)
        if np.any(limit > rated * (1.0 + 1e-9)):  # tolerance: 4.64 * 50 is not exactly 232.0
            raise ControllerError(f"torque_limit_nm {limit.tolist()} exceeds the rated joint torques "
                                  f"{rated.tolist()} of the model")
        # a limit within the tolerance of the rated torque is the rated torque (a parameter file
        # writes 232.0 for 4.64 N m x 50)
        self.torque_limit_nm: Vec = np.where(np.abs(limit - rated) <= rated * 1e-9, rated, limit)
        self.velocity_limit_radps: Vec = np.asarray(p.rated_velocity, dtype=float) * config.velocity_limit_scale
        self._g_level: Vec = np.array([0.0, 0.0, -float(p.gravity)])
        self._period = float(config.control_period_s)
        self._gravity: GravitySource = make_gravity_source(
            law.gravity, float(p.gravity), config.adaptation_start_mps2, config.adaptation_gain_motor, k)
        self._adaptive_gravity = self._gravity if isinstance(self._gravity, AdaptiveGravity) else None
        self._filter = VelocityFilter(config.velocity_filter, config.velocity_filter_length)
        # the law's terms, bound once
        self.needs: tuple[Need, ...] = () if law.needs is None else (law.needs,)
        self._check_sensors = _sensor_check(law)
        self._feedback = _feedback_term(law, gains)
        self._model_terms = _feedforward(law, model, gains, self._g_level)
        self._saturate = terms.torque_saturation(self.torque_limit_nm)
        self._adaptation = _adaptation_error(law, gains)
        self._skip_when_saturated = bool(config.skip_adaptation_when_saturated)
        self._push_back = (terms.joint_limit_push_back(config.pushback_lower_rad, config.pushback_upper_rad,
                                                       self.torque_limit_nm) if config.pushback else None)
        windup_speed = np.asarray(p.rated_velocity, dtype=float) * config.antiwindup_velocity_zone
        self._integrate: terms.Integrator | None = None
        if law.feedback == "pid":
            self._integrate = (terms.anti_windup_integrator(windup_speed) if config.anti_windup
                               else terms.plain_integrator)
        self._velocity_command = terms.velocity_limiter(self.velocity_limit_radps)
        self._velocity_mode = law.command == "velocity"
        self.reset()

    def __repr__(self) -> str:
        return f"Controller({self.name!r}, trajectory={getattr(self.trajectory, 'name', self.trajectory)!r})"

    # -- state ---------------------------------------------------------------------------------
    def reset(self, gravity_start_mps2: Any = None) -> None:
        """Forget everything: integrators zero, filter empty, adaptive estimate at its start
        (or at `gravity_start_mps2`, (3,) m/s^2 base frame), clock unset."""
        self._t_prev: float | None = None
        self._integral: Vec = np.zeros(6)
        self._filter.reset()
        if self._adaptive_gravity is not None:
            start = None if gravity_start_mps2 is None else _checks.vector(
                "gravity_start_mps2", gravity_start_mps2, 3)
            self._adaptive_gravity.reset(start)
        # before its first measurement a sensed source reports the level-base gravity
        self._last_gravity: Vec = (self._g_level.copy() if self.spec.needs
                                   else self._gravity.value(None, None).copy())

    @property
    def t_prev_s(self) -> float | None:
        """The time of the last cycle [s] (None before the first)."""
        return self._t_prev

    @property
    def gravity_estimate_mps2(self) -> Vec:
        """The gravity vector last used (adaptive: the current estimate), base frame m/s^2."""
        if self._adaptive_gravity is not None:
            return self._adaptive_gravity.estimate.copy()
        return self._last_gravity.copy()

    def state(self) -> ControllerState:
        """A copy of the carried state (see ControllerState)."""
        return ControllerState(self._t_prev, self._integral.copy(), self.gravity_estimate_mps2,
                               self._filter.samples)

    def reset_from(self, other: Controller) -> Controller:
        """Take over the state of the law `other` that this one replaces (switch at run time).

        Carried over: the clock (so dt stays the control period), the velocity filter samples,
        the PID integrator (if both laws integrate) and the gravity in use: an adaptive law
        starts its estimate from the gravity vector `other` used last (its estimate, measurement
        or constant). Everything else starts fresh (as `reset`).
        """
        self.reset()
        self._t_prev = other._t_prev
        self._filter.copy_from(other._filter)
        if self.spec.feedback == "pid" and other.spec.feedback == "pid":
            self._integral = other._integral.copy()
        if self._adaptive_gravity is not None and other._t_prev is not None:
            self._adaptive_gravity.reset(other.gravity_estimate_mps2)
        return self

    # -- one cycle -----------------------------------------------------------------------------
    def compute(self, t: float, q: Any, qd: Any, specific_force: Any = None, roll_pitch: Any = None) -> ControlResult:
        """One control cycle at time t [s] (trajectory time, strictly increasing).

        q [rad], qd [rad/s]: measured joint state (6,). specific_force: accelerometer reading
        (3,) m/s^2, platform frame (needed by *_s_acc laws). roll_pitch: clinometer (roll, pitch)
        rad (needed by *_s_rp laws). A non-finite or mis-shaped input raises ControllerError
        before any state changes; the output is always finite.
        """
        if not (type(q) is np.ndarray and q.dtype is _FLOAT64 and q.shape == (6,) and type(qd) is np.ndarray
                and qd.dtype is _FLOAT64 and qd.shape == (6,) and math.isfinite(sum(q.tolist()) + sum(qd.tolist()))):
            # not two finite float (6,) arrays (or finite values summing past the float range):
            # the checks that convert and name the bad argument
            q = _checks.state("q", q, 6)
            qd = _checks.state("qd", qd, 6)
        if self._check_sensors is not None:
            specific_force, roll_pitch = self._check_sensors(specific_force, roll_pitch)
        t = float(t)
        t_prev = self._t_prev
        if not t > (-math.inf if t_prev is None else t_prev) or t == math.inf:
            raise ControllerError(f"t: must be finite and increase, got {t} after {t_prev}")
        dt = self._period if t_prev is None else t - t_prev
        q_d, qd_d, qdd_d = self.trajectory.sample(t)
        qd_model = self._filter.push(qd)
        g = self._gravity.value(specific_force, roll_pitch)
        if self._velocity_mode:
            return self._velocity_cycle(t, q_d, qd_d, qdd_d, g)
        # steps 3-8 of a torque law (module docstring)
        e = q - q_d
        ed = qd - qd_d
        c = self._feedback(e, ed, qdd_d, self._integral)  # type: ignore[misc]  # torque laws have one
        model_terms = self._model_terms
        if model_terms is None:
            u, G = c, None
        else:
            u, G = model_terms(q, qd_model, q_d, qd_d, qdd_d, e, ed, c, g)
        u, saturated, any_saturated = self._saturate(u)
        updated = False
        adaptation = self._adaptation
        if adaptation is not None:
            error, left_boundary = adaptation(e, ed)
            if not (self._skip_when_saturated and (left_boundary or any_saturated)):
                self._adaptive_gravity.update(G, error, dt)  # type: ignore[union-attr, arg-type]
                updated = True
        if self._push_back is not None:
            pushed = self._push_back(q, u, saturated)
            if pushed is not None:
                u, saturated = pushed
                any_saturated = any(saturated.tolist())
        # a command that passed the saturation's float test unclipped and was not pushed back is
        # finite (NaN and Inf fail that test); otherwise check: a NaN is only reachable through a
        # diverged estimate or model, and is never handed out
        if saturated is not terms.NOT_SATURATED and not math.isfinite(sum(u.tolist())):
            raise ControllerError(f"{self.name}: non-finite command {u.tolist()} (gravity {g.tolist()})")
        if self._integrate is not None:
            self._integral = self._integrate(self._integral, e, qd, dt, saturated, any_saturated)
        self._t_prev = t
        self._last_gravity = g
        # ControlResult(...) without the generated __new__'s argument handling (as its _make does)
        return _new_tuple(ControlResult, (u, None, q_d, qd_d, qdd_d, g.copy(), saturated, updated,
                                          self.name))

    def _velocity_cycle(self, t: float, q_d: Vec, qd_d: Vec, qdd_d: Vec, g: Vec) -> ControlResult:
        """PA10_vel (section 5.2.2 footnote 3, Appendix D): the command is the desired velocity,
        clipped at the servo's rated velocities (its "tighter internal limits", section 5.3);
        the torque field is zero as in the C code (pT = 0). The servo unit's own velocity loop
        that tracks it belongs to the plant (pa10_sim ArmPlant velocity mode)."""
        v_cmd, clipped = self._velocity_command(qd_d)
        self._t_prev = t
        self._last_gravity = g
        return ControlResult(np.zeros(6), v_cmd, q_d, qd_d, qdd_d, g.copy(), clipped, False, self.name)
