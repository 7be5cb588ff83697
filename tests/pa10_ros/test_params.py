"""declare_from_schema: descriptors from the schema, start-up and run-time validation."""
from __future__ import annotations

import math
import sys
from pathlib import Path

import pytest
import rclpy
from rcl_interfaces.msg import ParameterType
from rclpy.parameter import Parameter

from pa10_graph import SchemaError

sys.path.insert(0, str(Path(__file__).parent))
from demo_node import DemoNode


def test_descriptors_carry_type_unit_range_and_read_only(context: rclpy.Context) -> None:
    node = DemoNode(context=context)
    try:
        assert node.values == {"use_sim_time": False, "gain": 1.0, "mode": "a", "count": 3, "q0": [0.0, 0.0],
                               "ticks": 0, "exit_code": 0, "start_delay_s": 0.0}
        gain = node.describe_parameter("gain")
        assert gain.type == ParameterType.PARAMETER_DOUBLE and not gain.read_only
        assert "[N m/rad]" in gain.description and gain.floating_point_range[0].to_value == 100.0
        count = node.describe_parameter("count")
        assert count.read_only and count.integer_range[0].from_value == 1
        assert "one of: a, b" in node.describe_parameter("mode").additional_constraints
    finally:
        node.destroy_node()


def test_run_time_refusals_leave_the_value_untouched(context: rclpy.Context) -> None:
    node = DemoNode(context=context)
    try:
        for name, value in (("gain", math.nan), ("gain", 1e3), ("mode", "c"), ("count", 5),
                            ("use_sim_time", True)):
            before = node.get_parameter(name).value
            result = node.set_parameters([Parameter(name, value=value)])[0]
            assert not result.successful, (name, value)
            assert node.get_parameter(name).value == before
        assert node.set_parameters([Parameter("gain", value=7.5)])[0].successful
        assert node.get_parameter("gain").value == 7.5
    finally:
        node.destroy_node()


@pytest.mark.parametrize("name, value", [("gain", -1.0), ("mode", "z"), ("q0", [0.0, 0.0, 0.0]),
                                         ("count", 0), ("q0", [0.0, math.inf])])
def test_start_up_refusals(context: rclpy.Context, name: str, value: object) -> None:
    with pytest.raises(rclpy.exceptions.InvalidParameterValueException):
        DemoNode(context=context, parameter_overrides=[Parameter(name, value=value)])


def test_an_unknown_override_is_refused_naming_it(context: rclpy.Context) -> None:
    with pytest.raises(SchemaError, match="gian: unknown parameter of demo_node; known: use_sim_time, gain"):
        DemoNode(context=context, parameter_overrides=[Parameter("gian", value=2.0)])
