"""Controller constants: the data file (thesis values) and validated overrides.

All gains are stored as the thesis prints them (Tables 5.1, 5.2 on the MOTOR torque scale,
Table 5.4 in acceleration units); `Controller` converts them to the joint scale with the gear
ratio of pa10_dynamics. Rated torques and velocities are not here: they come from
`model.params` (pa10_dynamics is their one source of truth).
"""
from __future__ import annotations

import dataclasses
import functools
from importlib import resources
from typing import Any

import numpy as np
import numpy.typing as npt
import yaml

from pa10_graph import YAML_LOADER

from . import _checks
from .errors import ControllerError

VELOCITY_FILTERS = ("none", "mean", "median", "mean_median")
MAX_FILTER_LENGTH = 20  # the C code's temp_buf[20] (Appendix D)


@functools.lru_cache(maxsize=1)
def load_data() -> dict[str, Any]:
    """The parsed data/controllers.yaml (cached; treat as read-only)."""
    text = resources.files(__package__).joinpath("data/controllers.yaml").read_text()
    data: dict[str, Any] = yaml.load(text, Loader=YAML_LOADER)
    return data


@dataclasses.dataclass(frozen=True)
class ControllerConfig:
    """Every tunable number of a control law; defaults = the thesis values of the data file.

    Field units: see data/controllers.yaml. `torque_limit_nm` None means the rated joint torques
    of the model (Appendix D saturation); `adaptation_start_mps2` None means (0, 0, -g).
    """

    kp_motor: npt.NDArray[np.float64]
    ki_motor: npt.NDArray[np.float64]
    kd_motor: npt.NDArray[np.float64]
    anti_windup: bool
    antiwindup_velocity_zone: float
    sliding_lambda: npt.NDArray[np.float64]
    sliding_phi: npt.NDArray[np.float64]
    sliding_k_motor: npt.NDArray[np.float64]
    lin_kp: npt.NDArray[np.float64]
    lin_kd: npt.NDArray[np.float64]
    adaptation_gain_motor: npt.NDArray[np.float64]
    adaptation_start_mps2: npt.NDArray[np.float64] | None
    skip_adaptation_when_saturated: bool
    velocity_filter: str
    velocity_filter_length: int
    pushback: bool
    pushback_upper_rad: npt.NDArray[np.float64]
    pushback_lower_rad: npt.NDArray[np.float64]
    velocity_limit_scale: float
    torque_limit_nm: npt.NDArray[np.float64] | None
    control_period_s: float

    @classmethod
    def names(cls) -> tuple[str, ...]:
        """The accepted parameter names (keyword arguments of `make_controller`)."""
        return tuple(field.name for field in dataclasses.fields(cls))

    @classmethod
    def defaults(cls) -> ControllerConfig:
        """The thesis values, from the data file (built once: the config is frozen, its arrays
        read-only, and a campaign asks for it several times per run)."""
        return _defaults()

    @classmethod
    def _from_data(cls) -> ControllerConfig:
        d = load_data()
        return cls.create(
            kp_motor=d["pid"]["kp_motor"], ki_motor=d["pid"]["ki_motor"],
            kd_motor=d["pid"]["kd_motor"], anti_windup=d["pid"]["anti_windup"],
            antiwindup_velocity_zone=d["pid"]["antiwindup_velocity_zone"],
            sliding_lambda=d["sliding"]["lambda_per_s"], sliding_phi=d["sliding"]["phi_radps"],
            sliding_k_motor=d["sliding"]["k_motor"],
            lin_kp=d["linearisation"]["kp_per_s2"], lin_kd=d["linearisation"]["kd_per_s"],
            adaptation_gain_motor=d["adaptive_gravity"]["gain_motor"],
            adaptation_start_mps2=d["adaptive_gravity"]["start_mps2"],
            skip_adaptation_when_saturated=d["adaptive_gravity"]["skip_when_saturated"],
            velocity_filter=d["velocity_filter"]["type"],
            velocity_filter_length=d["velocity_filter"]["length"],
            pushback=d["pushback"]["enabled"], pushback_upper_rad=d["pushback"]["upper_rad"],
            pushback_lower_rad=d["pushback"]["lower_rad"],
            velocity_limit_scale=d["pa10_vel"]["velocity_limit_scale"],
            torque_limit_nm=None, control_period_s=d["control_period_s"])

    @classmethod
    def create(cls, **values: Any) -> ControllerConfig:
        """Validate every field (shape, finiteness, range) and build the config."""
        v = dict(values)
        pos6 = ("kp_motor", "kd_motor", "sliding_lambda", "sliding_phi", "sliding_k_motor",
                "lin_kp", "lin_kd")
        for name in pos6:
            v[name] = _checks.vector(name, v[name], 6, positive=True)
        v["ki_motor"] = _checks.vector("ki_motor", v["ki_motor"], 6, nonnegative=True)
        for name in ("pushback_upper_rad", "pushback_lower_rad"):
            v[name] = _checks.vector(name, v[name], 6)
        if not np.all(v["pushback_lower_rad"] < v["pushback_upper_rad"]):
            raise ControllerError("pushback_lower_rad must be below pushback_upper_rad per joint")
        v["adaptation_gain_motor"] = _checks.vector(
            "adaptation_gain_motor", v["adaptation_gain_motor"], 3, nonnegative=True)
        if v["adaptation_start_mps2"] is not None:
            v["adaptation_start_mps2"] = _checks.vector(
                "adaptation_start_mps2", v["adaptation_start_mps2"], 3)
        if v["torque_limit_nm"] is not None:
            v["torque_limit_nm"] = _checks.vector(
                "torque_limit_nm", v["torque_limit_nm"], 6, positive=True)
        v["antiwindup_velocity_zone"] = _checks.scalar(
            "antiwindup_velocity_zone", v["antiwindup_velocity_zone"], minimum=0.0)
        v["velocity_limit_scale"] = _checks.scalar("velocity_limit_scale", v["velocity_limit_scale"],
                                              minimum=0.0, maximum=2.0)
        v["control_period_s"] = _checks.scalar("control_period_s", v["control_period_s"],
                                               minimum=1e-5, maximum=1.0)
        for name in ("anti_windup", "skip_adaptation_when_saturated", "pushback"):
            if not isinstance(v[name], (bool, np.bool_)):
                raise ControllerError(f"{name}: expected true or false, got {v[name]!r}")
            v[name] = bool(v[name])
        if v["velocity_filter"] not in VELOCITY_FILTERS:
            raise ControllerError(f"velocity_filter: unknown {v['velocity_filter']!r}; "
                                  f"valid: {', '.join(VELOCITY_FILTERS)}")
        length = v["velocity_filter_length"]
        if isinstance(length, bool) or int(length) != length or not 1 <= length <= MAX_FILTER_LENGTH:
            raise ControllerError(f"velocity_filter_length: expected an integer in "
                                  f"1..{MAX_FILTER_LENGTH}, got {length!r}")
        v["velocity_filter_length"] = int(length)
        for array_value in v.values():
            if isinstance(array_value, np.ndarray):
                array_value.setflags(write=False)
        return cls(**v)

    def replace(self, **overrides: Any) -> ControllerConfig:
        """A new validated config with some fields changed; unknown names raise (no change: this
        config, which is frozen)."""
        if not overrides:
            return self
        unknown = sorted(set(overrides) - set(self.names()))
        if unknown:
            raise ControllerError(f"unknown controller parameter(s) {unknown}; "
                                  f"valid: {', '.join(self.names())}")
        values = {name: getattr(self, name) for name in self.names()}
        values.update(overrides)
        return self.create(**values)


@functools.cache
def _defaults() -> ControllerConfig:
    return ControllerConfig._from_data()
