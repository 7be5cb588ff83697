"""Every number of the PA10-6CE model in one place (data/pa10_parameters.yaml), checked on load.

``PA10Parameters.load()`` reads the shipped file; ``PA10Parameters.load(path)`` another file of the
same format; keyword overrides change single values (``payload_mass``, ``payload_com``,
``payload_inertia``, ``offset_x``, ``gravity``, ``friction_table``, ``motor_inertia``, ...).
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import yaml

from .errors import ParameterError

# libyaml's safe loader where PyYAML has it (as pa10_graph.YAML_LOADER, which this package
# does not depend on): the same documents, ~10x faster to read
YAML_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)

FORMAT = "pa10-parameters/1"
DATA_DIR = Path(__file__).parent / "data"
DEFAULT_FILE = DATA_DIR / "pa10_parameters.yaml"
JOINT_NAMES = ("S1", "S2", "E1", "E2", "W1", "W2")


@dataclass(frozen=True)
class LinkInertia:
    """One rigid link: mass (kg), centre of mass in DH frame i (m), inertia about the COM in frame i (kg m^2)."""

    mass: float
    com: np.ndarray
    inertia_com: np.ndarray

    def inertia_origin(self) -> np.ndarray:
        """Inertia tensor about the frame origin (parallel-axis theorem)."""
        c = self.com
        return self.inertia_com + self.mass * (c @ c * np.eye(3) - np.outer(c, c))


@dataclass(frozen=True)
class PA10Parameters:
    """The thesis' PA10-6CE model parameters (SI units, joint side; see the data file for sources).

    Attributes:
        joint_names: ('S1', 'S2', 'E1', 'E2', 'W1', 'W2'), Table 4.1.
        gravity: magnitude of gravity, m/s^2 (section 4.3.1).
        gear_ratio: k = 50, motor torque = joint torque / k.
        dh_theta_offset, dh_d, dh_a, dh_alpha: Table 4.4 (rad, m, m, rad).
        masses (6,), coms (6, 3) in DH frame i (Table 4.2); coms_geometric (Table 4.7);
        inertias_origin (6, 3, 3): eq. 4.4, about the frame-i origin.
        motor_inertia (6,): k^2 I_m reflected to the joint (Table 4.9), kg m^2.
        rated_torque (6,): joint side, N m (Table 4.8 numerators x k).
        velocity_limit (6,): rad/s (App. C.2); rated_velocity (6,): rad/s (Table 8.2).
        offset_x: rX of eq. 7.33, m (an assumption: the thesis gives no value).
        payload_mass, payload_com (frame 6), payload_inertia (about its COM): tool-flange payload.
        friction_table: path of the friction table file (eq. 3.19).
    """

    joint_names: tuple
    gravity: float
    gear_ratio: float
    dh_theta_offset: np.ndarray
    dh_d: np.ndarray
    dh_a: np.ndarray
    dh_alpha: np.ndarray
    masses: np.ndarray
    coms: np.ndarray
    coms_geometric: np.ndarray
    inertias_origin: np.ndarray
    motor_inertia: np.ndarray
    rated_torque_motor: np.ndarray
    velocity_limit: np.ndarray
    rated_velocity: np.ndarray
    offset_x: float
    payload_mass: float = 0.0
    payload_com: np.ndarray = field(default_factory=lambda: np.zeros(3))
    payload_inertia: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))
    friction_table: Path = DATA_DIR / "friction_default.yaml"
    source: str = str(DEFAULT_FILE)

    # -- derived -------------------------------------------------------------------------------
    @property
    def rated_torque(self) -> np.ndarray:
        """Rated joint torques, N m joint side: the saturation level of every command (App. D)."""
        return self.rated_torque_motor * self.gear_ratio

    def links(self) -> list[LinkInertia]:
        """The six rigid links as modelled, the payload merged into link 6.

        Inertia about the COM = I_origin(eq. 4.4) - m (|c47|^2 E - c47 c47^T), placed at the
        Table 4.2 centre: the reference sheet's one rigid body honouring both tables.
        """
        links = []
        for m, c, c47, i_origin in zip(self.masses, self.coms, self.coms_geometric, self.inertias_origin):
            i_com = i_origin - m * (c47 @ c47 * np.eye(3) - np.outer(c47, c47))
            links.append(LinkInertia(float(m), c.copy(), i_com))
        if self.payload_mass > 0.0:
            links[5] = _merge(links[5], LinkInertia(self.payload_mass, self.payload_com, self.payload_inertia))
        return links

    # -- loading -------------------------------------------------------------------------------
    @classmethod
    def load(cls, path=None, **overrides) -> PA10Parameters:
        """Read a parameter file (default: the shipped thesis values), apply overrides, check.

        Raises ParameterError naming the file and the offending field.
        """
        path = Path(path) if path is not None else DEFAULT_FILE
        try:
            doc = yaml.load(path.read_text(), Loader=YAML_LOADER)
        except (OSError, yaml.YAMLError) as error:
            raise ParameterError(f"parameters {path}: cannot read: {error}") from error
        if not isinstance(doc, dict) or doc.get("format") != FORMAT:
            raise ParameterError(f"parameters {path}: not a '{FORMAT}' file (missing or wrong 'format')")
        try:
            dh, links, payload = doc["dh"], doc["links"], doc.get("payload") or {}
            friction = Path(doc.get("friction_table", "friction_default.yaml"))
            params = cls(
                joint_names=tuple(doc["joint_names"]),
                gravity=float(doc["gravity"]),
                gear_ratio=float(doc["gear_ratio"]),
                dh_theta_offset=np.pi * _array(dh["theta_offset_over_pi"]),
                dh_d=_array(dh["d"]),
                dh_a=_array(dh["a"]),
                dh_alpha=np.pi * _array(dh["alpha_over_pi"]),
                masses=_array(links["mass"]),
                coms=_array(links["com"]),
                coms_geometric=_array(links["com_geometric"]),
                inertias_origin=_array(links["inertia_origin"]),
                motor_inertia=_array(doc["motor_inertia"]),
                rated_torque_motor=_array(doc["rated_torque_motor"]),
                velocity_limit=_array(doc["velocity_limit"]),
                rated_velocity=_array(doc["rated_velocity"]),
                offset_x=float(doc["offset_x"]),
                payload_mass=float(payload.get("mass", 0.0)),
                payload_com=_array(payload.get("com", [0.0, 0.0, 0.0])),
                payload_inertia=_inertia(payload.get("inertia_com", 0.0)),
                friction_table=friction if friction.is_absolute() else path.parent / friction,
                source=str(path),
            )
        except (KeyError, TypeError, ValueError) as error:
            raise ParameterError(f"parameters {path}: bad or missing field {error}") from error
        return params.with_overrides(**overrides) if overrides else params.checked()

    @classmethod
    def default(cls) -> PA10Parameters:
        return cls.load()

    def with_overrides(self, **overrides) -> PA10Parameters:
        """A copy with some values replaced (``payload_inertia`` may be a scalar: a sphere-like
        isotropic inertia), checked."""
        unknown = sorted(set(overrides) - set(self.__dataclass_fields__))
        if unknown:
            raise ParameterError(f"unknown parameter override(s) {unknown}; valid: {sorted(self.__dataclass_fields__)}")
        converted = {}
        for key, value in overrides.items():
            if key == "payload_inertia":
                value = _inertia(value)
            elif key == "friction_table":
                value = Path(value)
            elif key in ("joint_names",):
                value = tuple(value)
            elif isinstance(getattr(self, key), np.ndarray):
                value = _array(value)
            elif isinstance(getattr(self, key), float):
                value = float(value)
            converted[key] = value
        return replace(self, **converted).checked()

    def checked(self) -> PA10Parameters:
        """Return self after checking shapes, signs, finiteness and positive-definiteness."""
        where = self.source
        if self.joint_names != JOINT_NAMES:
            raise ParameterError(f"parameters {where}: joint_names must be {JOINT_NAMES}, got {self.joint_names}")
        shapes = {
            "dh_theta_offset": (6,), "dh_d": (6,), "dh_a": (6,), "dh_alpha": (6,), "masses": (6,),
            "coms": (6, 3), "coms_geometric": (6, 3), "inertias_origin": (6, 3, 3), "motor_inertia": (6,),
            "rated_torque_motor": (6,), "velocity_limit": (6,), "rated_velocity": (6,),
            "payload_com": (3,), "payload_inertia": (3, 3),
        }
        for name, shape in shapes.items():
            value = getattr(self, name)
            if value.shape != shape:
                raise ParameterError(f"parameters {where}: {name} must have shape {shape}, got {value.shape}")
            if not np.all(np.isfinite(value)):
                raise ParameterError(f"parameters {where}: {name} must be finite")
        for name in ("gravity", "gear_ratio", "offset_x", "payload_mass"):
            if not np.isfinite(getattr(self, name)):
                raise ParameterError(f"parameters {where}: {name} must be finite")
        if self.gravity < 0.0 or self.gear_ratio <= 0.0:
            raise ParameterError(f"parameters {where}: gravity must be >= 0 and gear_ratio > 0")
        for name in ("masses", "motor_inertia", "rated_torque_motor", "velocity_limit", "rated_velocity"):
            value = getattr(self, name)
            bad = [JOINT_NAMES[i] for i in np.flatnonzero(value <= 0.0 if name != "motor_inertia" else value < 0.0)]
            if bad:
                raise ParameterError(f"parameters {where}: {name} must be positive, not for {bad}: {value.tolist()}")
        if self.payload_mass < 0.0:
            raise ParameterError(f"parameters {where}: payload_mass must be >= 0, got {self.payload_mass}")
        for name, link in zip(JOINT_NAMES, self.links()):
            _check_inertia(f"parameters {where}: link {name} inertia about its COM", link.inertia_com)
        if self.payload_mass > 0.0 and np.any(self.payload_inertia):
            _check_inertia(f"parameters {where}: payload inertia", self.payload_inertia, allow_zero=True)
        return self


def _array(value) -> np.ndarray:
    return np.array(value, dtype=float)


def _inertia(value) -> np.ndarray:
    value = np.asarray(value, dtype=float)
    return value * np.eye(3) if value.ndim == 0 else value


def _check_inertia(what: str, inertia: np.ndarray, allow_zero: bool = False) -> None:
    if not np.allclose(inertia, inertia.T, atol=1e-12):
        raise ParameterError(f"{what} is not symmetric: {inertia.tolist()}")
    eig = np.linalg.eigvalsh(inertia)
    if eig.min() <= (-1e-12 if allow_zero else 0.0):
        raise ParameterError(f"{what} is not positive definite (eigenvalues {eig.round(6).tolist()})")
    # a physical body also satisfies the triangle inequality of its principal moments
    if eig[0] + eig[1] < eig[2] - 1e-9:
        raise ParameterError(f"{what} violates the triangle inequality (principal moments {eig.round(6).tolist()})")


def _merge(a: LinkInertia, b: LinkInertia) -> LinkInertia:
    """One rigid body from two expressed in the same frame."""
    mass = a.mass + b.mass
    com = (a.mass * a.com + b.mass * b.com) / mass
    inertia = np.zeros((3, 3))
    for body in (a, b):
        d = body.com - com
        inertia += body.inertia_com + body.mass * (d @ d * np.eye(3) - np.outer(d, d))
    return LinkInertia(mass, com, inertia)
