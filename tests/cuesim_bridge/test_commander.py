"""PlatformCommander: the 33 Hz schedule, limiting, the hold on a non-finite pose."""
import numpy as np
import pytest

from cuesim_bridge import Envelope, make_platform_trajectory
from cuesim_bridge.commander import PlatformCommander

pytestmark = pytest.mark.parallel


def test_schedule_is_every_30_ms_in_order_and_never_repeats():
    commander = PlatformCommander(make_platform_trajectory("sin_r2p2"))
    assert [c.stamp_ns for c in commander.due(60_000_000)] == [0, 30_000_000, 60_000_000]
    assert commander.due(89_999_999) == []
    assert [c.stamp_ns for c in commander.due(120_000_000)] == [90_000_000, 120_000_000]


def test_poses_are_the_limited_trajectory():
    trajectory = make_platform_trajectory("sin_r2p0")
    commander = PlatformCommander(trajectory)
    commands = commander.due(3_000_000_000)
    envelope = Envelope.default()
    poses = np.array([c.result.pose for c in commands])
    assert np.all(np.abs(np.diff(poses, axis=0)) <= envelope.rate_limit * 0.03 * (1 + 1e-9))
    unlimited = [c for c in commands if not c.result.limited]
    assert unlimited and all(np.array_equal(c.result.pose, trajectory.sample(c.stamp_ns / 1e9)[0]) for c in unlimited)
    assert commander.limits.rate_limited[3] == len(commands) - len(unlimited) > 0


class _NanAfter:
    def __init__(self, t_bad):
        self.t_bad = t_bad

    def sample(self, t):
        value = np.nan if t >= self.t_bad else 0.01 * t
        return np.array([0.0, 0.0, 0.0, value, 0.0, 0.0]), np.zeros(6), np.zeros(6)


def test_non_finite_pose_is_replaced_by_a_hold_and_counted():
    commander = PlatformCommander(_NanAfter(0.05))
    commands = commander.due(120_000_000)
    assert [c.rejected for c in commands] == [False, False, True, True, True]
    assert commander.rejected == 3
    held = commands[1].result.pose
    for command in commands[2:]:
        assert np.array_equal(command.result.pose, held) and np.all(np.isfinite(command.result.pose))
