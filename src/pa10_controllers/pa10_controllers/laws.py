"""Every control law of the thesis as one composition: error feedback x model feedforward x
gravity source (chapters 5 and 8, Appendix D), and the registry of their names.

One cycle of `Controller.compute` follows the C code of Appendix D:
  1. desired state from the trajectory; raw velocity into the velocity filter (model terms only);
  2. gravity vector from the source (constant, eq. 8.2 roll+pitch, eq. 8.3 accelerometer, or
     the adaptive estimate);
  3. error feedback from the raw measurement, e = q - q_d (eq. 5.13):
       pd            -Kp e - Kd e'                               (eqs. 5.3, 5.9, 5.10, 5.17, 8.13)
       pid           -Kp e - Kd e' - Ki int(e)                   (eqs. 5.5, 5.6)
       sat_sliding   -K sat(s / phi), s = e' + Lambda e          (eqs. 5.7, 5.8, 8.15)
       sliding       -Kd s                                       (eqs. 5.18-5.21, 8.14)
       linearised_pd v = qdd_d - Kd e' - Kp e (Table 5.4)        (eq. 5.12; enters as Q(q) v)
  4. model feedforward at the model state, which is the measurement (q, filtered qd), the
     reference (q_d, qd_d, qdd_d: Wen-Bayard, eq. 5.17), or the Slotine-Li reference velocity
     (q, filtered qd; qd_r = qd_d - Lambda e, qdd_r = qdd_d - Lambda e', eqs. 5.19-5.21):
       gravity            G(q_m) g                                (eqs. 5.9, 8.1-8.3)
       gravity_friction   G(q_m) g + F(v_m)                       (eq. 5.10)
       full               Q(q_m) a_m + C(q_m, v_m) v_r + G g + F(v_m)   (eqs. 5.14, 5.17, 5.21)
       no_cc              as full without C                       ("no C+C", section 5.2.2)
  5. saturation at the torque limits (rated torques of pa10_dynamics by default, Appendix D);
  6. adaptive gravity update unless the cycle saturated (section 8.2.4), with the adaptation
     error e' + (Kp/Kd) e (PD), sat(s/phi) (saturated sliding) or s (sliding);
  7. joint-limit push-back: at or beyond a limit the joint gets the full limit torque back;
  8. PID integrator with the anti-windup of eq. 5.6 (per joint: not while the joint's torque is
     saturated or its speed exceeds the rated-velocity zone).
Gains of Tables 5.1 and 5.2 are on the motor scale: they are multiplied by the gear ratio (50).
"""
import dataclasses
import math
import operator
import re
from typing import NamedTuple

import numpy as np

from . import _checks
from .config import ControllerConfig
from .errors import ControllerError
from .gravity import AdaptiveGravity, make_gravity_source
from .trajectories import make_trajectory
from .velocity_filter import VelocityFilter

_FLOAT64 = np.dtype(np.float64)
# The saturation flags of a cycle that clipped no joint: one shared read-only array (a result's
# flags are only read; an in-place change raises).
_NOT_SATURATED = np.zeros(6, dtype=bool)
_NOT_SATURATED.setflags(write=False)
FEEDBACKS = ("pd", "pid", "sat_sliding", "sliding", "linearised_pd", "velocity")
MODELS = ("none", "gravity", "gravity_friction", "full", "no_cc")
MODEL_STATES = ("measured", "reference", "sliding")


@dataclasses.dataclass(frozen=True)
class LawSpec:
    """What a named law is made of (one row of Table 8.1, or a chapter 5 law)."""

    name: str
    feedback: str
    model: str
    model_state: str
    gravity: str
    equations: str

    @property
    def model_based(self):
        return self.model != "none"

    @property
    def command(self):
        """'torque' or 'velocity' (PA10_vel)."""
        return "velocity" if self.feedback == "velocity" else "torque"

    @property
    def needs(self):
        """The base sensor input the law needs: None, 'specific_force' or 'roll_pitch'."""
        return {"accelerometer": "specific_force", "roll_pitch": "roll_pitch"}.get(self.gravity)


