"""The simulated PA10-6CE on its moving base, stepped at the 500 Hz control rate (Appendix C).

``ArmPlant`` integrates one control period t_k -> t_k+1 at a time, with the structure of the
thesis' Matlab solver (Appendix C.1: 2^n sub-steps, doubled while any state changes by more than
a tolerance in one sub-step) and its stiction logic (Appendix C.2: a joint at rest whose applied
torque stays within its static friction does not move; a joint whose velocity changes sign in a
sub-step is stopped there), velocity limits (C.2) and rated-torque saturation (Appendix D).

The true plant differs from the controllers' model (``PA10Model()``) in documented, switchable
ways (``PlantConfig``, numbers in data/plant.yaml): a payload, parameter errors (link masses and
inertias, friction), harmonic-drive compliance (a joint-side spring-damper between the motor and
the link; the encoder sits on the motor), torque noise, and what the servo unit reports (encoder
quantisation, velocity noise). ``PlantConfig.clean()`` turns every effect off: the plant is then
the model's own forward dynamics plus stiction, limits and saturation.

Inner stepper (sub-step h): semi-implicit Euler, v' = v + h a(q, v), q' = q + h v'. With
compliance the spring-damper forces are taken at the end of the sub-step (implicit), so the
stiff transmission modes (up to ~400 Hz for W2) stay stable at h = 0.5 ms, while the rigid-body
terms (inertia, Coriolis, gravity, platform terms) and friction are explicit. The base motion
enters every sub-step at the step midpoint, ``base.extrapolate(dt / 2)`` (midpoint rule, second
order in dt, one extrapolation per 2 ms step).

Units: joint side, rad, rad/s, N m; time s; base motion as ``pa10_dynamics.BaseMotion``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from importlib import resources

import numpy as np
import yaml
from pa10_dynamics import BaseMotion, PA10Model

EFFECTS = ("payload", "parameter_errors", "compliance", "torque_noise", "velocity_noise",
           "encoder_quantisation")


class PlantError(ValueError):
    """Any bad input or misuse of the pa10_sim library."""


def _vector6(value, name: str) -> np.ndarray:
    array = np.asarray(value, dtype=float)
    if array.shape != (6,):
        raise PlantError(f"{name} must have shape (6,), got {array.shape}")
    if not all(map(math.isfinite, array.tolist())):  # per command: 3x cheaper than np.isfinite().all()
        raise PlantError(f"{name} must be finite, got {array.tolist()}")
    return array


def _nonnegative6(value, name: str) -> tuple:
    array = _vector6(value, name)
    if np.any(array < 0.0):
        raise PlantError(f"{name} must be >= 0, got {array.tolist()}")
    return tuple(float(x) for x in array)


@dataclass(frozen=True)
class PlantConfig:
    """How the true plant differs from the model, and how it is integrated (data/plant.yaml).

    payload_mass kg, payload_com (3,) m in DH frame 6, payload_inertia kg m^2 (isotropic, COM);
    link_mass_scale, friction_scale: true / model; compliance: spring-damper transmission on,
    stiffness (6,) N m/rad, damping_ratio; torque_noise_std (6,) N m; velocity_noise_std (6,) rad/s;
    encoder_resolution rad (0: exact positions); substeps_min, substeps_max, substep_tolerance
    (App. C.1); velocity_loop_kp (6,) N m s/rad, velocity_loop_ki (6,) N m/rad (PA10_vel servo).
    """

    payload_mass: float = 0.0
    payload_com: tuple = (0.0, 0.0, 0.0)
    payload_inertia: float = 0.0
    link_mass_scale: float = 1.0
    friction_scale: float = 1.0
    compliance: bool = False
    stiffness: tuple = (5.0e4, 5.0e4, 2.5e4, 5.0e3, 2.5e3, 5.0e3)
    damping_ratio: float = 0.1
    torque_noise_std: tuple = (0.0,) * 6
    velocity_noise_std: tuple = (0.0,) * 6
    encoder_resolution: float = 0.0
    substeps_min: int = 4
    substeps_max: int = 128
    substep_tolerance: float = 0.1
    velocity_loop_kp: tuple = (330.0, 1140.0, 246.0, 9.7, 21.6, 20.2)
    velocity_loop_ki: tuple = (4150.0, 14300.0, 3090.0, 122.0, 271.0, 254.0)

    def __post_init__(self):
        for name in ("payload_mass", "payload_inertia", "encoder_resolution", "damping_ratio"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise PlantError(f"{name} must be finite and >= 0, got {value}")
        for name in ("link_mass_scale", "friction_scale", "substep_tolerance"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise PlantError(f"{name} must be finite and > 0, got {value}")
        com = np.asarray(self.payload_com, dtype=float)
        if com.shape != (3,) or not np.all(np.isfinite(com)):
            raise PlantError(f"payload_com must be 3 finite numbers, got {self.payload_com}")
        for name in ("stiffness", "torque_noise_std", "velocity_noise_std", "velocity_loop_kp",
                     "velocity_loop_ki"):
            object.__setattr__(self, name, _nonnegative6(getattr(self, name), name))
        if any(k <= 0.0 for k in self.stiffness):
            raise PlantError(f"stiffness must be > 0 for every joint, got {self.stiffness}")
        if not (isinstance(self.substeps_min, int) and isinstance(self.substeps_max, int)
                and 1 <= self.substeps_min <= self.substeps_max):
            raise PlantError("substeps_min and substeps_max must be integers with "
                             f"1 <= min <= max, got {self.substeps_min}, {self.substeps_max}")

    @classmethod
    def load(cls, path=None) -> "PlantConfig":
        """Every effect as data/plant.yaml (or ``path``) sets it: the documented default plant."""
        if path is None:
            text = resources.files("pa10_sim").joinpath("data/plant.yaml").read_text()
        else:
            with open(path, encoding="utf-8") as stream:
                text = stream.read()
        doc = yaml.safe_load(text)
        try:
            integrator, payload = doc["integrator"], doc["payload"]
            errors, compliance = doc["parameter_errors"], doc["compliance"]
            measurement, loop = doc["measurement"], doc["velocity_loop"]
            return cls(
                payload_mass=float(payload["mass"]),
                payload_com=tuple(float(x) for x in payload["com"]),
                payload_inertia=float(payload["inertia"]),
                link_mass_scale=float(errors["link_mass_scale"]),
                friction_scale=float(errors["friction_scale"]),
                compliance=True,
                stiffness=tuple(compliance["stiffness"]),
                damping_ratio=float(compliance["damping_ratio"]),
                torque_noise_std=tuple(measurement["torque_noise_std"]),
                velocity_noise_std=tuple(measurement["velocity_noise_std"]),
                encoder_resolution=float(measurement["encoder_resolution"]),
                substeps_min=int(integrator["substeps_min"]),
                substeps_max=int(integrator["substeps_max"]),
                substep_tolerance=float(integrator["substep_tolerance"]),
                velocity_loop_kp=tuple(loop["kp"]),
                velocity_loop_ki=tuple(loop["ki"]),
            )
        except (KeyError, TypeError) as error:
            raise PlantError(f"plant data file: bad or missing field {error}") from error

    @classmethod
    def default(cls) -> "PlantConfig":
        """The documented default plant: every effect on (data/plant.yaml)."""
        return cls.load()

    @classmethod
    def clean(cls) -> "PlantConfig":
        """Every effect off, the integrator and servo loop as in data/plant.yaml."""
        return cls.default().without(*EFFECTS)

    def without(self, *effects: str) -> "PlantConfig":
        """A copy with the named effects (from ``EFFECTS``) switched off."""
        unknown = sorted(set(effects) - set(EFFECTS))
        if unknown:
            raise PlantError(f"unknown plant effect(s) {unknown}; valid: {list(EFFECTS)}")
        changes = {}
        if "payload" in effects:
            changes.update(payload_mass=0.0)
        if "parameter_errors" in effects:
            changes.update(link_mass_scale=1.0, friction_scale=1.0)
        if "compliance" in effects:
            changes.update(compliance=False)
        if "torque_noise" in effects:
            changes.update(torque_noise_std=(0.0,) * 6)
        if "velocity_noise" in effects:
            changes.update(velocity_noise_std=(0.0,) * 6)
        if "encoder_quantisation" in effects:
            changes.update(encoder_resolution=0.0)
        return replace(self, **changes)

    def active_effects(self) -> tuple:
        """Names of the effects that are on."""
        on = {
            "payload": self.payload_mass > 0.0,
            "parameter_errors": self.link_mass_scale != 1.0 or self.friction_scale != 1.0,
            "compliance": self.compliance,
            "torque_noise": any(self.torque_noise_std),
            "velocity_noise": any(self.velocity_noise_std),
            "encoder_quantisation": self.encoder_resolution > 0.0,
        }
        return tuple(name for name in EFFECTS if on[name])


@dataclass(frozen=True)
class ArmCommand:
    """One 2 ms command: ``mode`` "torque" (value: joint torques, N m) or "velocity" (value: joint
    velocities, rad/s, tracked by the servo unit's own velocity loop, PA10_vel)."""

    mode: str
    value: np.ndarray

    def __post_init__(self):
        if self.mode not in ("torque", "velocity"):
            raise PlantError(f"command mode must be 'torque' or 'velocity', got {self.mode!r}")
        object.__setattr__(self, "value", _vector6(self.value, f"{self.mode} command"))

    @classmethod
    def torque(cls, torque_nm) -> "ArmCommand":
        return cls("torque", torque_nm)

    @classmethod
    def velocity(cls, velocity_rad_s) -> "ArmCommand":
        return cls("velocity", velocity_rad_s)


@dataclass(frozen=True)
class ArmMeasurement:
    """What the servo unit reports at one instant: position rad (motor encoder / k, quantised),
    velocity rad/s (with measurement noise), effort = applied joint torque N m (with noise)."""

    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray


@dataclass
class PlantStats:
    """Counters of the integration: steps, sub-steps of the last step, steps that hit the
    sub-step limit, sub-steps with a stuck joint, torque saturations, velocity-limit clamps."""

    steps: int = 0
    last_substeps: int = 0
    substep_limit_hits: int = 0
    stuck_substeps: int = 0
    torque_saturations: int = 0
    velocity_clamps: int = 0


class ArmPlant:
    """The true PA10 on its (moving) base. ``reset`` then ``step`` per 2 ms; ``measure`` reads it.

    ``model`` is the controllers' model (the nominal arm); the true arm is built from it and
    ``config``. ``rng`` drives every noise: same seed, same trajectory and measurements.
    """

    def __init__(self, model: PA10Model | None = None, config: PlantConfig | None = None,
                 rng: np.random.Generator | None = None):
        self.model = model if model is not None else PA10Model()
        if not isinstance(self.model, PA10Model):
            raise PlantError(f"model must be a PA10Model, got {type(self.model).__name__}")
        self.config = config if config is not None else PlantConfig.default()
        if not isinstance(self.config, PlantConfig):
            raise PlantError(f"config must be a PlantConfig, got {type(self.config).__name__}")
        if rng is None or not isinstance(rng, np.random.Generator):
            raise PlantError("rng must be a numpy.random.Generator (explicit, for determinism)")
        self._rng = rng
        self.true_model = self._build_true_model()
        params = self.true_model.params
        self._rated_torque = params.rated_torque.copy()
        self._velocity_limit = params.velocity_limit.copy()
        self._rated_velocity = params.rated_velocity.copy()
        self._neg_rated_torque, self._neg_rated_velocity = -self._rated_torque, -self._rated_velocity
        table = self._friction_table = self.true_model.friction_table
        self._friction_on = self.true_model.terms.friction
        self._static_pos = table.static_positive.copy()
        self._static_neg = table.static_negative.copy()
        self._stick_velocity = table.stick_velocity
        self._static_pos_list, self._static_neg_list = self._static_pos.tolist(), self._static_neg.tolist()
        self._velocity_limit_list = self._velocity_limit.tolist()
        c = self.config
        self._kp = np.array(c.velocity_loop_kp)
        self._ki = np.array(c.velocity_loop_ki)
        self._torque_noise = np.array(c.torque_noise_std)
        self._velocity_noise = np.array(c.velocity_noise_std)
        if c.compliance:
            # Motor side: reflected rotor inertia (Table 4.9); link side: the rest of the model.
            self._motor_inertia = (params.motor_inertia.copy() if self.true_model.terms.motor_inertia
                                   else np.zeros(6))
            if np.any(self._motor_inertia <= 0.0):
                raise PlantError("compliance needs a positive motor inertia on every joint")
            self._link_model = self.true_model.with_terms(motor_inertia=False)
            self._stiffness = np.array(c.stiffness)
            link = np.diag(self._link_model.mass_matrix(np.zeros(6)))
            reduced = self._motor_inertia * link / (self._motor_inertia + link)
            self._damping = 2.0 * c.damping_ratio * np.sqrt(self._stiffness * reduced)
            self._compliant_cache = {}  # sub-step length h -> _compliant_constants(h)
            self._stiffness_list, self._damping_list = self._stiffness.tolist(), self._damping.tolist()
        self._full_terms = self.true_model.terms.is_full
        self._zero6 = np.zeros(6)
        self.stats = PlantStats()
        self.time = 0.0
        self.reset(np.zeros(6))

    def _build_true_model(self) -> PA10Model:
        c, nominal = self.config, self.model
        params, friction = nominal.params, nominal.friction_table
        overrides = {}
        if c.payload_mass > 0.0:
            overrides.update(payload_mass=c.payload_mass, payload_com=np.array(c.payload_com),
                             payload_inertia=c.payload_inertia)
        if c.link_mass_scale != 1.0:
            overrides.update(masses=params.masses * c.link_mass_scale,
                             inertias_origin=params.inertias_origin * c.link_mass_scale)
        if overrides:
            params = params.with_overrides(**overrides)
        if c.friction_scale != 1.0:
            friction = friction.scaled(c.friction_scale)
        if params is nominal.params and friction is nominal.friction_table:
            return nominal
        return PA10Model(params=params, friction=friction, terms=nominal.terms)

    # -- state ---------------------------------------------------------------------------------
    def reset(self, q0, qd0=None, t0: float = 0.0) -> None:
        """Start at joint position q0 (rad, what the encoders read), velocity qd0 (rad/s, default
        0), time t0 (s). With compliance the link starts on its static deflection under level
        gravity, q_link = q0 - K^-1 g(q_link), so a held arm starts at rest."""
        q0 = _vector6(q0, "q0")
        qd0 = np.zeros(6) if qd0 is None else _vector6(qd0, "qd0")
        if not math.isfinite(t0):
            raise PlantError(f"t0 must be finite, got {t0}")
        self.time = float(t0)
        self._motor_q = q0.copy()
        self._motor_qd = np.clip(qd0, -self._velocity_limit, self._velocity_limit)
        if self.config.compliance:
            link_q = q0.copy()
            for _ in range(3):  # fixed point; the deflection is ~1e-3 rad, converges at once
                link_q = q0 - self._link_model.gravity(link_q) / self._stiffness
            self._link_q = link_q
            self._link_qd = self._motor_qd.copy()
        self._integral = np.zeros(6)  # velocity-loop integrator, N m
        self._substeps = self.config.substeps_min  # a reset plant integrates like a new one
        self._applied = np.zeros(6)
        self._stuck = np.zeros(6, dtype=bool)
        self._measurement = self._measure_now()

    @property
    def position(self) -> np.ndarray:
        """True motor-side joint position (6,) rad (equals the link position without compliance)."""
        return self._motor_q.copy()

    @property
    def velocity(self) -> np.ndarray:
        """True motor-side joint velocity (6,) rad/s."""
        return self._motor_qd.copy()

    @property
    def link_position(self) -> np.ndarray:
        """True link-side joint position (6,) rad (after the transmission spring)."""
        return (self._link_q if self.config.compliance else self._motor_q).copy()

    @property
    def link_velocity(self) -> np.ndarray:
        return (self._link_qd if self.config.compliance else self._motor_qd).copy()

    @property
    def applied_torque(self) -> np.ndarray:
        """Joint torque (6,) N m the motors applied in the last sub-step (saturated, with noise)."""
        return self._applied.copy()

    @property
    def stuck(self) -> np.ndarray:
        """(6,) bool: joints held by stiction in the last sub-step."""
        return np.array(self._stuck, dtype=bool)  # a (6,) array, or the sub-step's list of flags

    def measure(self) -> ArmMeasurement:
        """The servo unit's report of the current state (the same until the next step/reset)."""
        m = self._measurement
        return ArmMeasurement(m.position.copy(), m.velocity.copy(), m.effort.copy())

    def _measure_now(self) -> ArmMeasurement:
        position = self._motor_q.copy()
        resolution = self.config.encoder_resolution
        if resolution > 0.0:
            position = np.rint(position / resolution) * resolution  # = np.round, without its wrapper
        velocity = self._motor_qd + self._velocity_noise * self._rng.standard_normal(6)
        return ArmMeasurement(position, velocity, self._applied.copy())

    # -- stepping ------------------------------------------------------------------------------
    def step(self, command, base: BaseMotion | None = None, dt: float = 0.002) -> ArmMeasurement:
        """Integrate t -> t + dt [s] under ``command`` (an ``ArmCommand`` or a (6,) torque array,
        N m, held over the step) on ``base`` (the base motion at t; every sub-step feels it at the
        step midpoint, ``base.extrapolate(dt / 2)``; None = fixed level base). Returns ``measure()``.

        Torque commands saturate at the rated torque (App. D); velocity commands are clipped at
        the rated velocity (Table 8.2) and tracked by the servo's PI loop (data/plant.yaml).
        """
        if not isinstance(command, ArmCommand):
            command = ArmCommand.torque(command)
        if base is not None and not isinstance(base, BaseMotion):
            raise PlantError(f"base must be a BaseMotion or None, got {type(base).__name__}")
        if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0.0):
            raise PlantError(f"dt must be a finite number > 0, got {dt!r}")
        if base is not None and base.is_fixed:
            base = None  # the model's level fixed-base path is the same motion, and faster
        # Noise drawn once per step, before any retry, so the draws never depend on sub-steps.
        noise = self._torque_noise * self._rng.standard_normal(6)
        if command.mode == "torque":
            target = np.minimum(np.maximum(command.value, self._neg_rated_torque), self._rated_torque)
            if target.tolist() != command.value.tolist():  # (values are finite: ArmCommand checks)
                self.stats.torque_saturations += 1
        else:
            target = np.minimum(np.maximum(command.value, self._neg_rated_velocity), self._rated_velocity)
        if base is not None:
            # The base forcing of every sub-step is taken at the step's midpoint (midpoint rule,
            # second order in dt): one extrapolation per step instead of one per sub-step.
            base = base.extrapolate(0.5 * dt)
        start = self._save()
        n = max(self._substeps, self.config.substeps_min)
        while True:
            ok = self._integrate(command.mode, target, noise, base, dt, n)
            if ok or n >= self.config.substeps_max:
                break
            n *= 2
            self._restore(start)
        if not ok:
            self.stats.substep_limit_hits += 1
        self.stats.last_substeps = n
        self.stats.steps += 1
        self._substeps = max(n // 2, self.config.substeps_min)  # C.1: next step tries half
        self.time = start[-1] + dt
        self._measurement = self._measure_now()
        return self.measure()

    # The state arrays are never modified in place (every sub-step makes new ones), so saving and
    # restoring them for a C.1 retry needs no copies.
    def _save(self) -> tuple:
        c = self.config.compliance
        return (self._motor_q, self._motor_qd, self._link_q if c else None, self._link_qd if c else None,
                self._integral, self.time)

    def _restore(self, saved: tuple) -> None:
        self._motor_q, self._motor_qd = saved[0], saved[1]
        if self.config.compliance:
            self._link_q, self._link_qd = saved[2], saved[3]
        self._integral = saved[4]

    def _actuator(self, mode: str, target: np.ndarray, noise: np.ndarray, h: float) -> np.ndarray:
        """Applied joint torque for one sub-step: the held torque command, or the servo's PI
        velocity loop on the motor velocity (anti-windup: no integration while saturated)."""
        if mode == "torque":
            return target + noise
        error = target - self._motor_qd
        raw = self._kp * error + self._integral + self._ki * error * h
        saturated = np.abs(raw) >= self._rated_torque
        self._integral = np.where(saturated, self._integral, self._integral + self._ki * error * h)
        return np.minimum(np.maximum(raw, self._neg_rated_torque), self._rated_torque) + noise

    def _integrate(self, mode, target, noise, base, dt, n) -> bool:
        """n sub-steps of dt / n; False as soon as one changes a state by more than the
        tolerance (C.1's signal to double n)."""
        h = dt / n
        tolerance = self.config.substep_tolerance
        substep = self._substep_compliant if self.config.compliance else self._substep_rigid
        held = target + noise if mode == "torque" else None  # a torque command is held over the step
        for j in range(n):
            u = held if held is not None else self._actuator(mode, target, noise, h)
            change = substep(u, base, h)
            self._applied = u
            if change > tolerance:
                return False
        return True

    def _bias(self, q, v, base) -> np.ndarray:
        """PF + PV v + C v + g_p of the true arm (eq. 7.32 at zero acceleration, no friction);
        the motor inertia does not enter at zero acceleration, so it serves the link side too."""
        if self._full_terms:
            return self.true_model.inverse_dynamics(q, v, self._zero6, base)  # one rnea call
        return self.true_model.bias(q, v, base)

    def _stick_candidates(self, velocity: np.ndarray, torque: np.ndarray) -> np.ndarray:
        """C.2: joints at rest (|v| < FRICT_VEL_LIMIT) whose net driving torque lies within the
        static friction band [static_negative, static_positive]."""
        if not self._friction_on:
            return np.zeros(6, dtype=bool)
        return ((np.abs(velocity) < self._stick_velocity)
                & (torque > self._static_neg) & (torque < self._static_pos))

    def _finish_velocity(self, old: np.ndarray, new: np.ndarray, stuck: np.ndarray) -> np.ndarray:
        """Stuck joints stay at 0; a sign change of the velocity in one sub-step stops the joint
        there (C.1, stop_vect > 6); velocities are clamped at the limits (C.2)."""
        if self._friction_on:
            new[stuck | (old * new < 0.0)] = 0.0
        over = abs(new) > self._velocity_limit
        if over.any():
            self.stats.velocity_clamps += 1
            new = np.clip(new, -self._velocity_limit, self._velocity_limit)
        return new

    def _substep_rigid(self, u, base, h) -> float:
        """One rigid sub-step; returns the largest change of a state (rad, rad/s)."""
        q, v = self._motor_q, self._motor_qd
        model = self.true_model
        driving = u - self._bias(q, v, base)  # the "internal part" of C.2: everything but friction
        stuck = self._stick_candidates(v, driving)
        if not stuck.any():
            # No joint can stick: the model's own forward dynamics (Pinocchio's aba), the same
            # (Q + Q_M)^-1 (u - bias - F) at a third of the cost of forming and solving Q.
            acceleration = model.forward_dynamics(q, v, u, base)
            self._stuck = stuck
            self._motor_qd = self._finish_velocity(v, v + h * acceleration, stuck)
            self._motor_q = q + h * self._motor_qd
            return _largest_change((q, v), (self._motor_q, self._motor_qd))
        mass = model.mass_matrix(q)
        friction = model.friction(v)
        while True:  # terminates: every pass either stops or releases at least one joint
            if not stuck.any():
                acceleration = np.linalg.solve(mass, driving - friction)
                break
            acceleration = np.zeros(6)
            free = ~stuck
            if free.any():
                acceleration[free] = np.linalg.solve(mass[np.ix_(free, free)],
                                                     (driving - friction)[free])
            # Torque friction must supply to keep the stuck joints still, given the free ones'
            # accelerations; a joint whose holding torque leaves the static band breaks away.
            holding = driving - mass @ acceleration
            breaking = stuck & ((holding <= self._static_neg) | (holding >= self._static_pos))
            if not breaking.any():
                break
            stuck = stuck & ~breaking
        if stuck.any():
            self.stats.stuck_substeps += 1
        self._stuck = stuck
        new_v = self._finish_velocity(v, v + h * acceleration, stuck)
        self._motor_qd = new_v
        self._motor_q = q + h * new_v
        return _largest_change((q, v), (self._motor_q, new_v))

    def _compliant_constants(self, h: float) -> tuple:
        """Per sub-step length h, as Python float lists: s = h K + D, a_m = B / h + s, B / h,
        s / a_m and S_free = s - s^2 / a_m (the implicit spring-damper seen by the link when the
        motor is free); and h S_free as an array (the link's added inertia, every motor free)."""
        constants = self._compliant_cache.get(h)
        if constants is None:
            k, d, b = self._stiffness, self._damping, self._motor_inertia
            s = h * k + d
            a_m = b / h + s
            s_free = s - s * s / a_m
            constants = self._compliant_cache[h] = (s.tolist(), a_m.tolist(), (b / h).tolist(),
                                                    (s / a_m).tolist(), s_free.tolist(), h * s_free)
        return constants

    def _substep_compliant(self, u, base, h) -> float:
        """Two-mass joint: B th'' = u - F(th') - tau_s; Q(q) q'' + bias(q, q') = tau_s,
        tau_s = K (th - q) + D (th' - q'); spring-damper taken at the end of the sub-step.
        Returns the largest change of a state (rad, rad/s).

        Implicit in the new velocities (w = th', v = q', d = th - q):
            B (w' - w) / h = u - F(w) - K (d + h w') - D (w' - v')
            Q (v' - v) / h + bias(q, v) = K (d + h w') + D (w' - v')
        The motor row gives w' = (r_m + s v') / a_m with r_m = B w / h + u - F - K d, s = h K + D,
        a_m = B / h + s (a stuck motor: w' = 0); put in the link row it leaves
            (Q + h S) (v' - v) / h = K d - bias + free s r_m / a_m - S v,   S = s - free s^2 / a_m:
        the link inertia plus a diagonal, solved by Pinocchio's aba (``inertia_solve``), O(n).
        The per-joint arithmetic runs on Python floats in two fused loops: for six joints that
        costs a third of the two dozen numpy calls of the vector form (same equations).
        """
        theta, vm, q, vl = self._motor_q.tolist(), self._motor_qd.tolist(), self._link_q.tolist(), self._link_qd.tolist()
        bias = self._bias(self._link_q, self._link_qd, base).tolist()
        friction_on = self._friction_on
        friction = self._friction_table.evaluate(vm) if friction_on else [0.0] * 6
        s, a_m, b_over_h, s_over_a, s_free, added_free = self._compliant_constants(h)
        k, d, torque = self._stiffness_list, self._damping_list, u.tolist()
        low, high, at_rest = self._static_neg_list, self._static_pos_list, self._stick_velocity
        stuck, r_m, r_l = [], [], []
        for th, w, x, v, tau, f, bias_j, k_j, d_j, b_h, s_j, s_a, s_f, lo, hi in zip(
                theta, vm, q, vl, torque, friction, bias, k, d, b_over_h, s, s_over_a, s_free, low, high):
            k_deflection = k_j * (th - x)
            r = b_h * w + (tau - f) - k_deflection
            # C.2: a motor at rest whose net driving torque u - tau_s lies in the static band sticks
            held = friction_on and abs(w) < at_rest and lo < tau - (k_deflection + d_j * (w - v)) < hi
            stuck.append(held)
            r_m.append(r)
            r_l.append(k_deflection - bias_j - s_j * v if held else k_deflection - bias_j + s_a * r - s_f * v)
        if any(stuck):
            self.stats.stuck_substeps += 1
            added_inertia = np.array([h * (s_j if held else s_f) for held, s_j, s_f in zip(stuck, s, s_free)])
        else:
            added_inertia = added_free  # the same values: h S_free (the cached array)
        self._stuck = stuck  # as a list: made an array only when asked (``stuck``)
        acceleration = self._link_model.inertia_solve(self._link_q, np.array(r_l), added_inertia).tolist()
        new_theta, new_vm, new_q, new_vl, changes = [], [], [], [], []
        limit, clamped = self._velocity_limit_list, False
        for th, w, x, v, acc, held, r, s_j, a_j, lim in zip(theta, vm, q, vl, acceleration, stuck, r_m, s, a_m,
                                                             limit):
            v_new = v + h * acc
            w_new = 0.0 if held else (r + s_j * v_new) / a_j
            if friction_on and w * w_new < 0.0:
                w_new = 0.0  # C.1: a sign change within one sub-step stops the motor there
            if abs(w_new) > lim:  # C.2 velocity limit
                w_new, clamped = min(max(w_new, -lim), lim), True
            th_new, x_new = th + h * w_new, x + h * v_new
            new_theta.append(th_new)
            new_vm.append(w_new)
            new_q.append(x_new)
            new_vl.append(v_new)
            changes += (th_new - th, w_new - w, x_new - x, v_new - v)
        if clamped:
            self.stats.velocity_clamps += 1
        self._motor_q, self._motor_qd = np.array(new_theta), np.array(new_vm)
        self._link_q, self._link_qd = np.array(new_q), np.array(new_vl)
        change = max(map(abs, changes))
        return change


def _largest_change(before, after) -> float:
    """Largest absolute change between two tuples of state arrays."""
    return max(float(np.abs(b - a).max()) for a, b in zip(before, after))
