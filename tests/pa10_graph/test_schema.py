"""ParameterSchema: load, typed validation, refusals naming the key."""
from __future__ import annotations

import math
from pathlib import Path

import pytest

from pa10_graph import ParameterSchema, SchemaError

pytestmark = pytest.mark.parallel

YAML = """
demo_node:
  mode:
    type: string
    default_value: lockstep
    one_of: [lockstep, realtime]
    description: scheduling
  period:
    type: double
    default_value: 0.002
    unit: s
    range: [1.0e-4, 0.1]
    description: control period
    source: thesis 5.2
  seed:
    type: int
    default_value: 0
    range: [0, 2147483647]
    description: seed
  gain:
    type: double
    default_value: 1
    read_only: false
    description: a gain
  q0:
    type: double_array
    default_value: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    length: 6
    unit: rad
    description: initial position
  plant.clean:
    type: bool
    default_value: false
    description: all effects off
  topic:
    type: string
    default_value: /platform/motion
    not_empty: true
    description: a topic
"""


@pytest.fixture
def schema(tmp_path: Path) -> ParameterSchema:
    path = tmp_path / "demo.yaml"
    path.write_text(YAML)
    return ParameterSchema.load(path)


def test_load_gives_typed_specs(schema: ParameterSchema) -> None:
    assert schema.node == "demo_node" and len(schema) == 7
    assert schema["gain"].default == 1.0 and isinstance(schema["gain"].default, float)
    assert schema["period"].unit == "s" and schema["period"].source == "thesis 5.2"
    assert schema["period"].read_only and not schema["gain"].read_only
    assert "range [0.0001, 0.1]" in schema["period"].summary() and "[s]" in schema["period"].summary()
    assert schema.defaults()["q0"] == [0.0] * 6


def test_validate_returns_typed_values_with_defaults(schema: ParameterSchema) -> None:
    values = schema.validate({"period": 0.001, "gain": 3, "q0": (1, 2, 3, 4, 5, 6)})
    assert values["period"] == 0.001 and values["gain"] == 3.0 and isinstance(values["gain"], float)
    assert values["q0"] == [1.0, 2.0, 3.0, 4.0, 5.0, 6.0] and values["mode"] == "lockstep"


@pytest.mark.parametrize("key, value, text", [
    ("perod", 0.002, "unknown parameter"),
    ("period", 1.0, "outside"),
    ("period", math.nan, "finite"),
    ("period", math.inf, "finite"),
    ("period", "fast", "type double"),
    ("period", True, "type double"),
    ("seed", -1, "outside"),
    ("seed", 2**31, "outside"),
    ("seed", 1.5, "type int"),
    ("mode", "turbo", "not one of"),
    ("q0", [0.0] * 5, "6 elements"),
    ("q0", [0.0] * 5 + [math.nan], "finite"),
    ("q0", "abc", "list of double"),
    ("plant.clean", 1, "type bool"),
    ("topic", "", "empty"),
])
def test_refusals_name_the_key(schema: ParameterSchema, key: str, value: object, text: str) -> None:
    with pytest.raises(SchemaError, match=text) as info:
        schema.validate({key: value})
    assert info.value.key == key and str(info.value).startswith(key)


def test_unknown_key_lists_the_known_ones(schema: ParameterSchema) -> None:
    with pytest.raises(SchemaError, match="known: mode, period"):
        schema.validate({"mod": "lockstep"})


@pytest.mark.parametrize("text, match", [
    ("a: {x: {type: float, default_value: 1, description: d}}", "type must be"),
    ("a: {x: {type: int, description: d}}", "default_value"),
    ("a: {x: {type: int, default_value: 5, range: [0, 3], description: d}}", "outside"),
    ("a: {x: {type: int, default_value: 1, colour: red, description: d}}", "unknown schema fields"),
    ("a: {}\nb: {}", "one top-level key"),
    ("a: [", "cannot read"),
])
def test_malformed_schemas_are_refused(tmp_path: Path, text: str, match: str) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(SchemaError, match=match):
        ParameterSchema.load(path)


def test_missing_file_is_one_clear_error(tmp_path: Path) -> None:
    with pytest.raises(SchemaError, match="cannot read parameter schema"):
        ParameterSchema.load(tmp_path / "nope.yaml")


def test_a_range_that_yaml_reads_as_text_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text("a: {x: {type: double, default_value: 1.0, range: [0.0, 1.0e6], description: d}}")
    with pytest.raises(SchemaError, match="range must be"):  # PyYAML reads 1.0e6 as a string: write 1.0e+6
        ParameterSchema.load(path)