_SUFFIX = {"constant": "", "roll_pitch": "_s_rp", "accelerometer": "_s_acc", "adaptive": "_adap"}
_ALL = ("constant", "roll_pitch", "accelerometer", "adaptive")
_SENSED = ("constant", "roll_pitch", "accelerometer")
# family, feedback, model, model state, gravity sources, thesis equations
_FAMILIES = (
    ("PD", "pd", "none", "measured", ("constant",), "5.3"),
    ("PID", "pid", "none", "measured", ("constant",), "5.5, 5.6"),
    ("sat_sl", "sat_sliding", "none", "measured", ("constant",), "5.7, 5.8"),
    ("slid", "sliding", "none", "measured", ("constant",), "5.7, 5.20"),
    ("grv_PD", "pd", "gravity", "measured", ("constant",), "5.9"),
    ("grv_frc_PD", "pd", "gravity_friction", "measured", _ALL, "5.10, 8.2, 8.3, 8.13"),
    ("grv_frc_sat_sl", "sat_sliding", "gravity_friction", "measured", _ALL, "8.15, 8.2, 8.3"),
    ("grv_frc_slid", "sliding", "gravity_friction", "measured", _ALL, "8.14, 8.2, 8.3"),
    ("lin_FULL", "linearised_pd", "full", "measured", _SENSED, "5.12, 5.14, 8.2, 8.3"),
    ("lin_noCC", "linearised_pd", "no_cc", "measured", _SENSED, "5.12, 5.14 without C"),
    ("W-B_FULL", "pd", "full", "reference", _ALL, "5.17, 8.8, 8.9"),
    ("W-B_noCC", "pd", "no_cc", "reference", _ALL, "5.17 without C, 8.8, 8.9"),
    ("S-L_FULL", "sliding", "full", "sliding", _ALL, "5.21, 8.10, 8.11"),
    ("S-L_noCC", "sliding", "no_cc", "sliding", _ALL, "5.21 without C, 8.10, 8.11"),
    ("PA10_vel", "velocity", "none", "measured", ("constant",), "section 5.2.2 footnote 3"),
)
REGISTRY = {
    family + _SUFFIX[source]: LawSpec(family + _SUFFIX[source], fb, model, state, source, eqs)
    for family, fb, model, state, sources, eqs in _FAMILIES for source in sources
}
# Other spellings in the thesis (chapter 5 tables, Table 8.1, Appendix E).
_ALIASES = {
    "PD+gravity": "grv_PD", "PD+grav": "grv_PD", "PD+grav+frict": "grv_frc_PD",
    "Wen-Bayard": "W-B_FULL", "Wen-B": "W-B_FULL", "Wen-B (no C+C)": "W-B_noCC",
    "Wen-Bayard (no C+C)": "W-B_noCC", "Slotine-Li": "S-L_FULL", "S-Li": "S-L_FULL",
    "S-Li (no C+C)": "S-L_noCC", "Slotine-Li (no C+C)": "S-L_noCC",
    "linearisation": "lin_FULL", "lin": "lin_FULL", "lin (no C+C)": "lin_noCC",
    "linearisation (no C+C)": "lin_noCC", "PA10 velocity": "PA10_vel",
    "saturated sliding": "sat_sl", "sliding": "slid",
}
for _name in list(REGISTRY):  # Table 8.1 writes grv_frc_PD_rp / grv_frc_PD_acc (no "_s")
    if _name.endswith("_s_rp") or _name.endswith("_s_acc"):
        _ALIASES.setdefault(_name.replace("_s_rp", "_rp").replace("_s_acc", "_acc"), _name)


def _key(text):
    return re.sub(r"[\s_\-+()]", "", text).lower()


_LOOKUP = {_key(name): name for name in REGISTRY}
_LOOKUP.update({_key(alias): target for alias, target in _ALIASES.items()})


def controller_names():
    """The canonical name of every law (Table 8.1, chapter 5's grv_PD, and PA10_vel)."""
    return tuple(REGISTRY)


