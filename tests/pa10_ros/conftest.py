"""Shared by the pa10_ros tests: one rclpy context per test, and spinning until a condition holds."""
import time
from collections.abc import Callable, Iterator

import pytest
import rclpy


@pytest.fixture
def context() -> Iterator[rclpy.Context]:
    context = rclpy.Context()
    rclpy.init(context=context)
    yield context
    rclpy.shutdown(context=context)


def _spin_until(executor, condition: Callable[[], bool], limit_s: float = 10.0, step_s: float = 0.05) -> bool:
    end = time.monotonic() + limit_s
    while not condition() and time.monotonic() < end:
        executor.spin_once(timeout_sec=step_s)
    return condition()


@pytest.fixture
def spin_until() -> Callable[..., bool]:
    """spin_until(executor, condition, limit_s=10.0, step_s=0.05) -> whether the condition holds."""
    return _spin_until
