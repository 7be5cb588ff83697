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
from dataclasses import dataclass, replace
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from pa10_dynamics import BaseMotion, FrictionTable, JointFriction, PA10Model
from pa10_dynamics.batch import CompiledBatchRigidBody
from pa10_graph import YAML_LOADER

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

EFFECTS = ("payload", "parameter_errors", "compliance", "torque_noise", "velocity_noise",
           "encoder_quantisation")


PLANT_FILE = "data/plant.yaml"


class PlantError(ValueError):
    """Any bad input or misuse of the pa10_sim library."""


def _parameter_bounds() -> dict[str, tuple[float, float]]:
    """The physical bounds of the per-joint plant parameters (data/plant.yaml ``bounds``): the
    one source of truth for PlantConfig's checks and `pa10 calibrate`'s search box."""
    doc = yaml.load(resources.files("pa10_sim").joinpath(PLANT_FILE).read_text(), Loader=YAML_LOADER)
    return {name: (float(low), float(high)) for name, (low, high) in doc["bounds"].items()}


PARAMETER_BOUNDS: dict[str, tuple[float, float]] = _parameter_bounds()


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
    link_mass_scale, friction_scale: true / model; joint_friction_scale (6,): per-joint factor on
    the friction table and static levels on top of friction_scale (lubrication, wear, seals);
    joint_static_scale (6,): per-joint factor on the static (breakaway) levels only, on top of both
    (``friction_scales`` and ``static_scales`` give the products; bounds in ``PARAMETER_BOUNDS``,
    from data/plant.yaml); compliance: spring-damper transmission on,
    stiffness (6,) N m/rad, damping_ratio; torque_noise_std (6,) N m; velocity_noise_std (6,) rad/s;
    encoder_resolution rad (0: exact positions); substeps_min, substeps_max, substep_tolerance
    (App. C.1); velocity_loop_kp (6,) N m s/rad, velocity_loop_ki (6,) N m/rad (PA10_vel servo).
    """

    payload_mass: float = 0.0
    payload_com: tuple = (0.0, 0.0, 0.0)
    payload_inertia: float = 0.0
    link_mass_scale: float = 1.0
    friction_scale: float = 1.0
    joint_friction_scale: tuple = (1.0,) * 6
    joint_static_scale: tuple = (1.0,) * 6
    compliance: bool = False
    stiffness: tuple = (5.0e4, 5.0e4, 2.5e4, 5.0e3, 2.5e3, 5.0e3)
    damping_ratio: float = 0.1
    torque_noise_std: tuple = (0.0,) * 6
    velocity_noise_std: tuple = (0.0,) * 6
    encoder_resolution: float = 0.0
    substeps_min: int = 2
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
                     "velocity_loop_ki", "joint_friction_scale", "joint_static_scale"):
            object.__setattr__(self, name, _nonnegative6(getattr(self, name), name))
        for name in ("joint_friction_scale", "joint_static_scale"):
            low, high = PARAMETER_BOUNDS[name]
            values = getattr(self, name)
            if not all(low <= x <= high for x in values):
                raise PlantError(f"{name} must lie in [{low:g}, {high:g}] (data/plant.yaml bounds) for "
                                 f"every joint, got {list(values)}")
        if any(k <= 0.0 for k in self.stiffness):
            raise PlantError(f"stiffness must be > 0 for every joint, got {self.stiffness}")
        if not (isinstance(self.substeps_min, int) and isinstance(self.substeps_max, int)
                and 1 <= self.substeps_min <= self.substeps_max):
            raise PlantError("substeps_min and substeps_max must be integers with "
                             f"1 <= min <= max, got {self.substeps_min}, {self.substeps_max}")

    @property
    def friction_scales(self) -> tuple:
        """(6,) true / model friction table and static levels per joint: friction_scale x
        joint_friction_scale."""
        return tuple(self.friction_scale * s for s in self.joint_friction_scale)

    @property
    def static_scales(self) -> tuple:
        """(6,) true / model static (breakaway) levels per joint: friction_scales x joint_static_scale."""
        return tuple(f * s for f, s in zip(self.friction_scales, self.joint_static_scale))

    @classmethod
    def load(cls, path=None) -> PlantConfig:
        """Every effect as data/plant.yaml (or the plant file ``path``, same layout; a calibrated
        plant of `pa10 calibrate` adds a ``provenance`` section) sets it. PlantError for an
        unreadable file, a missing field or a value outside its bounds."""
        if path is None:
            text = resources.files("pa10_sim").joinpath(PLANT_FILE).read_text()
        else:
            try:
                with open(path, encoding="utf-8") as stream:
                    text = stream.read()
            except (OSError, UnicodeDecodeError) as error:
                raise PlantError(f"plant file {path}: cannot read ({getattr(error, 'strerror', None) or error})") from None
        return cls.parse(text, "plant data file" if path is None else f"plant file {path}")

    @classmethod
    def parse(cls, text: str, where: str = "plant file") -> PlantConfig:
        """A plant of a plant file's text (data/plant.yaml's layout); PlantError naming ``where``."""
        try:
            doc = yaml.load(text, Loader=YAML_LOADER)
        except yaml.YAMLError as error:
            raise PlantError(f"{where}: not YAML ({str(error).splitlines()[0]})") from None
        if not isinstance(doc, dict):
            raise PlantError(f"{where}: not a plant file (expected the sections of pa10_sim/data/plant.yaml)")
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
                joint_friction_scale=tuple(errors.get("joint_friction_scale", (1.0,) * 6)),
                joint_static_scale=tuple(errors.get("joint_static_scale", (1.0,) * 6)),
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
        except (KeyError, TypeError, ValueError) as error:
            if isinstance(error, PlantError):
                raise PlantError(f"{where}: {error}") from None
            raise PlantError(f"{where}: bad or missing field {error}") from None

    def to_document(self) -> dict[str, Any]:
        """The plant's numbers in data/plant.yaml's layout. A plant file holds numbers, not switches:
        ``load`` turns compliance on, as for data/plant.yaml, so a config with every effect on reads
        back equal; effects are switched off by their users (``without``, ExperimentConfig's
        plant_effects, the sim node's plant.* parameters)."""
        def floats(values) -> list:
            return [float(x) for x in values]

        return {
            "integrator": {"substeps_min": self.substeps_min, "substeps_max": self.substeps_max,
                           "substep_tolerance": float(self.substep_tolerance)},
            "payload": {"mass": float(self.payload_mass), "com": floats(self.payload_com),
                        "inertia": float(self.payload_inertia)},
            "parameter_errors": {"link_mass_scale": float(self.link_mass_scale),
                                 "friction_scale": float(self.friction_scale),
                                 "joint_friction_scale": floats(self.joint_friction_scale),
                                 "joint_static_scale": floats(self.joint_static_scale)},
            "compliance": {"stiffness": floats(self.stiffness), "damping_ratio": float(self.damping_ratio)},
            "measurement": {"encoder_resolution": float(self.encoder_resolution),
                            "velocity_noise_std": floats(self.velocity_noise_std),
                            "torque_noise_std": floats(self.torque_noise_std)},
            "velocity_loop": {"kp": floats(self.velocity_loop_kp), "ki": floats(self.velocity_loop_ki)},
        }

    def save(self, path, header: str = "", provenance: dict[str, Any] | None = None) -> None:
        """Write a plant file (``load(path)`` reads it back): ``header`` as comment lines, then
        the layout of data/plant.yaml, then ``provenance`` (where the numbers came from)."""
        document = self.to_document()
        if provenance is not None:
            document["provenance"] = provenance
        comment = "".join(f"# {line}\n" if line else "#\n" for line in header.splitlines())
        with open(path, "w", encoding="utf-8") as stream:
            stream.write(comment + yaml.safe_dump(document, sort_keys=False, width=110, default_flow_style=None))

    @classmethod
    def default(cls) -> PlantConfig:
        """The documented default plant: every effect on (data/plant.yaml)."""
        return cls.load()

    @classmethod
    def clean(cls) -> PlantConfig:
        """Every effect off, the integrator and servo loop as in data/plant.yaml."""
        return cls.default().without(*EFFECTS)

    def without(self, *effects: str) -> PlantConfig:
        """A copy with the named effects (from ``EFFECTS``) switched off."""
        unknown = sorted(set(effects) - set(EFFECTS))
        if unknown:
            raise PlantError(f"unknown plant effect(s) {unknown}; valid: {list(EFFECTS)}")
        changes: dict[str, Any] = {}
        if "payload" in effects:
            changes.update(payload_mass=0.0)
        if "parameter_errors" in effects:
            changes.update(link_mass_scale=1.0, friction_scale=1.0, joint_friction_scale=(1.0,) * 6,
                           joint_static_scale=(1.0,) * 6)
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
            "parameter_errors": (self.link_mass_scale != 1.0 or self.friction_scales != (1.0,) * 6
                                 or self.joint_static_scale != (1.0,) * 6),
            "compliance": self.compliance,
            "torque_noise": any(self.torque_noise_std),
            "velocity_noise": any(self.velocity_noise_std),
            "encoder_quantisation": self.encoder_resolution > 0.0,
        }
        return tuple(name for name in EFFECTS if on[name])


# Named plants (``load_plant``): package data files of the layout of data/plant.yaml. "uncalibrated":
# the default before issue 12's calibration (per-joint friction factors 1); "torque_fit": fitted to
# the training angle and torque tables together (its file says how, and how it did held out).
PLANT_PRESETS: dict[str, str] = {"default": PLANT_FILE, "uncalibrated": "data/plant_uncalibrated.yaml",
                                 "torque_fit": "data/plant_torque_fit.yaml"}


def load_plant(spec: str | None = None) -> PlantConfig:
    """A plant by preset name (``PLANT_PRESETS``; None or "" = "default") or plant file path
    (data/plant.yaml's layout, e.g. written by `pa10 calibrate`). PlantError naming the file or
    the valid presets otherwise."""
    if not spec or spec == "default":
        return PlantConfig.default()
    if spec in PLANT_PRESETS:
        text = resources.files("pa10_sim").joinpath(PLANT_PRESETS[spec]).read_text()
        return PlantConfig.parse(text, f"plant preset {spec!r}")
    if not Path(spec).is_file():
        raise PlantError(f"plant {spec!r}: neither a preset ({', '.join(PLANT_PRESETS)}) nor a file")
    return PlantConfig.load(spec)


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
