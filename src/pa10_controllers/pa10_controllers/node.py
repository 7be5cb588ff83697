"""ROS 2 node `/pa10_controller`: runs one control law of pa10_controllers per received arm state.

Topics (relative names, started in namespace /pa10):
  sub  joint_states      sensor_msgs/JointState  joints S1..W2, position rad, velocity rad/s
  sub  <imu_topic>       sensor_msgs/Imu         default /base/imu: linear_acceleration = specific
                                                 force (platform frame), orientation = roll, pitch
  pub  command           sensor_msgs/JointState  effort = joint torque N m; PA10_vel: velocity =
                                                 velocity command rad/s and effort empty
  pub  reference         sensor_msgs/JointState  desired position rad and velocity rad/s
  pub  gravity_estimate  geometry_msgs/Vector3Stamped  gravity vector in use, arm base frame m/s^2
Every output is stamped with the stamp of the joint state it answers. A law that needs base
sensors uses the IMU sample with that very stamp, waiting for it (imu_pairing 'stamp', the default
under sim time: docs/ARCHITECTURE.md lockstep), or the newest sample (imu_pairing 'latest', the
default in wall time, and what `pa10 experiment --realtime` sets: a real-time loop cannot wait).

Safety: a non-finite or malformed input, a law error, or a missing IMU sample (stamp pairing: none
with the state's stamp within sensor_timeout_s of wall time; latest pairing: none stamped at most
sensor_timeout_s before the state) is answered with the safe command (parameter safe_command: 'gravity_hold' =
gravity torque at the last finite position with the gravity last in use, or 'zero'), logged once
per event. In wall time, no joint state for state_timeout_s makes the node publish the safe
command on every watchdog tick until states come back. Nothing is published before the first
state: the node starts and waits.
"""
import math
import time

import numpy as np
import rclpy
from geometry_msgs.msg import Vector3Stamped
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType, SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import Imu, JointState

from pa10_ros import RECORDED_QOS_DEPTH, spin

from .config import MAX_FILTER_LENGTH, VELOCITY_FILTERS, ControllerConfig, load_data
from .errors import ControllerError
from .laws import default_model
from .registry import make_controller
from .safety import SAFE_COMMANDS, safe_torque
from .specs import canonical_name, controller_names
from .specs import spec as law_spec
from .switching import LawSwitch
from .trajectories import JOINT_NAMES, make_trajectory, trajectory_names

GRAVITY_FRAME_ID = "pa10_base"          # the arm base frame (frame 0)
IMU_BUFFER_SIZE = 500                   # IMU samples kept by stamp (1 s at 500 Hz)
WATCHDOG_PERIOD_S = 0.02                # wall-clock watchdog tick

