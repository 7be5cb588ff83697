"""Stamps: integer nanoseconds everywhere inside the graph, converted once here.

Duck-typed: a ``stamp`` is any object with integer ``sec`` and ``nanosec`` attributes
(builtin_interfaces/Time of rclpy or of rosbags, rosgraph_msgs/Clock.clock).
"""
from __future__ import annotations

from typing import Any

from .errors import GraphError

NS_PER_S = 1_000_000_000
PERIOD_NS = 2_000_000          # the 500 Hz control period (thesis 5.2)
PERIOD_S = PERIOD_NS / NS_PER_S


def stamp_to_ns(stamp: Any) -> int:
    """builtin_interfaces/Time (any object with sec, nanosec) -> integer ns."""
    return int(stamp.sec) * NS_PER_S + int(stamp.nanosec)


def ns_to_sec_nanosec(stamp_ns: int) -> tuple[int, int]:
    """Integer ns -> (sec, nanosec) with 0 <= nanosec < 1e9."""
    sec, nanosec = divmod(int(stamp_ns), NS_PER_S)
    return sec, nanosec


def set_stamp(stamp: Any, stamp_ns: int) -> None:
    """Write integer ns into a Time-like object in place (sec, nanosec)."""
    stamp.sec, stamp.nanosec = divmod(int(stamp_ns), NS_PER_S)


def seconds_to_ns(seconds: float) -> int:
    """Seconds -> integer ns, rounded to the nearest ns (never truncated)."""
    return round(seconds * NS_PER_S)


def ns_to_seconds(stamp_ns: int) -> float:
    return stamp_ns / NS_PER_S


def period_ns(period_s: float) -> int:
    """A control period in s -> integer ns (> 0); GraphError otherwise."""
    ns = seconds_to_ns(period_s)
    if ns <= 0:
        raise GraphError(f"period must be positive, got {period_s!r} s")
    return ns


def step_count(duration_s: float, period_ns_: int = PERIOD_NS) -> int:
    """Number of steps N of a run of ``duration_s`` (states t_0 .. t_N): the duration rounded to
    whole nanoseconds, then to the nearest whole period (ties to even, as Python's round). The
    launcher, the sim node and the in-process lab all count steps with this one function."""
    return round(seconds_to_ns(duration_s) / period_ns_)
