"""ROS 2 node `/pa10_controller`: runs one control law of pa10_controllers per received arm state.

Topics (relative names, started in namespace /pa10; pa10_graph.TOPICS):
  sub  joint_states      sensor_msgs/JointState  joints S1..W2, position rad, velocity rad/s, effort
                                                 = applied torque N m
  sub  <imu_topic>       sensor_msgs/Imu         default /base/imu: linear_acceleration = specific
                                                 force (platform frame), orientation = roll, pitch
  pub  command           sensor_msgs/JointState  effort = joint torque N m; PA10_vel: velocity =
                                                 velocity command rad/s and effort empty
  pub  reference         sensor_msgs/JointState  desired position rad and velocity rad/s
  pub  gravity_estimate  geometry_msgs/Vector3Stamped  gravity vector in use, arm base frame m/s^2
Every output is stamped with the stamp of the joint state it answers.

This module declares the parameters from data/pa10_controller.yaml, converts messages and
publishes; the policy (IMU pairing, switching, stamps, the safe command, the watchdog) is
`pa10_controllers.loop.ControlLoop`, which the in-process lab runs too.
"""
from __future__ import annotations

import math
import time
from collections.abc import Sequence
from typing import Any

import numpy as np
from geometry_msgs.msg import Vector3Stamped
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock
from rclpy.clock_type import ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import Imu, JointState

from pa10_dynamics import JOINT_NAMES
from pa10_graph import RECORDED_QOS_DEPTH, GraphError, SchemaError, stamp_to_ns
from pa10_graph.cdr import JointStateWriter, Vector3StampedWriter, read_imu, read_joint_state
from pa10_ros import StartupGate, declare_from_schema, run_node

from . import law_kernel, parameters
from .errors import ControllerError
from .laws import Controller, default_model
from .loop import Command, ControlLoop
from .terms import Vec

GRAVITY_FRAME_ID = "pa10_base"          # the arm base frame (frame 0)
WATCHDOG_PERIOD_S = 0.02                # wall-clock watchdog tick


def joint_state_arrays(msg: Any) -> tuple[Vec, Vec, Vec | None]:
    """(q rad, qd rad/s, applied torque N m or None) (6,) each in S1..W2 order from a JointState;
    ControllerError if a joint or a field is missing."""
    names = list(msg.name)
    if names == list(JOINT_NAMES):
        order: Sequence[int] = range(6)
    else:
        try:
            order = [names.index(joint) for joint in JOINT_NAMES]
        except ValueError as exc:
            raise ControllerError(f"joint_states: names {names} lack one of {list(JOINT_NAMES)}") from exc
    if len(msg.position) != len(names) or len(msg.velocity) != len(names):
        raise ControllerError(f"joint_states: {len(names)} names but {len(msg.position)} positions "
                              f"and {len(msg.velocity)} velocities")
    position, velocity, effort = msg.position, msg.velocity, msg.effort
    tau = np.array([effort[i] for i in order], dtype=float) if len(effort) == len(names) else None
    return (np.array([position[i] for i in order], dtype=float),
            np.array([velocity[i] for i in order], dtype=float), tau)


def imu_arrays(msg: Any) -> tuple[Vec, Vec]:
    """(specific force (3,) m/s^2 platform frame, (roll, pitch) rad) of an Imu message.

    The orientation is the clinometer's Rz(0) Ry(pitch) Rx(roll) as a quaternion."""
    a = msg.linear_acceleration
    o = msg.orientation
    x, y, z, w = o.x, o.y, o.z, o.w
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    return np.array([a.x, a.y, a.z], dtype=float), np.array([roll, pitch])


def command_message(command: Command, writer: JointStateWriter) -> bytes:
    """The serialized /pa10/command JointState of a Command: effort N m (torque mode), or
    velocity rad/s with effort empty (velocity mode); names JOINT_NAMES."""
    if command.velocity_radps is not None:
        return writer.write(command.stamp_ns, (), command.velocity_radps.tolist())
    effort = command.torque_nm.tolist() if command.torque_nm is not None else ()
    return writer.write(command.stamp_ns, (), (), effort)


