"""Every node schema of the workspace loads without rclpy, and their seeds share one range."""
from __future__ import annotations

from pathlib import Path

import pytest

from pa10_graph import SEED_MAX, SEED_MIN, ParameterSchema, SchemaError

pytestmark = pytest.mark.parallel

SRC = Path(__file__).resolve().parents[2] / "src"
SCHEMAS = sorted(SRC.glob("*/*/*.params.yaml"))


def test_the_node_schemas_are_found() -> None:
    names = {ParameterSchema.load(path).node for path in SCHEMAS}
    assert {"pa10_sim", "base_sensors", "cuesim_bridge", "cuesim_emulator"} <= names


@pytest.mark.parametrize("path", SCHEMAS, ids=lambda p: p.name)
def test_a_schema_validates_its_defaults_and_refuses_a_typo(path: Path) -> None:
    schema = ParameterSchema.load(path)
    assert schema.validate({}) == schema.defaults()
    assert "use_sim_time" in schema and all(spec.description for spec in schema)
    with pytest.raises(SchemaError, match="unknown parameter"):
        schema.validate({"no_such_parameter": 1})
    if "seed" in schema:
        assert schema["seed"].range == (SEED_MIN, SEED_MAX)