def aliases():
    """Thesis spellings accepted by `canonical_name`, mapped to canonical names."""
    return dict(_ALIASES)


def canonical_name(name):
    """The canonical law name of `name` or one of its thesis spellings (case, spaces, '-', '_',
    '+' and brackets ignored); ControllerError listing the valid names otherwise."""
    if isinstance(name, str):
        if name in REGISTRY:
            return name
        found = _LOOKUP.get(_key(name))
        if found is not None:
            return found
    raise ControllerError(f"unknown controller {name!r}; valid: {', '.join(REGISTRY)}")


def spec(name):
    """The LawSpec of a law name or alias."""
    return REGISTRY[canonical_name(name)]


class ControlResult(NamedTuple):
    """One cycle's output. Joint order S1..W2; torques joint side."""

    torque_nm: np.ndarray                 # (6,) command N m (PA10_vel: zero)
    velocity_command_radps: np.ndarray | None  # (6,) rad/s for PA10_vel, else None
    q_desired_rad: np.ndarray
    qd_desired_radps: np.ndarray
    qdd_desired_radps2: np.ndarray
    gravity_base_mps2: np.ndarray         # (3,) gravity vector in use, arm base frame
    saturated: np.ndarray                 # (6,) bool: joint torque (PA10_vel: velocity) clipped
    adaptation_updated: bool              # the adaptive estimate was updated this cycle
    name: str


_new_tuple = tuple.__new__


@dataclasses.dataclass
class ControllerState:
    """What a law carries from cycle to cycle, and what `reset_from` hands over."""

    t_prev_s: float | None
    integral_error_rad_s: np.ndarray        # PID integrator, int(e) dt
    gravity_base_mps2: np.ndarray           # gravity in use last cycle (adaptive: the estimate)
    filter_samples: np.ndarray | None    # velocity filter buffer (length, 6) rad/s


_DEFAULT_MODEL = None


def default_model():
    """A shared PA10Model() with the thesis parameters (built on first use)."""
    global _DEFAULT_MODEL
    if _DEFAULT_MODEL is None:
        from pa10_dynamics import PA10Model
        _DEFAULT_MODEL = PA10Model()
    return _DEFAULT_MODEL