# controller parameter -> ControllerConfig field, descriptor text
_ARRAY_PARAMETERS = {
    "kp_motor": ("kp_motor", "PD/PID Kp per joint, N m/rad, MOTOR scale (x50 at the joint), Table 5.1; > 0"),
    "ki_motor": ("ki_motor", "PID Ki per joint, N m/(rad s), MOTOR scale, Table 5.1; >= 0"),
    "kd_motor": ("kd_motor", "PD/PID/Slotine-Li Kd per joint, N m s/rad, MOTOR scale, Table 5.1; > 0"),
    "sliding_lambda": ("sliding_lambda", "sliding surface Lambda per joint, 1/s, Table 5.2; > 0"),
    "sliding_phi": ("sliding_phi", "boundary layer phi per joint, rad/s, Table 5.2; > 0"),
    "sliding_k_motor": ("sliding_k_motor", "saturated sliding gain K per joint, N m, MOTOR scale, Table 5.2; > 0"),
    "lin_kp": ("lin_kp", "feedback linearisation Kp per joint, 1/s^2, Table 5.4; > 0"),
    "lin_kd": ("lin_kd", "feedback linearisation Kd per joint, 1/s, Table 5.4; > 0"),
    "adaptation_gain_motor": ("adaptation_gain_motor",
                              "adaptive gravity gain per base axis x y z, MOTOR scale (6400, section 8.3.1); >= 0"),
    "adaptation_start_mps2": ("adaptation_start_mps2",
                              "start of the adaptive gravity estimate, arm base frame, m/s^2 (0, 0, -g; 8.3.1)"),
    "torque_limit_nm": ("torque_limit_nm",
                        "command saturation per joint, joint N m; (0, rated torque] (Appendix D)"),
    "pushback_upper_rad": ("pushback_upper_rad", "upper joint limit of the push-back, rad (Appendix D)"),
    "pushback_lower_rad": ("pushback_lower_rad", "lower joint limit of the push-back, rad (Appendix D)"),
}
_SCALAR_LAW_PARAMETERS = {  # name -> (config field, descriptor text, kind, range)
    "anti_windup": ("anti_windup", "PID anti-windup of eqs. 5.5-5.6 on/off", "bool", None),
    "antiwindup_velocity_zone": ("antiwindup_velocity_zone",
                                 "PID integration stops above zone x rated velocity (eq. 5.6); 1", "float", (0.0, 5.0)),
    "skip_adaptation_when_saturated": ("skip_adaptation_when_saturated",
                                       "no gravity adaptation in a saturated cycle (section 8.2.4)", "bool", None),
    "velocity_filter": ("velocity_filter", "filter of the velocity used by the model terms (Appendix D): "
                        + " | ".join(VELOCITY_FILTERS), "string", None),
    "velocity_filter_length": ("velocity_filter_length", "samples of the velocity filter (Appendix D)",
                               "int", (1, MAX_FILTER_LENGTH)),
    "pushback": ("pushback", "joint-limit push-back of Appendix D on/off", "bool", None),
    "velocity_limit_scale": ("velocity_limit_scale", "PA10_vel command limit, x rated velocity", "float", (0.0, 2.0)),
}
_NODE_PARAMETERS = {  # dynamic node settings: name -> (descriptor text, kind, range)
    "safe_command": ("safe command on a fault: " + " | ".join(SAFE_COMMANDS), "string", None),
    "state_timeout_s": ("wall time: no joint state for this long -> safe command, s", "float", (0.001, 10.0)),
    "sensor_timeout_s": ("IMU limit (stamp pairing: wall s to wait for the matching stamp; latest "
                         "pairing: largest age of the sample against the state's stamp), s",
                         "float", (0.001, 10.0)),
    "switch_blend_time_s": ("law switch: old and new torques blended over this time, s (0 = instant)",
                            "float", (0.0, 10.0)),
    "imu_pairing": ("IMU sample used for a state: 'stamp' = the sample with the state's stamp (lockstep), "
                    "'latest' = the newest stamped at or before the state and at most sensor_timeout_s "
                    "older (real time), 'auto' = stamp under use_sim_time, latest otherwise", "string", None),
}
IMU_PAIRINGS = ("auto", "stamp", "latest")


def joint_state_arrays(msg):
    """(q rad, qd rad/s) (6,) each in S1..W2 order from a JointState; ControllerError if a joint
    or a field is missing."""
    names = list(msg.name)
    if names == list(JOINT_NAMES):
        order = range(6)
    else:
        try:
            order = [names.index(joint) for joint in JOINT_NAMES]
        except ValueError as exc:
            raise ControllerError(f"joint_states: names {names} lack one of {list(JOINT_NAMES)}") from exc
    if len(msg.position) != len(names) or len(msg.velocity) != len(names):
        raise ControllerError(f"joint_states: {len(names)} names but {len(msg.position)} positions "
                              f"and {len(msg.velocity)} velocities")
    position, velocity = msg.position, msg.velocity
    return (np.array([position[i] for i in order], dtype=float),
            np.array([velocity[i] for i in order], dtype=float))


def imu_arrays(msg):
    """(specific force (3,) m/s^2 platform frame, (roll, pitch) rad) of an Imu message.

    The orientation is the clinometer's Rz(0) Ry(pitch) Rx(roll) as a quaternion."""
    a = msg.linear_acceleration
    o = msg.orientation
    x, y, z, w = o.x, o.y, o.z, o.w
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    return np.array([a.x, a.y, a.z], dtype=float), np.array([roll, pitch])


def command_message(header, result, velocity_mode):
    """The /pa10/command JointState of a ControlResult (effort N m, or velocity rad/s)."""
    msg = JointState()
    msg.header = header
    msg.name = list(JOINT_NAMES)
    if velocity_mode:
        msg.velocity = result.velocity_command_radps.tolist()
    else:
        msg.effort = result.torque_nm.tolist()
    return msg


