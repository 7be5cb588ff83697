"""Parameter schemas: one YAML per node, next to the node module, from which the node declares its
parameters (``pa10_ros.declare_from_schema``) and anyone validates values (the launcher, the
in-process lab, tests) without rclpy.

The YAML, in the style of generate_parameter_library (one top-level key, the node's name; one
entry per parameter, dotted names allowed)::

    pa10_sim:
      period:
        type: double            # bool, int, double, string, bool_array, int_array, double_array, string_array
        default_value: 0.002
        unit: s                 # optional ('' = none)
        range: [1.0e-4, 0.1]    # optional, inclusive; for arrays it bounds every element
        one_of: [a, b]          # optional (strings and string arrays): the allowed values
        length: 6               # optional (arrays): exact length
        not_empty: true         # optional (strings, arrays)
        read_only: true         # optional, default true: settable only at start-up
        description: control period
        source: thesis 5.2      # optional: where the number comes from

Validation (``ParameterSchema.validate``): unknown keys refused, types checked (an int is accepted
for a double, a bool never for a number), doubles finite, ranges / choices / lengths enforced; every
refusal is a ``SchemaError`` whose ``key`` names the parameter.
"""
from __future__ import annotations

import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from .errors import SchemaError

# libyaml's safe loader where PyYAML was built with it: the same documents, ~10x faster to read
# (the Python one cost every node process 0.1-1 s of start-up). The loader of the project's data
# files from layer 2 up (pa10_graph.YAML_LOADER); pa10_dynamics (below pa10_graph) and pa10_bags'
# light modules (the graph watch's: pa10_graph would load numpy) state it once each too.
YAML_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)

SCALAR_TYPES = ("bool", "int", "double", "string")
ARRAY_TYPES = ("bool_array", "int_array", "double_array", "string_array")
TYPES = SCALAR_TYPES + ARRAY_TYPES
_FIELDS = {"type", "default_value", "unit", "range", "one_of", "length", "not_empty", "read_only",
           "description", "source"}

Value = bool | int | float | str | list[bool] | list[int] | list[float] | list[str]


def _element(key: str, kind: str, value: Any) -> bool | int | float | str:
    """One scalar of ``kind`` ('bool', 'int', 'double', 'string'), typed; SchemaError otherwise."""
    if kind == "bool":
        if isinstance(value, bool):
            return value
    elif kind == "int":
        if isinstance(value, int) and not isinstance(value, bool):
            return int(value)
    elif kind == "double":
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            number = float(value)
            if not math.isfinite(number):
                raise SchemaError(key, f"must be finite, got {value!r}")
            return number
    elif isinstance(value, str):
        return value
    raise SchemaError(key, f"must be of type {kind}, got {value!r} ({type(value).__name__})")


