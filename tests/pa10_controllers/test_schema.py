"""The controller node's parameter schema (data/pa10_controller.yaml): defaults equal to the
library's thesis values, absurd finite values refused, and the loop settings it stands for."""
from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import pa10_controllers as pc
from pa10_controllers import parameters
from pa10_graph import SchemaError

pytestmark = pytest.mark.parallel


def test_the_law_defaults_are_the_data_files_and_the_models(model: Any) -> None:
    defaults = parameters.schema().defaults()
    config = pc.ControllerConfig.defaults()
    for name in parameters.LAW_PARAMETERS:
        value = getattr(config, name)
        if name == "torque_limit_nm":
            value = model.params.rated_torque
        if name == "adaptation_start_mps2":
            value = [0.0, 0.0, -model.params.gravity]
        if isinstance(value, np.ndarray) or isinstance(value, list):
            np.testing.assert_allclose(defaults[name], value, rtol=1e-15, err_msg=name)
        else:
            assert defaults[name] == value, name
    data = pc.load_data()
    assert defaults["ramp_time_s"] == data["trajectories"]["ramp_time_s"]
    assert defaults["switch_blend_time_s"] == data["switching"]["blend_time_s"]
    assert defaults["trajectory_joint"] == data["trajectories"]["asinestep_joint"]
    assert tuple(parameters.schema()["trajectory"].one_of or ()) == pc.trajectory_names()
    assert parameters.schema()["use_sim_time"].read_only


def test_the_default_parameters_build_the_default_law_with_its_exact_numbers(model: Any) -> None:
    settings = parameters.settings({})
    law = pc.make_controller(settings.controller, model, pc.make_trajectory("sine"), **dict(settings.law_params))
    plain = pc.make_controller("grv_PD", model, pc.make_trajectory("sine"))
    assert law.torque_limit_nm.tolist() == plain.torque_limit_nm.tolist()   # 232.0 in the file = rated
    q = np.array([0.3, 0.9, 1.2, 0.0, 0.3, 0.0])
    assert law.compute(2.0, q, np.zeros(6)).torque_nm.tolist() == plain.compute(2.0, q, np.zeros(6)).torque_nm.tolist()


@pytest.mark.parametrize("name, value", [
    ("kp_motor", [1e300] * 6), ("kd_motor", [1e5] * 6), ("adaptation_gain_motor", [1e300] * 3),
    ("sliding_phi", [0.0] * 6), ("lin_kp", [-1.0] * 6), ("velocity_limit_scale", 1e300),
    ("adaptation_start_mps2", [0.0, 0.0, -1e6]), ("kp_motor", [1.0] * 5), ("state_timeout_s", 0.0),
    ("velocity_filter_length", 50), ("trajectory", "circle"), ("no_such_parameter", 1.0),
])
def test_absurd_values_are_refused_naming_the_parameter(name: str, value: Any) -> None:
    with pytest.raises(SchemaError, match=name):
        parameters.schema().validate({name: value})
    with pytest.raises(pc.ControllerError, match=name):
        parameters.settings({name: value})


def test_the_library_checks_what_the_schema_cannot() -> None:
    with pytest.raises(pc.ControllerError, match="rated"):
        parameters.settings({"torque_limit_nm": [500.0] * 6})
    with pytest.raises(pc.ControllerError, match="valid: PD"):
        parameters.settings({"controller": "nope"})
    with pytest.raises(pc.ControllerError, match="kd_motor"):
        parameters.settings({"kd_motor": [1.0] * 5 + [0.0]})
    assert parameters.settings({"controller": "Slotine-Li", "use_sim_time": True}).controller == "S-L_FULL"