def _stamp_ns(stamp):
    return stamp.sec * 1_000_000_000 + stamp.nanosec


class ControllerNode(Node):
    """Node `pa10_controller` (see the module docstring for topics and safety)."""

    def __init__(self, model=None, **kwargs):
        super().__init__("pa10_controller", **kwargs)
        self._model = default_model() if model is None else model
        self._values = self._default_values()
        self._ready = False
        # the validation callback must be in place before any declaration (developer guide)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self._declare_parameters()
        self._ready = True
        self._wall = Clock(clock_type=ClockType.STEADY_TIME)
        self._imu_by_stamp = {}          # stamp ns -> (specific force, roll_pitch)
        self._pending = None             # (header, q, qd, wall s) waiting for its IMU sample
        self._switch = None              # LawSwitch, built at the first state
        self._law_request = None         # law name and config values to switch to
        self._trajectory = None
        self._t0_ns = None
        self._last_stamp_ns = None
        self._last_command = None        # answer to the newest state (re-sent on a duplicate)
        self._last_state_wall = None
        self._last_finite_q = None
        self._fault = None
        self._stale = False
        self._command_pub = self.create_publisher(JointState, "command", RECORDED_QOS_DEPTH)
        self._reference_pub = self.create_publisher(JointState, "reference", RECORDED_QOS_DEPTH)
        self._gravity_pub = self.create_publisher(Vector3Stamped, "gravity_estimate", RECORDED_QOS_DEPTH)
        self.create_subscription(JointState, "joint_states", self._on_joint_state, 10)
        # a sensorless law does not wait for the IMU: its queue must hold a lagging sensor stream
        self.create_subscription(Imu, self._values["imu_topic"], self._on_imu, RECORDED_QOS_DEPTH)
        self.create_timer(WATCHDOG_PERIOD_S, self._on_watchdog, clock=self._wall)
        self.get_logger().info(f"controller {canonical_name(self._values['controller'])}, trajectory "
                               f"{self._values['trajectory']}: waiting for joint_states")

    # -- parameters ----------------------------------------------------------------------------
    def _default_values(self):
        config = ControllerConfig.defaults()
        p = self._model.params
        data = load_data()
        values = {
            "controller": "grv_PD", "trajectory": "hold",
            "trajectory_joint": data["trajectories"]["asinestep_joint"],
            "trajectory_origin": "start",
            "ramp_time_s": float(data["trajectories"]["ramp_time_s"]),
            "imu_topic": "/base/imu",
            "safe_command": "gravity_hold", "state_timeout_s": 0.1, "sensor_timeout_s": 0.5,
            "switch_blend_time_s": float(data["switching"]["blend_time_s"]),
            "imu_pairing": "auto",
        }
        for name, (field, _) in _ARRAY_PARAMETERS.items():
            value = getattr(config, field)
            if field == "adaptation_start_mps2" and value is None:
                value = [0.0, 0.0, -float(p.gravity)]
            if field == "torque_limit_nm" and value is None:
                value = np.asarray(p.rated_torque, dtype=float)
            values[name] = [float(x) for x in value]
        for name, (field, _, _, _) in _SCALAR_LAW_PARAMETERS.items():
            value = getattr(config, field)
            values[name] = float(value) if isinstance(value, float) else value
        return values

    def _declare_parameters(self):
        def descriptor(text, kind, value_range=None, read_only=False, extra=""):
            types = {"string": ParameterType.PARAMETER_STRING, "float": ParameterType.PARAMETER_DOUBLE,
                     "int": ParameterType.PARAMETER_INTEGER, "bool": ParameterType.PARAMETER_BOOL,
                     "array": ParameterType.PARAMETER_DOUBLE_ARRAY}
            d = ParameterDescriptor(description=text, type=types[kind], read_only=read_only,
                                    additional_constraints=extra)
            if value_range is not None and kind == "float":
                d.floating_point_range = [FloatingPointRange(from_value=float(value_range[0]),
                                                             to_value=float(value_range[1]))]
            if value_range is not None and kind == "int":
                d.integer_range = [IntegerRange(from_value=value_range[0], to_value=value_range[1], step=1)]
            return d

        v = self._values
        self.declare_parameter("controller", v["controller"], descriptor(
            "control law (Table 8.1 names, grv_PD, PA10_vel; thesis spellings accepted)", "string",
            extra="one of: " + ", ".join(controller_names())))
        self.declare_parameter("trajectory", v["trajectory"], descriptor(
            "reference trajectory (eqs. 5.24-5.28)", "string", read_only=True,
            extra="one of: " + ", ".join(trajectory_names())))
        self.declare_parameter("trajectory_joint", v["trajectory_joint"], descriptor(
            "stepping joint of asinestep (eq. 5.28)", "string", read_only=True,
            extra="one of: " + ", ".join(JOINT_NAMES)))
        self.declare_parameter("trajectory_origin", v["trajectory_origin"], descriptor(
            "trajectory offset: 'start' = first measured position, 'zero' = the thesis' absolute angles",
            "string", read_only=True, extra="start | zero"))
        self.declare_parameter("ramp_time_s", v["ramp_time_s"], descriptor(
            "gentle start of the trajectory, s (0 = none)", "float", (0.0, 60.0), read_only=True))
        self.declare_parameter("imu_topic", v["imu_topic"], descriptor(
            "sensor_msgs/Imu topic of the base sensors", "string", read_only=True))
        for name, (text, kind, value_range) in _NODE_PARAMETERS.items():
            self.declare_parameter(name, v[name], descriptor(text, kind, value_range))
        for name, (_, text) in _ARRAY_PARAMETERS.items():
            self.declare_parameter(name, v[name], descriptor(text + " (S1..W2 or x y z)", "array"))
        for name, (_, text, kind, value_range) in _SCALAR_LAW_PARAMETERS.items():
            self.declare_parameter(name, v[name], descriptor(text, kind, value_range))

    def _law_settings(self, values):
        """(canonical law name, ControllerConfig overrides) of a parameter dict."""
        overrides = {field: values[name] for name, (field, _) in _ARRAY_PARAMETERS.items()}
        overrides.update({field: values[name] for name, (field, _, _, _) in _SCALAR_LAW_PARAMETERS.items()})
        return canonical_name(values["controller"]), overrides

    def _on_set_parameters(self, parameters):
        """Validate a whole batch against the current values; apply only if all are valid."""
        candidate = dict(self._values)
        for parameter in parameters:
            value = parameter.value
            if isinstance(value, (list, tuple)) or type(value).__name__ == "array":
                value = [float(x) for x in value]
            candidate[parameter.name] = value
        try:
            self._validate(candidate)
            name, overrides = self._law_settings(candidate)
            # build the law once here so every check (e.g. limits vs rated torque) runs now
            make_controller(name, self._model, make_trajectory("hold"), **overrides)
        except (ControllerError, ValueError) as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        self._values = candidate
        if self._ready:
            changed = {p.name for p in parameters}
            if changed & (set(_ARRAY_PARAMETERS) | set(_SCALAR_LAW_PARAMETERS) | {"controller"}):
                self._law_request = (name, overrides)   # taken over at the next cycle
            if "switch_blend_time_s" in changed and self._switch is not None:
                self._switch.blend_time_s = float(candidate["switch_blend_time_s"])
        return SetParametersResult(successful=True)

    @staticmethod
    def _validate(values):
        if values["trajectory"] not in trajectory_names():
            raise ControllerError(f"trajectory: unknown {values['trajectory']!r}; valid: "
                                  f"{', '.join(trajectory_names())}")
        if values["trajectory_joint"] not in JOINT_NAMES:
            raise ControllerError(f"trajectory_joint: unknown {values['trajectory_joint']!r}; valid: "
                                  f"{', '.join(JOINT_NAMES)}")
        if values["trajectory_origin"] not in ("start", "zero"):
            raise ControllerError(f"trajectory_origin: {values['trajectory_origin']!r} is not start or zero")
        if values["safe_command"] not in SAFE_COMMANDS:
            raise ControllerError(f"safe_command: unknown {values['safe_command']!r}; valid: "
                                  f"{', '.join(SAFE_COMMANDS)}")
        if not values["imu_topic"]:
            raise ControllerError("imu_topic: must not be empty")
        if values["imu_pairing"] not in IMU_PAIRINGS:
            raise ControllerError(f"imu_pairing: unknown {values['imu_pairing']!r}; valid: {', '.join(IMU_PAIRINGS)}")
        for name, (_, kind, value_range) in _NODE_PARAMETERS.items():
            if kind == "float" and not value_range[0] <= float(values[name]) <= value_range[1]:
                raise ControllerError(f"{name}: {values[name]} outside [{value_range[0]}, {value_range[1]}]")
        for name, (_, _, kind, value_range) in _SCALAR_LAW_PARAMETERS.items():
            if value_range is not None and not value_range[0] <= values[name] <= value_range[1]:
                raise ControllerError(f"{name}: {values[name]} outside [{value_range[0]}, {value_range[1]}]")

    # -- inputs --------------------------------------------------------------------------------
    @property
    def controller(self):
        """The running Controller (None before the first state)."""
        return None if self._switch is None else self._switch.active

    def _pair_by_stamp(self):
        pairing = self._values["imu_pairing"]
        return pairing == "stamp" or (pairing == "auto" and bool(self.get_parameter("use_sim_time").value))

    def _on_imu(self, msg):
        try:
            sample = imu_arrays(msg)
        except (ValueError, TypeError):
            sample = (np.full(3, np.nan), np.full(2, np.nan))
        stamp = _stamp_ns(msg.header.stamp)
        self._imu_by_stamp[stamp] = sample
        if len(self._imu_by_stamp) > IMU_BUFFER_SIZE:
            del self._imu_by_stamp[next(iter(self._imu_by_stamp))]
        pending = self._pending
        if pending is not None and _stamp_ns(pending[0].stamp) == stamp:
            self._pending = None
            self._cycle(pending[0], pending[1], pending[2], sample)

    def _on_joint_state(self, msg):
        self._last_state_wall = time.monotonic()
        if self._stale:
            self._stale = False
            self.get_logger().info("joint states are back")
        try:
            q, qd = joint_state_arrays(msg)
        except ControllerError as exc:
            self._publish_safe(msg.header, f"bad joint state: {exc}")
            return
        if np.isfinite(q).all():
            self._last_finite_q = q     # where a gravity-hold safe command holds the arm
        if self._pending is not None:
            self._publish_safe(self._pending[0], "no IMU sample with the stamp of the previous state")
            self._pending = None
        needs = self._law_needs()
        # the IMU sample of this state (lockstep: same stamp; real time: the newest, if fresh),
        # passed even to laws that do not need it (an outgoing law of a blend may)
        stamp = _stamp_ns(msg.header.stamp)
        if self._pair_by_stamp():
            sample = self._imu_by_stamp.get(stamp)
        else:
            sample = self._newest_imu_up_to(stamp)
        if needs and sample is None:
            if self._pair_by_stamp():
                self._pending = (msg.header, q, qd, time.monotonic())   # wait for its IMU sample
            else:
                self._publish_safe(msg.header, "no recent IMU sample")
            return
        self._cycle(msg.header, q, qd, sample)

    def _newest_imu_up_to(self, stamp_ns):
        """The newest IMU sample stamped at or before stamp_ns and at most sensor_timeout_s older
        (a platform emulator may publish ahead of the arm: a later sample is not the state's)."""
        oldest = stamp_ns - self._values["sensor_timeout_s"] * 1e9
        for sample_ns in reversed(self._imu_by_stamp):   # stamps arrive in increasing order
            if sample_ns <= stamp_ns:
                return self._imu_by_stamp[sample_ns] if sample_ns >= oldest else None
        return None

    def _law_needs(self):
        """Base-sensor inputs of the law(s) of the next cycle (a requested law included)."""
        needs = set()
        request = self._law_request
        if request is not None:
            needs.add(law_spec(request[0]).needs)
        if self._switch is not None:
            needs |= set(self._switch.needs)
        elif request is None:
            needs.add(law_spec(self._values["controller"]).needs)
        return tuple(sorted(need for need in needs if need))

    # -- one cycle -----------------------------------------------------------------------------
    def _start(self, header, q):
        """First state: build the trajectory (origin at q or zero) and the law."""
        v = self._values
        origin = q if (v["trajectory_origin"] == "start" or v["trajectory"] == "hold") else np.zeros(6)
        self._trajectory = make_trajectory(v["trajectory"], joint=v["trajectory_joint"],
                                           q0_rad=origin, ramp_time_s=v["ramp_time_s"])
        name, overrides = self._law_settings(v)
        self._switch = LawSwitch(make_controller(name, self._model, self._trajectory, **overrides),
                                 v["switch_blend_time_s"])
        self._law_request = None
        self._t0_ns = _stamp_ns(header.stamp)
        self.get_logger().info(f"running {name} on trajectory {v['trajectory']}")

    def _cycle(self, header, q, qd, sample):
        stamp = _stamp_ns(header.stamp)
        finite_q = bool(np.isfinite(q).all())
        if self._switch is None:
            if not finite_q:
                self._publish_safe(header, "non-finite joint position before the first cycle")
                return
            self._start(header, q)
        if self._last_stamp_ns is not None and stamp <= self._last_stamp_ns:
            if stamp < self._last_stamp_ns:
                self.get_logger().warn("joint state stamp went backwards: restarting the trajectory")
                self._switch = None
                self._last_stamp_ns = None
                self._cycle(header, q, qd, sample)
            if self._last_command is not None and _stamp_ns(self._last_command.header.stamp) == stamp:
                self._command_pub.publish(self._last_command)   # a re-sent state: same answer
            return
        self._last_stamp_ns = stamp
        request = self._law_request
        if request is not None:
            self._law_request = None
            new = make_controller(request[0], self._model, self._trajectory, **request[1])
            old_name = self._switch.active.name
            self._switch.switch(new)
            self.get_logger().info(f"controller {old_name} -> {new.name}")
        specific_force, roll_pitch = (None, None) if sample is None else sample
        try:
            result = self._switch.compute((stamp - self._t0_ns) * 1e-9, q, qd, specific_force, roll_pitch)
        except ValueError as exc:   # ControllerError, or a DynamicsError of the model
            self._publish_safe(header, str(exc))
            return
        if self._fault is not None:
            self.get_logger().info(f"recovered from: {self._fault}")
            self._fault = None
        velocity_mode = self._switch.active.spec.command == "velocity"
        self._last_command = command_message(header, result, velocity_mode)
        self._command_pub.publish(self._last_command)
        reference = JointState()
        reference.header = header
        reference.name = list(JOINT_NAMES)
        reference.position = result.q_desired_rad.tolist()
        reference.velocity = result.qd_desired_radps.tolist()
        self._reference_pub.publish(reference)
        gravity = Vector3Stamped()
        gravity.header.stamp = header.stamp
        gravity.header.frame_id = GRAVITY_FRAME_ID
        gravity.vector.x, gravity.vector.y, gravity.vector.z = result.gravity_base_mps2.tolist()
        self._gravity_pub.publish(gravity)

    # -- safety --------------------------------------------------------------------------------
    def _publish_safe(self, header, reason):
        """Publish the safe torque (never NaN) and log the reason once per event."""
        if self._fault != reason:
            self.get_logger().warn(f"safe command ({self._values['safe_command']}): {reason}")
            self._fault = reason
        gravity = None if self._switch is None else self._switch.active.gravity_estimate_mps2
        torque = safe_torque(self._values["safe_command"], self._model, self._last_finite_q, gravity)
        msg = JointState()
        msg.header = header
        msg.name = list(JOINT_NAMES)
        msg.effort = torque.tolist()
        self._last_command = msg
        self._command_pub.publish(msg)

    def _on_watchdog(self):
        now = time.monotonic()
        pending = self._pending
        if pending is not None and now - pending[3] > self._values["sensor_timeout_s"]:
            self._pending = None
            self._publish_safe(pending[0], "no IMU sample with the state's stamp within sensor_timeout_s")
        if bool(self.get_parameter("use_sim_time").value) or self._last_state_wall is None:
            return  # sim time: the simulator stops time itself; nothing to guard before the first state
        if now - self._last_state_wall > self._values["state_timeout_s"]:
            self._stale = True
            header = JointState().header
            header.stamp = self.get_clock().now().to_msg()
            self._publish_safe(header, f"no joint state for {self._values['state_timeout_s']} s")


def main(args=None):
    rclpy.init(args=args)
    node = ControllerNode()
    try:
        spin(node)  # pa10_ros.LeanExecutor: the 500 Hz callbacks without rclpy's executor overhead
    except KeyboardInterrupt:
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
