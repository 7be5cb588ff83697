"""rclpy helpers shared by the two nodes: parameter declaration with descriptors and validation,
time and message conversions. (A node module: imports rclpy; the library modules never do.)"""
from __future__ import annotations

import sys
from collections.abc import Callable

import rclpy
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException

from pa10_ros import spin

from .config import NS_PER_S
from .errors import CueSimError
from .kinematics import quaternion_from_rpy


class ParameterSpec:
    """One parameter: default, description, units, optional (low, high) range, read-only flag and
    an optional check(value) -> error message or None."""

    def __init__(self, default, description: str, units: str = "", value_range=None, read_only: bool = True,
                 check: Callable[[object], str | None] | None = None):
        self.default, self.description, self.units = default, description, units
        self.value_range, self.read_only, self.check = value_range, read_only, check

    def descriptor(self, name: str) -> ParameterDescriptor:
        text = f"{self.description} [{self.units}]" if self.units else self.description
        descriptor = ParameterDescriptor(name=name, description=text, read_only=self.read_only)
        if self.value_range is not None:
            low, high = self.value_range
            if isinstance(self.default, float):
                descriptor.floating_point_range = [FloatingPointRange(from_value=float(low), to_value=float(high))]
            else:
                descriptor.integer_range = [IntegerRange(from_value=int(low), to_value=int(high), step=1)]
            descriptor.additional_constraints = f"range [{low}, {high}]"
        return descriptor


def declare_parameters(node, specs: dict[str, ParameterSpec]) -> dict:
    """Register the validation callback FIRST, then declare every parameter; returns name -> value."""

    def validate(parameters) -> SetParametersResult:
        for parameter in parameters:
            spec = specs.get(parameter.name)
            if spec is None:
                continue
            value = parameter.value
            if spec.value_range is not None and value is not None and not isinstance(value, (str, bool)):
                low, high = spec.value_range
                if not low <= value <= high:
                    return SetParametersResult(successful=False, reason=f"{parameter.name}={value} outside [{low}, {high}]")
            if spec.check is not None:
                error = spec.check(value)
                if error:
                    return SetParametersResult(successful=False, reason=f"{parameter.name}: {error}")
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(validate)
    values = {}
    for name, spec in specs.items():
        values[name] = node.declare_parameter(name, spec.default, spec.descriptor(name)).value
    return values


def time_msg_to_ns(stamp) -> int:
    """builtin_interfaces/Time (or rosgraph Clock.clock) -> integer ns."""
    return int(stamp.sec) * NS_PER_S + int(stamp.nanosec)


def ns_to_time_msg(stamp_ns: int) -> Time:
    return Time(sec=int(stamp_ns // NS_PER_S), nanosec=int(stamp_ns % NS_PER_S))


def pose_stamped(stamp_ns: int, pose, frame_id: str = "world") -> PoseStamped:
    """(x, y, z, roll, pitch, yaw) -> geometry_msgs/PoseStamped (quaternion of Rz Ry Rx)."""
    msg = PoseStamped()
    msg.header.stamp = ns_to_time_msg(stamp_ns)
    msg.header.frame_id = frame_id
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = (float(v) for v in pose[:3])
    q = quaternion_from_rpy(*pose[3:])
    o = msg.pose.orientation
    o.x, o.y, o.z, o.w = (float(v) for v in q)
    return msg


def diagnostics(stamp_ns: int, name: str, counts: dict[str, int], problems: tuple[str, ...]) -> DiagnosticArray:
    """One DiagnosticStatus with every counter; WARN when any of ``problems`` is non-zero."""
    bad = [key for key in problems if counts.get(key, 0)]
    status = DiagnosticStatus(level=DiagnosticStatus.WARN if bad else DiagnosticStatus.OK, name=name,
                              message=("non-zero: " + ", ".join(bad)) if bad else "ok", hardware_id="cuesim")
    status.values = [KeyValue(key=key, value=str(value)) for key, value in counts.items()]
    array = DiagnosticArray()
    array.header.stamp = ns_to_time_msg(stamp_ns)
    array.status = [status]
    return array


def run_node(node_class, args=None) -> None:
    """The nodes' main(): construct, spin until SIGINT/SIGTERM/shutdown, clean up. A bad parameter
    or configuration (port taken, unreadable replay bag, ...) exits 1 with one clear line."""
    rclpy.init(args=args)
    try:
        node = node_class()
    except (CueSimError, ParameterException) as error:
        print(f"{node_class.__name__}: {error}", file=sys.stderr)
        rclpy.try_shutdown()
        sys.exit(1)
    try:
        spin(node)  # pa10_ros.LeanExecutor: the 500 Hz callbacks without rclpy's executor overhead
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
