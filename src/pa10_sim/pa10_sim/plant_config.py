"""The simulated plant's configuration (data/plant.yaml): how the true PA10-6CE differs from the
controllers' model, in documented, switchable effects, and how it is integrated; named plants
(``PLANT_PRESETS``, ``load_plant``). The plant itself, which this configures, is
``pa10_sim.plant.ArmPlant``; this module loads no model and no compiled code, so an experiment's
configuration is checked (``pa10 experiment``, the launch files) without them.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from pa10_graph import YAML_LOADER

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
