"""The ONE topic table of the lab graph (docs/ARCHITECTURE.md, "ROS graph").

Each row: absolute name, message type (``pkg/msg/Type``, the form rosbags and ``ros2 topic``
print), QoS history depth of its publisher, the publishing node, the subscribing nodes (the
recorder, ``recorder``, included where it records the topic) and the meaning. Nodes create their
topics with relative names inside their namespace (``/pa10``, ``/platform``, ``/base``); the
table's absolute name is what a reader outside the namespace subscribes to.
"""
from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from .errors import GraphError, SchemaError

# History depth of every publisher the recorder records (reliable, keep-last): a recorder that
# falls behind by up to 20 s of 500 Hz data loses nothing. The recorder reads with the same depth.
RECORDED_QOS_DEPTH = 10000
# How long (wall s) a node's start-up gate (pa10_ros.gate) holds its publishers' first messages for
# readers that have not matched yet, before it opens anyway with a warning. A lockstep run's first
# state waits at least this long for what the gates may hold (pa10_controllers.loop,
# pa10_sim.scheduler), so its numbers do not depend on how long the start-up took.
STARTUP_GATE_TIMEOUT_S = 10.0
# Depth of the /clock subscriptions of the platform side (a clock tick per 2 ms at most).
CLOCK_SUBSCRIPTION_DEPTH = 100
# Depth of the diagnostics publishers (not recorded; latest counters only).
DIAGNOSTICS_QOS_DEPTH = 10

SIM = "/pa10/pa10_sim"
CONTROLLER = "/pa10/pa10_controller"
SENSORS = "/base/base_sensors"
EMULATOR = "/platform/cuesim_emulator"
BRIDGE = "/platform/cuesim_bridge"
VIZ = "/pa10/pa10_viz"
RECORDER = "recorder"


@dataclass(frozen=True)
class Topic:
    """One topic of the graph: see the module docstring."""

    name: str
    type: str
    depth: int
    publisher: str
    subscribers: tuple[str, ...]
    meaning: str
    recorded: bool = True
    # transient-local ("latched"): a reader that joins later still gets the last message
    latched: bool = False

    @property
    def relative_name(self) -> str:
        """The name its publisher creates inside its namespace (``/pa10/command`` -> ``command``)."""
        return self.name.rsplit("/", 1)[-1] if self.name.count("/") > 1 else self.name


TOPICS: tuple[Topic, ...] = (
    Topic("/clock", "rosgraph_msgs/msg/Clock", RECORDED_QOS_DEPTH, SIM,
          (CONTROLLER, SENSORS, EMULATOR, BRIDGE, RECORDER),
          "simulated time, 2 ms steps, every clock_every steps (the sim IS the clock)"),
    Topic("/pa10/joint_states", "sensor_msgs/msg/JointState", RECORDED_QOS_DEPTH, SIM, (CONTROLLER, VIZ, RECORDER),
          "names S1 S2 E1 E2 W1 W2; position rad, velocity rad/s, effort = applied joint torque N m"),
    Topic("/pa10/command", "sensor_msgs/msg/JointState", RECORDED_QOS_DEPTH, CONTROLLER, (SIM, RECORDER),
          "effort = commanded joint torque N m (or, effort empty, velocity rad/s for PA10_vel); "
          "stamp = stamp of the state it answers"),
    Topic("/pa10/reference", "sensor_msgs/msg/JointState", RECORDED_QOS_DEPTH, CONTROLLER, (RECORDER,),
          "desired position rad and velocity rad/s; stamp = stamp of the state it answers"),
    Topic("/pa10/gravity_estimate", "geometry_msgs/msg/Vector3Stamped", RECORDED_QOS_DEPTH, CONTROLLER,
          (RECORDER,), "gravity vector in use, arm base frame, m/s^2"),
    Topic("/platform/motion", "trajectory_msgs/msg/MultiDOFJointTrajectory", RECORDED_QOS_DEPTH, EMULATOR,
          (SIM, SENSORS, VIZ, RECORDER),
          "TRUE platform-centre motion, world frame: one point, joint 'platform'; transforms[0] = pose, "
          "velocities[0] = (linear, angular) velocity, accelerations[0] likewise; stamp = sim time "
          "(pa10_graph.motion)"),
    Topic("/platform/state", "geometry_msgs/msg/PoseStamped", RECORDED_QOS_DEPTH, BRIDGE, (RECORDER,),
          "pose MEASURED by the platform and read back over the network link, stamp = its platform cycle"),
    Topic("/platform/command", "geometry_msgs/msg/PoseStamped", RECORDED_QOS_DEPTH, BRIDGE, (),
          "pose commanded to the platform (after the Table 6.1 limiter), stamp = its sim time", recorded=False),
    Topic("/platform/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", DIAGNOSTICS_QOS_DEPTH, BRIDGE, (),
          "counters of the bridge and of the emulator (both publish it)", recorded=False),
    Topic("/base/imu", "sensor_msgs/msg/Imu", RECORDED_QOS_DEPTH, SENSORS, (CONTROLLER, RECORDER),
          "linear_acceleration = accelerometer specific force (platform frame, m/s^2), orientation = "
          "clinometer roll and pitch (yaw 0), covariances filled"),
    Topic("/robot_description", "std_msgs/msg/String", 1, VIZ, (RECORDER,),
          "the URDF of the PA10-6CE on the platform (pa10_description.robot_description), published once, "
          "transient-local (latched) depth 1, as robot_state_publisher offers it", latched=True),
    Topic("/pa10/markers", "visualization_msgs/msg/MarkerArray", RECORDED_QOS_DEPTH, VIZ, (RECORDER,),
          "the arm on the platform in frame 'world' (platform box, joint spheres, link cylinders, tool), "
          "every state whose stamp is a multiple of 40 ms (25 Hz), each marker stamped with that state's stamp"),
)

_BY_NAME = {t.name: t for t in TOPICS}


def topic(name: str) -> Topic:
    """The row of ``name`` (absolute); GraphError listing the known names otherwise."""
    try:
        return _BY_NAME[name]
    except KeyError:
        raise GraphError(f"unknown topic {name!r}; known: {', '.join(_BY_NAME)}") from None


def recorded_topics() -> tuple[Topic, ...]:
    """The rows the recorder records, in table order."""
    return tuple(t for t in TOPICS if t.recorded)


def subscriber_count(name: str, *, recorder: bool = True) -> int:
    """How many subscriptions the table gives ``name`` (the recorder's one counted or not)."""
    return sum(1 for s in topic(name).subscribers if recorder or s != RECORDER)


def parse_subscriber_counts(entries: Iterable[str], *, key: str = "startup_subscribers",
                            known: tuple[str, ...] | None = None) -> list[tuple[str, int]]:
    """[(topic, count)] of ``TOPIC=COUNT`` entries (a node's start-up wait: pa10_sim's discovery
    wait, pa10_ros.StartupGate); SchemaError naming ``key`` and the malformed entry, or a topic not
    in ``known`` (the topics the node publishes) when given."""
    parsed = []
    for entry in entries:
        name, _, count = entry.partition("=")
        if not name or not count.isdigit():
            raise SchemaError(key, f"{entry!r} is not TOPIC=COUNT")
        if known is not None and name not in known:
            raise SchemaError(key, f"{entry!r}: this node publishes no {name!r}; it publishes {', '.join(known)}")
        parsed.append((name, int(count)))
    return parsed