@dataclass(frozen=True)
class ParameterSpec:
    """One parameter of a schema (see the module docstring for the fields)."""

    name: str
    type: str
    default: Value
    description: str
    unit: str = ""
    range: tuple[float, float] | None = None
    one_of: tuple[str, ...] | None = None
    length: int | None = None
    not_empty: bool = False
    read_only: bool = True
    source: str = ""

    @property
    def is_array(self) -> bool:
        return self.type in ARRAY_TYPES

    @property
    def element_type(self) -> str:
        return self.type.removesuffix("_array")

    def check(self, value: Any) -> Value:
        """The typed value (lists for arrays); SchemaError naming this parameter otherwise."""
        key = self.name
        if self.is_array:
            if isinstance(value, (str, bytes, Mapping)) or not hasattr(value, "__iter__"):
                raise SchemaError(key, f"must be a list of {self.element_type}, got {value!r}")
            items = [_element(key, self.element_type, v) for v in value]
            if self.length is not None and len(items) != self.length:
                raise SchemaError(key, f"must have {self.length} elements, got {len(items)}")
            if self.not_empty and not items:
                raise SchemaError(key, "must not be empty")
            for item in items:
                self._check_scalar(item)
            return items  # type: ignore[return-value]
        item = _element(key, self.type, value)
        if self.not_empty and item == "":
            raise SchemaError(key, "must not be empty")
        self._check_scalar(item)
        return item

    def _check_scalar(self, item: bool | int | float | str) -> None:
        if self.range is not None and not isinstance(item, (bool, str)):
            low, high = self.range
            if not low <= item <= high:
                raise SchemaError(self.name, f"{item!r} outside [{low}, {high}]" + (f" {self.unit}" if self.unit else ""))
        if self.one_of is not None and item not in self.one_of:
            raise SchemaError(self.name, f"{item!r} is not one of {', '.join(map(str, self.one_of))}")

    def summary(self) -> str:
        """One line for a ROS parameter description: description [unit]; range; choices; source."""
        parts = [self.description + (f" [{self.unit}]" if self.unit else "")]
        if self.range is not None:
            parts.append(f"range [{self.range[0]}, {self.range[1]}]")
        if self.one_of is not None:
            parts.append("one of: " + ", ".join(map(str, self.one_of)))
        if self.length is not None:
            parts.append(f"{self.length} elements")
        if self.source:
            parts.append(f"source: {self.source}")
        return "; ".join(parts)

    @classmethod
    def from_mapping(cls, name: str, entry: Mapping[str, Any]) -> ParameterSpec:
        """The spec of one YAML entry; SchemaError naming it if the entry itself is malformed."""
        if not isinstance(entry, Mapping):
            raise SchemaError(name, "schema entry must be a mapping")
        unknown = set(entry) - _FIELDS
        if unknown:
            raise SchemaError(name, f"unknown schema fields {sorted(unknown)}; known: {sorted(_FIELDS)}")
        kind = entry.get("type")
        if kind not in TYPES:
            raise SchemaError(name, f"type must be one of {', '.join(TYPES)}, got {kind!r}")
        if "default_value" not in entry or not entry.get("description"):
            raise SchemaError(name, "schema entry needs default_value and description")
        bounds = entry.get("range")
        if bounds is not None and (not isinstance(bounds, list) or len(bounds) != 2 or not all(
                isinstance(b, (int, float)) and not isinstance(b, bool) for b in bounds) or not bounds[0] <= bounds[1]):
            raise SchemaError(name, f"range must be [low, high], got {bounds!r}")
        one_of = entry.get("one_of")
        spec = cls(name=name, type=kind, default=entry["default_value"], description=str(entry["description"]),
                   unit=str(entry.get("unit", "")), range=tuple(bounds) if bounds is not None else None,
                   one_of=tuple(one_of) if one_of is not None else None, length=entry.get("length"),
                   not_empty=bool(entry.get("not_empty", False)), read_only=bool(entry.get("read_only", True)),
                   source=str(entry.get("source", "")))
        # the default must pass its own checks (stored typed: 1 -> 1.0 for a double)
        object.__setattr__(spec, "default", spec.check(spec.default))
        return spec


class ParameterSchema:
    """The parameters of one node: ``load(path)``, ``validate(values)``, iteration over specs."""

    def __init__(self, node: str, specs: Mapping[str, ParameterSpec], path: Path | None = None) -> None:
        self.node = node
        self.specs: dict[str, ParameterSpec] = dict(specs)
        self.path = path

    @classmethod
    def load(cls, path: str | Path) -> ParameterSchema:
        """Read a schema YAML (module docstring); SchemaError if it is malformed."""
        path = Path(path)
        try:
            document = yaml.load(path.read_text(), Loader=YAML_LOADER)
        except (OSError, yaml.YAMLError) as error:
            raise SchemaError("", f"cannot read parameter schema {path}: {error}") from error
        if not isinstance(document, Mapping) or len(document) != 1:
            raise SchemaError("", f"{path}: a schema has one top-level key, the node name")
        ((node, entries),) = document.items()
        return cls.from_mapping(str(node), entries, path)

    @classmethod
    def from_mapping(cls, node: str, entries: Mapping[str, Any], path: Path | None = None) -> ParameterSchema:
        if not isinstance(entries, Mapping) or not entries:
            raise SchemaError("", f"schema of {node}: parameters must be a non-empty mapping")
        return cls(node, {str(name): ParameterSpec.from_mapping(str(name), entry)
                          for name, entry in entries.items()}, path)

    def __iter__(self) -> Iterator[ParameterSpec]:
        return iter(self.specs.values())

    def __contains__(self, name: object) -> bool:
        return name in self.specs

    def __getitem__(self, name: str) -> ParameterSpec:
        try:
            return self.specs[name]
        except KeyError:
            raise self.unknown(name) from None

    def __len__(self) -> int:
        return len(self.specs)

    def names(self) -> list[str]:
        return list(self.specs)

    def unknown(self, name: str) -> SchemaError:
        """The error for a key the schema does not have (lists the known ones)."""
        return SchemaError(name, f"unknown parameter of {self.node}; known: {', '.join(self.specs)}")

    def defaults(self) -> dict[str, Value]:
        return {name: spec.default for name, spec in self.specs.items()}

    def check(self, name: str, value: Any) -> Value:
        """One typed value; SchemaError naming ``name`` if unknown or refused."""
        return self[name].check(value)

    def validate(self, values: Mapping[str, Any]) -> dict[str, Value]:
        """Every parameter, typed: the defaults overridden by ``values``. SchemaError naming the
        first key that is unknown or refused."""
        result = self.defaults()
        for name, value in values.items():
            result[name] = self.check(name, value)
        return result
