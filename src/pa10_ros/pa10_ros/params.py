"""Parameters of a node declared from its schema (``pa10_graph.ParameterSchema``).

``declare_from_schema(node, schema)``:
1. registers an on-set-parameters callback FIRST, so that a value given at start-up (a params file,
   ``-p``, ``parameter_overrides``) is validated as it is declared; at run time it refuses
   (``SetParametersResult(successful=False)``, the value left untouched) anything the schema refuses,
   and any change of a read-only schema parameter that rclpy declared itself (``use_sim_time``);
2. declares every schema parameter with a ``ParameterDescriptor``: type, description with unit,
   range, choices and thesis source, ``read_only``, and a ``FloatingPointRange`` / ``IntegerRange``
   for scalar numbers with a range;
3. refuses start-up overrides whose name the schema does not have (a typo in a params file):
   ``SchemaError`` naming the key and the known names;
4. returns ``{name: typed value}`` of every schema parameter.
"""
from __future__ import annotations

from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType, SetParametersResult
from rclpy.exceptions import ParameterUninitializedException
from rclpy.node import Node
from rclpy.parameter import Parameter

from pa10_graph import ParameterSchema, ParameterSpec, SchemaError

_ROS_TYPES = {
    "bool": ParameterType.PARAMETER_BOOL,
    "int": ParameterType.PARAMETER_INTEGER,
    "double": ParameterType.PARAMETER_DOUBLE,
    "string": ParameterType.PARAMETER_STRING,
    "bool_array": ParameterType.PARAMETER_BOOL_ARRAY,
    "int_array": ParameterType.PARAMETER_INTEGER_ARRAY,
    "double_array": ParameterType.PARAMETER_DOUBLE_ARRAY,
    "string_array": ParameterType.PARAMETER_STRING_ARRAY,
}
# Parameters rclpy or rclpy's QoS machinery may hold without a schema entry.
_ROS_OWN_PREFIXES = ("qos_overrides.",)
_ROS_OWN = ("use_sim_time", "start_type_description_service")


def descriptor(spec: ParameterSpec) -> ParameterDescriptor:
    """The ROS descriptor of one schema parameter."""
    result = ParameterDescriptor(name=spec.name, type=_ROS_TYPES[spec.type], description=spec.summary(),
                                 read_only=spec.read_only)
    if spec.range is not None and spec.type == "double":
        result.floating_point_range = [FloatingPointRange(from_value=float(spec.range[0]),
                                                          to_value=float(spec.range[1]), step=0.0)]
    elif spec.range is not None and spec.type == "int":
        result.integer_range = [IntegerRange(from_value=int(spec.range[0]), to_value=int(spec.range[1]), step=1)]
    constraints = [part for part in spec.summary().split("; ")[1:] if not part.startswith("source:")]
    result.additional_constraints = "; ".join(constraints)
    return result


class SchemaParameters:
    """The on-set callback of one node and its schema (kept on the node as ``_schema_parameters``)."""

    def __init__(self, node: Node, schema: ParameterSchema) -> None:
        self.node, self.schema = node, schema
        self.started = False  # True once every parameter is declared: read-only then means fixed

    def on_set(self, parameters: list[Parameter]) -> SetParametersResult:
        for parameter in parameters:
            spec = self.schema.specs.get(parameter.name)
            if spec is None or parameter.type_ == Parameter.Type.NOT_SET:
                continue
            if self.started and spec.read_only:
                return SetParametersResult(successful=False, reason=f"{parameter.name} is read-only")
            try:
                spec.check(parameter.value)
            except SchemaError as error:
                return SetParametersResult(successful=False, reason=str(error))
        return SetParametersResult(successful=True)


def declare_from_schema(node: Node, schema: ParameterSchema) -> dict[str, Any]:
    """Declare the node's parameters from ``schema`` (module docstring); {name: typed value}.
    Raises SchemaError for an unknown start-up override, rclpy's InvalidParameterValueException /
    InvalidParameterTypeException for a refused or mistyped one."""
    guard = SchemaParameters(node, schema)
    node._schema_parameters = guard  # type: ignore[attr-defined]
    node.add_on_set_parameters_callback(guard.on_set)
    for spec in schema:
        if node.has_parameter(spec.name):  # declared by rclpy itself (use_sim_time): validate it
            value = node.get_parameter(spec.name).value
            try:
                spec.check(value)
            except SchemaError as error:
                raise SchemaError(spec.name, f"refused at start-up: {error}") from None
            continue
        if isinstance(spec.default, list) and not spec.default:
            # rclpy infers BYTE_ARRAY from []: declare the schema's array type instead (statically
            # typed; not set unless overridden, read back as the schema's default)
            node.declare_parameter(spec.name, Parameter.Type(_ROS_TYPES[spec.type]), descriptor(spec))
        else:
            node.declare_parameter(spec.name, spec.default, descriptor(spec))
    unknown = [name for name in node._parameter_overrides
               if name not in schema and name not in _ROS_OWN and not name.startswith(_ROS_OWN_PREFIXES)]
    if unknown:
        raise schema.unknown(sorted(unknown)[0])
    guard.started = True
    return {spec.name: spec.check(_value_or_default(node, spec)) for spec in schema}


def _value_or_default(node: Node, spec: ParameterSpec) -> Any:
    try:
        value = node.get_parameter(spec.name).value
    except ParameterUninitializedException:   # an empty-array default, not overridden
        return spec.default
    return spec.default if value is None else value