class ControllerNode(Node):
    """Node `pa10_controller` (see the module docstring)."""

    # closes the arm loop: served first when it shares an executor (pa10_ros.executor)
    serve_first = True

    def __init__(self, model: Any = None, **kwargs: Any) -> None:
        # load the law kernel's compiled code first, before the node is in the graph (a node
        # there is ready to answer): its first call would otherwise stall the graph's first cycle
        # (0.5 s, 1.1 s on a slow machine: past the sim's command_timeout, 1 s then, the sim
        # applied its safe command and changed the run's numbers)
        law_kernel.compile_ahead()
        super().__init__(parameters.NODE_NAME, **kwargs)
        self._model = default_model() if model is None else model
        self._values = declare_from_schema(self, parameters.schema())
        self.loop = ControlLoop(parameters.settings(self._values, self._model), self._model, self._log)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        # published pre-serialized, read from their bytes (pa10_graph.cdr): filling a message and
        # letting rclpy convert it costs ~60 us of CPU per message, three per cycle
        self._joint_state_writer = JointStateWriter(JOINT_NAMES)
        self._gravity_writer = Vector3StampedWriter(GRAVITY_FRAME_ID)
        self._command_pub = self.create_publisher(JointState, "command", RECORDED_QOS_DEPTH)
        self._reference_pub = self.create_publisher(JointState, "reference", RECORDED_QOS_DEPTH)
        self._gravity_pub = self.create_publisher(Vector3Stamped, "gravity_estimate", RECORDED_QOS_DEPTH)
        self._gate = StartupGate(self, self._values["startup_subscribers"],
                                 [self._command_pub, self._reference_pub, self._gravity_pub])
        self.create_subscription(JointState, "joint_states", self._on_joint_state, 10, raw=True)
        # a sensorless law does not wait for the IMU: its queue must hold a lagging sensor stream
        # raw: the sample is read from its bytes (pa10_graph.cdr), a third of rclpy's deserialization
        self.create_subscription(Imu, self._values["imu_topic"], self._on_imu, RECORDED_QOS_DEPTH, raw=True)
        self.create_timer(WATCHDOG_PERIOD_S, self._on_watchdog, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(f"controller {self.loop.settings.controller}, trajectory "
                               f"{self._values['trajectory']}: waiting for joint_states")

    @property
    def controller(self) -> Controller | None:
        """The running law (None before the first state)."""
        return self.loop.controller

    def _log(self, level: str, text: str) -> None:
        # one call site per severity (rclpy's logger refuses a severity change at one call site)
        if level == "warn":
            self.get_logger().warning(text)
        else:
            self.get_logger().info(text)

    # -- parameters: the schema, then the library, then applied as a whole ----------------------
    def _on_set_parameters(self, changes: list[Parameter]) -> SetParametersResult:
        """Validate a whole batch against the current values; apply only if all are valid (a
        refused batch leaves the running law and loop untouched)."""
        verdict = self._schema_parameters.on_set(changes)   # type: ignore[attr-defined]
        if not verdict.successful:
            return verdict
        candidate = dict(self._values)
        candidate.update({p.name: p.value for p in changes if p.name in parameters.schema()})
        try:
            settings = parameters.settings(candidate, self._model)
            changed = {p.name for p in changes}
            if changed & (set(parameters.LAW_PARAMETERS) | {"controller"}):
                self.loop.request_switch(settings.controller, settings.law_params)   # next cycle
            self.loop.update(**{name: getattr(settings, name) for name in parameters.DYNAMIC_LOOP_PARAMETERS})
        except (ControllerError, SchemaError, ValueError) as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        self._values = candidate
        return SetParametersResult(successful=True)

    # -- messages --------------------------------------------------------------------------------
    def _on_imu(self, data: bytes) -> None:
        try:
            msg = read_imu(data)
        except GraphError as error:  # no stamp to pair it with: dropped
            self.get_logger().warning(f"IMU sample dropped: {error}", throttle_duration_sec=5.0)
            return
        try:
            specific_force, roll_pitch = imu_arrays(msg)
        except (ValueError, TypeError):
            specific_force, roll_pitch = np.full(3, np.nan), np.full(2, np.nan)
        self._publish(self.loop.on_imu(time.monotonic(), stamp_to_ns(msg.header.stamp), specific_force, roll_pitch))

    def _on_joint_state(self, data: bytes) -> None:
        now = time.monotonic()
        try:
            msg = read_joint_state(data)
        except GraphError as error:  # no stamp to answer: dropped, as a message rclpy could not read
            self.get_logger().warning(f"joint state dropped: {error}", throttle_duration_sec=5.0)
            return
        stamp = stamp_to_ns(msg.header.stamp)
        try:
            q, qd, tau = joint_state_arrays(msg)
        except ControllerError as exc:
            self._publish(self.loop.on_bad_state(now, stamp, str(exc)))
            return
        self._publish(self.loop.on_state(now, stamp, q, qd, tau))

    def _on_watchdog(self) -> None:
        self._publish(self.loop.tick(time.monotonic()))

    def _publish(self, commands: list[Command]) -> None:
        writer = self._joint_state_writer
        for command in commands:
            self._gate.publish(self._command_pub, command_message(command, writer))
            result = command.result
            if result is None:
                continue
            stamp = command.stamp_ns
            self._gate.publish(self._reference_pub, writer.write(stamp, result.q_desired_rad.tolist(),
                                                                 result.qd_desired_radps.tolist()))
            self._gate.publish(self._gravity_pub, self._gravity_writer.write(stamp, result.gravity_base_mps2.tolist()))


def main(args: Sequence[str] | None = None) -> int:
    return run_node(ControllerNode, args, name=parameters.NODE_NAME)


if __name__ == "__main__":
    raise SystemExit(main())