class Controller:
    """One named control law. Build with `make_controller`; step with `compute`."""

    def __init__(self, law, model, trajectory, config):
        self.spec = law
        self.name = law.name
        self.model = model
        self.trajectory = trajectory
        self.config = config
        p = model.params
        k = float(p.gear_ratio)
        self.gear_ratio = k
        # joint-scale gains (Tables 5.1, 5.2 are motor scale: x k)
        self._kp = config.kp_motor * k
        self._ki = config.ki_motor * k
        self._kd = config.kd_motor * k
        self._lam = config.sliding_lambda.copy()
        self._phi = config.sliding_phi.copy()
        self._k_sl = config.sliding_k_motor * k
        self._kp_lin = config.lin_kp.copy()
        self._kd_lin = config.lin_kd.copy()
        self._ka = self._kp / self._kd     # K_A = Kp / Kd (eq. 8.13, eps of eq. 8.9)
        rated = np.asarray(p.rated_torque, dtype=float)
        limit = rated if config.torque_limit_nm is None else config.torque_limit_nm
        if np.any(limit > rated * (1.0 + 1e-9)):  # tolerance: 4.64 * 50 is not exactly 232.0
            raise ControllerError(f"torque_limit_nm {limit.tolist()} exceeds the rated joint torques "
                                  f"{rated.tolist()} of the model")
        self.torque_limit_nm = np.array(limit, dtype=float)
        self._vel_limit = np.asarray(p.rated_velocity, dtype=float) * config.velocity_limit_scale
        self._neg_vel_limit = -self._vel_limit
        self._windup_speed = np.asarray(p.rated_velocity, dtype=float) * config.antiwindup_velocity_zone
        self._windup_speed_list = self._windup_speed.tolist()
        self._upper = config.pushback_upper_rad
        self._lower = config.pushback_lower_rad
        self._use_coriolis = law.model == "full" and bool(model.terms.coriolis)
        self._model_gravity = bool(model.terms.gravity)
        self._needs = law.needs
        self._g_level = np.array([0.0, 0.0, -float(p.gravity)])
        self._neg_kp, self._neg_kd, self._neg_k_sl = -self._kp, -self._kd, -self._k_sl
        self._neg_ki = -self._ki
        self._neg_limit = -self.torque_limit_nm
        self._upper_list = self._upper.tolist()
        self._lower_list = self._lower.tolist()
        self._limit_list = self.torque_limit_nm.tolist()
        self._neg_limit_list = self._neg_limit.tolist()
        # the law's shape as plain attributes: read every cycle
        self._feedback = law.feedback
        self._adaptive = law.gravity == "adaptive"
        self._pushback = bool(config.pushback)
        self._anti_windup = bool(config.anti_windup)
        self._period = float(config.control_period_s)
        self._gravity = make_gravity_source(law.gravity, float(p.gravity), config.adaptation_start_mps2,
                                            config.adaptation_gain_motor, k)
        self._filter = VelocityFilter(config.velocity_filter, config.velocity_filter_length)
        self._zero6 = np.zeros(6)
        self.reset()

    def __repr__(self):
        return f"Controller({self.name!r}, trajectory={self.trajectory.name!r})"

    # -- state ---------------------------------------------------------------------------------
    def reset(self, gravity_start_mps2=None):
        """Forget everything: integrators zero, filter empty, adaptive estimate at its start
        (or at `gravity_start_mps2`, (3,) m/s^2 base frame), clock unset."""
        self._t_prev = None
        self._integral = np.zeros(6)
        self._filter.reset()
        if isinstance(self._gravity, AdaptiveGravity):
            start = None if gravity_start_mps2 is None else _checks.vector(
                "gravity_start_mps2", gravity_start_mps2, 3)
            self._gravity.reset(start)
        # before its first measurement a sensed source reports the level-base gravity
        self._last_gravity = self._g_level.copy() if self._needs else self._gravity.value(None, None).copy()

    @property
    def gravity_estimate_mps2(self):
        """The gravity vector last used (adaptive: the current estimate), base frame m/s^2."""
        if isinstance(self._gravity, AdaptiveGravity):
            return self._gravity.estimate.copy()
        return self._last_gravity.copy()

    def state(self):
        """A copy of the carried state (see ControllerState)."""
        buffer = self._filter.samples
        return ControllerState(self._t_prev, self._integral.copy(), self.gravity_estimate_mps2,
                               buffer)

    def reset_from(self, other):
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
        if isinstance(self._gravity, AdaptiveGravity) and other._t_prev is not None:
            self._gravity.reset(other.gravity_estimate_mps2)
        return self

    # -- one cycle -----------------------------------------------------------------------------
    def compute(self, t, q, qd, specific_force=None, roll_pitch=None):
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
        law = self.spec
        needs = self._needs
        if needs == "specific_force":
            if specific_force is None:
                raise ControllerError(f"{self.name}: specific_force (accelerometer) is required")
            specific_force = _checks.state("specific_force", specific_force, 3)
        elif needs == "roll_pitch":
            if roll_pitch is None:
                raise ControllerError(f"{self.name}: roll_pitch (clinometer) is required")
            roll_pitch = _checks.state("roll_pitch", roll_pitch, 2)
        t = float(t)
        t_prev = self._t_prev
        if not t > (-math.inf if t_prev is None else t_prev) or t == math.inf:
            raise ControllerError(f"t: must be finite and increase, got {t} after {t_prev}")
        dt = self._period if t_prev is None else t - t_prev
        q_d, qd_d, qdd_d = self.trajectory.sample(t)
        qd_model = self._filter.push(qd)
        g = self._gravity.value(specific_force, roll_pitch)
        fb = self._feedback
        if fb == "velocity":
            return self._velocity_mode(t, q_d, qd_d, qdd_d, g)
        e = q - q_d
        ed = qd - qd_d
        sliding_saturated = False
        if fb == "pd":
            c = self._neg_kp * e + self._neg_kd * ed
        elif fb == "pid":
            c = self._neg_kp * e + self._neg_kd * ed + self._neg_ki * self._integral
        elif fb == "sat_sliding":
            ratio = (ed + self._lam * e) / self._phi
            r = np.minimum(np.maximum(ratio, -1.0), 1.0)
            c = self._neg_k_sl * r
            if self._adaptive:   # only the adaptation needs to know (section 8.2.4)
                sliding_saturated = max(abs(x) for x in ratio.tolist()) >= 1.0
        elif fb == "sliding":
            s = ed + self._lam * e
            c = self._neg_kd * s
        else:  # linearised_pd: an acceleration, eq. 5.12
            c = qdd_d - self._kd_lin * ed - self._kp_lin * e

        model_kind = law.model
        G = None
        if model_kind == "none":
            u = c
        else:
            if law.model_state == "reference":   # Wen-Bayard: the model along q_d (eq. 5.17)
                qm, vm = q_d, qd_d
            else:   # measured q, filtered qd (Slotine-Li adds its qd_r, qdd_r below)
                qm, vm = q, qd_model
            m = self.model
            G = m.gravity_matrix(qm)
            u = G @ g if self._model_gravity else self._zero6
            if model_kind != "gravity":
                u = u + m.friction(vm)
            if model_kind in ("full", "no_cc"):
                u = u + self._inertia_coriolis(G, qm, vm, qd_d, qdd_d, e, ed, c)
            if fb != "linearised_pd":
                u = u + c

        # Saturation at the torque limits. The usual cycle clips nothing: decided on Python floats
        # (NaN fails the test and takes the numpy path), where u itself is the clipped command
        # (np.minimum(np.maximum(u, -limit), limit) == u) and no joint is saturated.
        u_list = u.tolist()
        if all(map(operator.le, self._neg_limit_list, u_list)) and all(map(operator.le, u_list, self._limit_list)):
            saturated = _NOT_SATURATED
            any_saturated = False
        else:
            clipped = np.minimum(np.maximum(u, self._neg_limit), self.torque_limit_nm)
            saturated = clipped != u
            u = clipped
            u_list = u.tolist()
            any_saturated = any(saturated.tolist())
        updated = False
        if self._adaptive:
            skip = self.config.skip_adaptation_when_saturated and (sliding_saturated or any_saturated)
            if not skip:
                self._gravity.update(G, self._adaptation_error(fb, e, ed), dt)
                updated = True
        if self._pushback:
            q_list = q.tolist()
            if not (all(map(operator.lt, self._lower_list, q_list)) and all(map(operator.lt, q_list, self._upper_list))):
                u, saturated = self._push_back(q, u, saturated)
                u_list = u.tolist()
                any_saturated = any(saturated.tolist())
        if not math.isfinite(sum(u_list)):
            # only reachable through a diverged estimate or model: never hand out NaN
            raise ControllerError(f"{self.name}: non-finite command {u.tolist()} (gravity {g.tolist()})")
        if fb == "pid":
            if self._anti_windup:
                # eq. 5.6 per joint: no integration while saturated or faster than the zone.
                # The usual cycle holds no joint: checked on Python floats, cheaper than numpy
                # masks on 6 elements (the 20 us budget of a model-free law).
                if not any_saturated and all(map(operator.le, map(abs, qd.tolist()), self._windup_speed_list)):
                    self._integral = self._integral + e * dt
                else:
                    hold = saturated | (np.abs(qd) > self._windup_speed)
                    self._integral = np.where(hold, self._integral, self._integral + e * dt)
            else:
                self._integral = self._integral + e * dt
        self._t_prev = t
        self._last_gravity = g
        # ControlResult(...) without the generated __new__'s argument handling (as its _make does)
        return _new_tuple(ControlResult, (u, None, q_d, qd_d, qdd_d, g.copy(), saturated, updated, self.name))

    def _inertia_coriolis(self, G, qm, vm, qd_d, qdd_d, e, ed, c):
        """Q(q_m) a + C(q_m, v_m) v_r [N m] of the full / no-C+C model (per model.terms).

        Q a + C v is inverse_dynamics(q, v, a) minus its gravity torque (eq. 3.9, level base).
        """
        m = self.model
        state = self.spec.model_state
        if self.spec.feedback == "linearised_pd":
            a = c                            # eq. 5.11: Q(q) v
        elif state == "reference":
            a = qdd_d                        # eq. 5.17: Q(q_d) qdd_d
        else:
            a = qdd_d - self._lam * ed       # eq. 5.21: Q(q) qdd_r
        full = self.spec.model == "full"
        if state == "sliding":
            term = m.inverse_dynamics(qm, self._zero6, a)
            if full and self._use_coriolis:
                term = term + m.coriolis_matrix(qm, vm) @ (qd_d - self._lam * e)  # C(q, qd) qd_r
        else:
            term = m.inverse_dynamics(qm, vm if full else self._zero6, a)
        if self._model_gravity:
            term = term - G @ self._g_level
        return term

    def _adaptation_error(self, fb, e, ed):
        """Adaptation error of the feedback (Appendix D, eqs. 8.9, 8.11, 8.13-8.15)."""
        if fb == "pd":
            return ed + self._ka * e                          # e' + (Kp / Kd) e
        s = ed + self._lam * e
        if fb == "sat_sliding":
            return np.minimum(np.maximum(s / self._phi, -1.0), 1.0)   # sat(s / phi)
        return s                                              # Slotine-Li s

    def _push_back(self, q, u, saturated):
        """Appendix D angle-limit control: full limit torque back towards the range (called when
        a joint is at or beyond a limit; compute checks that on Python floats)."""
        above = q >= self._upper
        below = q <= self._lower
        return (np.where(above, self._neg_limit, np.where(below, self.torque_limit_nm, u)),
                saturated | above | below)

    def _velocity_mode(self, t, q_d, qd_d, qdd_d, g):
        """PA10_vel (section 5.2.2 footnote 3, Appendix D): the command is the desired velocity,
        clipped at the servo's rated velocities (its "tighter internal limits", section 5.3);
        the torque field is zero as in the C code (pT = 0). The servo unit's own velocity loop
        that tracks it belongs to the plant (pa10_sim ArmPlant velocity mode)."""
        v_cmd = np.minimum(np.maximum(qd_d, self._neg_vel_limit), self._vel_limit)
        self._t_prev = t
        self._last_gravity = g
        return ControlResult(np.zeros(6), v_cmd, q_d, qd_d, qdd_d, g.copy(), v_cmd != qd_d, False,
                             self.name)


def make_controller(name, model=None, trajectory=None, **params):
    """Build the law `name` (canonical or thesis spelling, see `controller_names()`).

    model: a pa10_dynamics.PA10Model (default: the thesis model). trajectory: an object with
    sample(t) -> (q_d, qd_d, qdd_d) (default: hold at zero). params: overrides of the data-file
    values, the fields of ControllerConfig (e.g. kp_motor=..., velocity_filter='median',
    adaptation_start_mps2=(5.66, -5.66, -5.66)); an unknown key raises ControllerError.
    """
    law = spec(name)
    config = ControllerConfig.defaults().replace(**params) if params else _default_config()
    if model is None:
        model = default_model()
    if trajectory is None:
        trajectory = make_trajectory("hold")
    if not callable(getattr(trajectory, "sample", None)):
        raise ControllerError(f"trajectory: expected an object with sample(t), got {trajectory!r}")
    return Controller(law, model, trajectory, config)


_CONFIG = None


def _default_config():
    global _CONFIG
    if _CONFIG is None:
        _CONFIG = ControllerConfig.defaults()
    return _CONFIG
