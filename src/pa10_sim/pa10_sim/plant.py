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

Inner stepper (multi-rate). Once per 2 ms step the slow rigid-body terms, bias (Coriolis,
gravity, PF, PV) and link inertia Q(q) (+ Q_M when rigid), come from one rnea and one crba at the
step-midpoint configuration q + dt/2 q' with the step-start velocity, on the base motion at the
step midpoint, ``base.extrapolate(dt / 2)``. In each sub-step h (``substeps.integrate``, compiled): the
transmission spring-damper at the end of the sub-step (backward Euler: the stiff modes, up to
~400 Hz for W2, stay stable at any h), the friction implicit, linearised about the current
velocity on its table segment (stable at C.1's h = 1 ms although its slope near rest is steep),
stiction, limits and the servo loop; positions by the trapezoid rule. Without friction the
sub-steps' velocity ramps are then integrated exactly and the error is the once-per-step terms'
(first order in dt, small: tests/pa10_sim/test_accuracy.py, numbers in data/plant.yaml).

Units: joint side, rad, rad/s, N m; time s; base motion as ``pa10_dynamics.BaseMotion``.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from pa10_dynamics import BaseMotion, FrictionTable, JointFriction, PA10Model
from pa10_dynamics.batch import CompiledBatchRigidBody

from .plant_config import (  # noqa: F401  re-exported: the plant's configuration, with the plant
    EFFECTS,
    PARAMETER_BOUNDS,
    PLANT_PRESETS,
    PlantConfig,
    PlantError,
    _vector6,
    load_plant,
)
from .substeps import (
    STATUS_NOT_FINITE,
    STATUS_SINGULAR,
    RowScratch,
    SubstepConstants,
    SubstepCounters,
    friction_segments,
    integrate,
    step_row,
)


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
    def torque(cls, torque_nm) -> ArmCommand:
        return cls("torque", torque_nm)

    @classmethod
    def velocity(cls, velocity_rad_s) -> ArmCommand:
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


# A campaign builds hundreds of plants of one configuration and a PA10Model costs ~10 ms (three
# Pinocchio models and their data): the plants share the true model of their (nominal model,
# model-changing settings), as every plant without model errors already shares the nominal model
# (a model keeps no state of a run between calls: its buffers are scratch of one call). A
# calibration tries many settings: the last TRUE_MODELS_KEPT are kept.
TRUE_MODELS_KEPT = 8


@functools.lru_cache(maxsize=TRUE_MODELS_KEPT)
def _true_model(nominal: PA10Model, payload_mass: float, payload_com: tuple[float, ...], payload_inertia: float,
                link_mass_scale: float, friction_scales: tuple[float, ...],
                joint_static_scale: tuple[float, ...]) -> PA10Model:
    """The true arm: ``nominal`` with a payload (kg, COM m in DH frame 6, kg m^2), link masses
    and inertias x link_mass_scale, the friction table x friction_scales and its static levels x
    joint_static_scale (PlantConfig's fields); ``nominal`` itself when none changes it."""
    params, friction = nominal.params, nominal.friction_table
    overrides: dict[str, Any] = {}
    if payload_mass > 0.0:
        overrides.update(payload_mass=payload_mass, payload_com=np.array(payload_com), payload_inertia=payload_inertia)
    if link_mass_scale != 1.0:
        overrides.update(masses=params.masses * link_mass_scale, inertias_origin=params.inertias_origin * link_mass_scale)
    if overrides:
        params = params.with_overrides(**overrides)
    if friction_scales != (1.0,) * 6:
        friction = friction.scaled(friction_scales)
    if joint_static_scale != (1.0,) * 6:
        friction = FrictionTable(
            [JointFriction(j.velocity, j.torque, j.static_positive * s, j.static_negative * s, j.samples)
             for j, s in zip(friction.joints, joint_static_scale)], friction.stick_velocity)
    if params is nominal.params and friction is nominal.friction_table:
        return nominal
    return PA10Model(params=params, friction=friction, terms=nominal.terms)


@functools.lru_cache(maxsize=TRUE_MODELS_KEPT)
def _link_model(true_model: PA10Model) -> PA10Model:
    """The compliant plant's link side: the true arm without its motor inertia."""
    return true_model.with_terms(motor_inertia=False)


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
        c = self.config
        self.true_model = _true_model(self.model, c.payload_mass, tuple(c.payload_com), c.payload_inertia,
                                      c.link_mass_scale, tuple(c.friction_scales), tuple(c.joint_static_scale))
        params = self.true_model.params
        self._rated_torque = params.rated_torque.copy()
        self._velocity_limit = params.velocity_limit.copy()
        self._rated_velocity = params.rated_velocity.copy()
        table = self.true_model.friction_table
        self._friction_on = self.true_model.terms.friction
        self._stick_velocity = table.stick_velocity
        self._torque_noise = np.array(c.torque_noise_std)
        self._velocity_noise = np.array(c.velocity_noise_std)
        zeros = np.zeros(6)
        self._stiffness, self._damping, self._motor_inertia = zeros, zeros, zeros
        if c.compliance:
            # Motor side: reflected rotor inertia (Table 4.9); link side: the rest of the model.
            self._motor_inertia = (params.motor_inertia.copy() if self.true_model.terms.motor_inertia
                                   else np.zeros(6))
            if np.any(self._motor_inertia <= 0.0):
                raise PlantError("compliance needs a positive motor inertia on every joint")
            self._link_model = _link_model(self.true_model)
            self._stiffness = np.array(c.stiffness)
            link = np.diag(self._link_model.mass_matrix(np.zeros(6)))
            reduced = self._motor_inertia * link / (self._motor_inertia + link)
            self._damping = 2.0 * c.damping_ratio * np.sqrt(self._stiffness * reduced)
        self.substep_constants = SubstepConstants(
            np.array([c.compliance]), np.array([self._friction_on]), np.array([self._stick_velocity]),
            np.array([c.substep_tolerance]), np.array([c.substeps_min], dtype=np.int64),
            np.array([c.substeps_max], dtype=np.int64), self._rated_torque[None], self._velocity_limit[None],
            np.array([c.velocity_loop_kp]), np.array([c.velocity_loop_ki]), table.static_negative[None].copy(),
            table.static_positive[None].copy(), self._stiffness[None], self._damping[None],
            self._motor_inertia[None], *friction_segments(*_segment_points(table)))
        self._constants = self.substep_constants.as_tuple()
        # the rigid-body terms of a full model: the batch's compiled RNEA + CRBA, one row
        self._rigid_body = CompiledBatchRigidBody([self.true_model]) if self.true_model.terms.is_full else None
        # the state, (1, 6) arrays updated in place by substeps.integrate (N = 1)
        self._state = (*(np.zeros((1, 6)) for _ in range(6)), np.zeros((1, 6), dtype=bool))
        self._motor_q, self._motor_qd, self._link_q, self._link_qd, self._integral, self._applied, self._stuck = (
            self._state)
        self._substeps = np.zeros(1, dtype=np.int64)
        self._row = np.zeros(1, dtype=np.int64)
        self._counters = SubstepCounters.zeros(1)  # one step's, added to ``stats``
        self._scratch = RowScratch()
        # subtracted from the inertia's diagonal: the motor inertia on the motor side with compliance
        self._link_offset = self._motor_inertia.copy() if c.compliance else np.zeros(6)
        self.stats = PlantStats()
        self.time = 0.0
        self.reset(np.zeros(6))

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
        self._motor_q[0] = q0
        self._motor_qd[0] = np.clip(qd0, -self._velocity_limit, self._velocity_limit)
        self._link_q[0], self._link_qd[0] = self._motor_q[0], self._motor_qd[0]
        if self.config.compliance:
            link_q = q0.copy()
            for _ in range(3):  # fixed point; the deflection is ~1e-3 rad, converges at once
                link_q = q0 - self._link_model.gravity(link_q) / self._stiffness
            self._link_q[0] = link_q
        self._integral[0] = 0.0  # velocity-loop integrator, N m
        self._substeps[0] = self.config.substeps_min  # a reset plant integrates like a new one
        self._applied[0] = 0.0
        self._stuck[0] = False
        self._measurement = self._measure_now()

    @property
    def position(self) -> np.ndarray:
        """True motor-side joint position (6,) rad (equals the link position without compliance)."""
        return self._motor_q[0].copy()

    @property
    def velocity(self) -> np.ndarray:
        """True motor-side joint velocity (6,) rad/s."""
        return self._motor_qd[0].copy()

    @property
    def link_position(self) -> np.ndarray:
        """True link-side joint position (6,) rad (after the transmission spring)."""
        return self._link_q[0].copy()

    @property
    def link_velocity(self) -> np.ndarray:
        return self._link_qd[0].copy()

    @property
    def applied_torque(self) -> np.ndarray:
        """Joint torque (6,) N m the motors applied in the last sub-step (saturated, with noise)."""
        return self._applied[0].copy()

    @property
    def stuck(self) -> np.ndarray:
        """(6,) bool: joints held by stiction in the last sub-step."""
        return self._stuck[0].copy()

    def measure(self) -> ArmMeasurement:
        """The servo unit's report of the current state (the same until the next step/reset)."""
        m = self._measurement
        return ArmMeasurement(m.position.copy(), m.velocity.copy(), m.effort.copy())

    def _measure_now(self) -> ArmMeasurement:
        position = self._motor_q[0].copy()
        resolution = self.config.encoder_resolution
        if resolution > 0.0:
            position = np.rint(position / resolution) * resolution  # = np.round, without its wrapper
        velocity = self._velocity_noise * self._rng.standard_normal(6) + self._motor_qd[0]
        return ArmMeasurement(position, velocity, self._applied[0].copy())

    # -- stepping ------------------------------------------------------------------------------
    def step(self, command, base: BaseMotion | None = None, dt: float = 0.002) -> ArmMeasurement:
        """Integrate t -> t + dt [s] under ``command`` (an ``ArmCommand`` or a (6,) torque array,
        N m, held over the step) on ``base`` (the base motion at t; the step feels it at its
        midpoint, ``base.extrapolate(dt / 2)``; None = fixed level base). Returns ``measure()``.

        Torque commands saturate at the rated torque (App. D); velocity commands are clipped at
        the rated velocity (Table 8.2) and tracked by the servo's PI loop (data/plant.yaml). The
        sub-steps (C.1, C.2) are ``substeps.integrate``'s, the batch's own.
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
        velocity_mode = command.mode != "torque"
        limit = self._rated_velocity if velocity_mode else self._rated_torque
        if base is not None:
            # The base forcing of the whole step is taken at the step's midpoint (midpoint rule,
            # second order in dt): one extrapolation per step instead of one per sub-step.
            base = base.extrapolate(0.5 * dt)
        rigid_body = self._rigid_body
        if rigid_body is not None:
            status, saturated = self._step_compiled(rigid_body.arrays, command.value, velocity_mode, limit, base,
                                                    float(dt))
        else:
            status, saturated = self._step_ablated(command.value, velocity_mode, limit, base, float(dt))
        if not velocity_mode and saturated:
            self.stats.torque_saturations += 1
        if status == STATUS_SINGULAR:
            raise PlantError("singular inertia at the step's configuration")
        counters = self._counters
        s = self.stats
        s.stuck_substeps += int(counters.stuck_substeps[0])
        s.velocity_clamps += int(counters.velocity_clamps[0])
        s.substep_limit_hits += int(counters.substep_limit_hits[0])
        s.last_substeps = int(counters.last_substeps[0])
        s.steps += 1
        self.time += dt
        self._measurement = self._measure_now()
        return self.measure()

    def _step_compiled(self, arm: tuple[np.ndarray, ...], value: np.ndarray, velocity_mode: bool, limit: np.ndarray,
                       base: BaseMotion | None, dt: float) -> tuple[int, bool]:
        """The full model's step: ``substeps.step_row`` (saturation; the slow rigid-body terms of
        the step as ``_rigid_body_terms`` describes them, from the compiled RNEA + CRBA of
        ``arm``, the true model's ``CompiledBatchRigidBody.arrays``; their check; the sub-steps)
        in one compiled call."""
        x = self._scratch
        np.multiply(self._torque_noise, self._rng.standard_normal(6), out=x.noise[0])
        if base is None:
            x.moving[0] = False
        else:
            x.moving[0] = True
            x.rotation[0], x.ff_velocity[0], x.ff_acceleration[0] = (
                base.rotation_base_in_world, base.ff_velocity, base.ff_acceleration)
        status, saturated = step_row(velocity_mode, value, limit, dt, arm, self._link_offset,
                                     self._state, self._substeps, self._constants, self._counters, x)
        if status == STATUS_NOT_FINITE:
            self._terms_not_finite(x.midpoint[0], self._link_qd[0])
        return status, saturated

    def _step_ablated(self, value: np.ndarray, velocity_mode: bool, limit: np.ndarray, base: BaseMotion | None,
                      dt: float) -> tuple[int, bool]:
        """A model with terms switched off: its own rigid-body terms, then ``integrate``."""
        noise = self._torque_noise * self._rng.standard_normal(6)
        target = np.minimum(np.maximum(value, -limit), limit)  # (values are finite: ArmCommand checks)
        bias, inertia = self._rigid_body_terms(base, dt)
        self._counters.values.fill(0)
        status = integrate(self._row, np.array([velocity_mode]), target[None], noise[None], bias, inertia, dt,
                           self._state, self._substeps, self._constants, self._counters)
        return int(status[0]), bool((target != value).any())

    def _rigid_body_terms(self, base, dt) -> tuple:
        """The slow rigid-body terms of one step (multi-rate: they change little in 2 ms), at the
        step-midpoint configuration q + dt/2 q' and the step-start velocity q', on the midpoint
        base: (bias (1, 6) N m = PF + PV q' + C q' + g_p of eq. 7.32, inertia (1, 6, 6) kg m^2).
        The inertia is the link's Q(q) with compliance (the motor inertia sits on the motor side)
        and Q(q) + Q_M without. One RNEA + one CRBA: the model's own calls (an ablated model; the
        full model's are compiled into ``substeps.step_row``)."""
        q, v = self._link_q, self._link_qd  # (1, 6) (the motor's, for a rigid arm)
        midpoint = q + (0.5 * dt) * v
        b, a = self.true_model.rigid_body_terms(midpoint[0], v[0].copy(), base)
        bias, inertia = b[None], a[None]
        if not (np.isfinite(bias).all() and np.isfinite(inertia).all()):
            self._terms_not_finite(midpoint[0], v[0])
        inertia[0].flat[::7] -= self._link_offset  # Q(q) + Q_M - Q_M, the link side (zeros: rigid)
        return bias, inertia

    @staticmethod
    def _terms_not_finite(midpoint: np.ndarray, velocity: np.ndarray) -> None:
        raise PlantError(f"rigid-body terms not finite at q = {midpoint.tolist()}, qd = {velocity.tolist()} "
                         f"(state or base out of range)")


def _segment_points(table: FrictionTable) -> tuple[list[list[float]], list[list[float]]]:
    """Each joint's friction table (eq. 3.19) as sorted points (velocity rad/s, torque N m) with
    (0, 0) inserted (F(0) = 0, 4.3.2): the segments' ends, both end segments extended (the table's
    own extrapolation), so the values between and beyond are the table's
    (tests/pa10_sim/test_substep_scheme.py)."""
    velocities, torques = [], []
    for joint in table.joints:
        points = sorted(list(zip(joint.velocity.tolist(), joint.torque.tolist())) + [(0.0, 0.0)])
        velocities.append([p[0] for p in points])
        torques.append([p[1] for p in points])
    return velocities, torques
