"""The graph contract of the lab, pure Python (never imports rclpy): the topic table and QoS
depths (``topics``), stamps (``stamps``), the /platform/motion layout (``motion``), the valid seeds
(``seeds``), the parameter schemas (``schema``), and the 500 Hz messages read straight from their
serialized bytes and written as bytes (``cdr``: raw subscriptions, pre-serialized publishing)."""
from .errors import GraphError, SchemaError
from .motion import (
    MotionTypes,
    PlatformMotionSample,
    decode_platform_motion,
    encode_platform_motion,
    fill_platform_motion,
    rotation_from_quaternion,
    serialize_platform_motion,
)
from .schema import YAML_LOADER, ParameterSchema, ParameterSpec
from .seeds import EXPERIMENT_SEED_MAX, SEED_MAX, SEED_MIN, SENSOR_SEED_OFFSET, check_experiment_seed, sensor_seed
from .stamps import (
    NS_PER_S,
    PERIOD_NS,
    PERIOD_S,
    ns_to_sec_nanosec,
    ns_to_seconds,
    period_ns,
    seconds_to_ns,
    set_stamp,
    stamp_to_ns,
    step_count,
)
from .topics import (
    CLOCK_SUBSCRIPTION_DEPTH,
    DIAGNOSTICS_QOS_DEPTH,
    RECORDED_QOS_DEPTH,
    STARTUP_GATE_TIMEOUT_S,
    TOPICS,
    Topic,
    parse_subscriber_counts,
    recorded_topics,
    subscriber_count,
    topic,
)

__all__ = [
    "CLOCK_SUBSCRIPTION_DEPTH", "DIAGNOSTICS_QOS_DEPTH", "EXPERIMENT_SEED_MAX", "NS_PER_S", "PERIOD_NS",
    "PERIOD_S", "RECORDED_QOS_DEPTH", "SEED_MAX", "SEED_MIN", "SENSOR_SEED_OFFSET", "STARTUP_GATE_TIMEOUT_S", "TOPICS", "YAML_LOADER", "GraphError",
    "MotionTypes", "ParameterSchema", "ParameterSpec", "PlatformMotionSample", "SchemaError", "Topic",
    "check_experiment_seed", "decode_platform_motion", "encode_platform_motion", "fill_platform_motion", "ns_to_sec_nanosec",
    "ns_to_seconds", "parse_subscriber_counts", "period_ns", "recorded_topics", "rotation_from_quaternion", "seconds_to_ns",
    "sensor_seed", "serialize_platform_motion", "set_stamp", "stamp_to_ns", "step_count", "subscriber_count", "topic",
]
