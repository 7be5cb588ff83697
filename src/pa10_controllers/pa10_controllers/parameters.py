"""The controller node's parameters without ROS: its schema (data/pa10_controller.yaml) and the
`LoopSettings` a set of parameter values stands for. The node, the launcher and the in-process
lab validate with the same schema and build the same loop."""
from __future__ import annotations

import functools
from collections.abc import Mapping
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any

from pa10_graph import ParameterSchema, SchemaError

from .config import ControllerConfig
from .errors import ControllerError
from .loop import LoopSettings
from .registry import make_controller

if TYPE_CHECKING:
    from pa10_dynamics import PA10Model

NODE_NAME = "pa10_controller"
SCHEMA_PATH = Path(str(resources.files(__package__).joinpath("data/pa10_controller.yaml")))
# node parameters that are ControllerConfig fields (the same names); control_period_s is not one
LAW_PARAMETERS = tuple(name for name in ControllerConfig.names() if name != "control_period_s")
LOOP_PARAMETERS = ("controller", "trajectory", "trajectory_joint", "trajectory_origin", "ramp_time_s",
                   "safe_command", "state_timeout_s", "sensor_timeout_s", "switch_blend_time_s", "imu_pairing")
# changeable at run time without a law switch
DYNAMIC_LOOP_PARAMETERS = ("safe_command", "state_timeout_s", "sensor_timeout_s", "switch_blend_time_s",
                           "imu_pairing")


@functools.lru_cache(maxsize=1)
def schema() -> ParameterSchema:
    """The parameter schema of the controller node (cached)."""
    return ParameterSchema.load(SCHEMA_PATH)


def law_params(values: Mapping[str, Any]) -> dict[str, Any]:
    """The ControllerConfig overrides of a complete set of typed parameter values."""
    return {name: values[name] for name in LAW_PARAMETERS}


def settings(values: Mapping[str, Any], model: PA10Model | None = None) -> LoopSettings:
    """The LoopSettings of parameter values (missing ones at their defaults); ControllerError
    naming the parameter for a value the schema or the library refuses (the law is built once
    on `model`, default the thesis model, so that every check runs: e.g. limits vs rated torque)."""
    try:
        typed = schema().validate(values)
    except SchemaError as error:
        raise ControllerError(str(error)) from error
    loop_values: dict[str, Any] = {name: typed[name] for name in LOOP_PARAMETERS}
    result = LoopSettings(**loop_values, law_params=law_params(typed), sim_time=bool(typed["use_sim_time"])).validated()
    make_controller(result.controller, model, None, **dict(result.law_params))
    return result
