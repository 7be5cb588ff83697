"""Table 6.1 envelope: clamping, rate limiting, per-axis counts, bad input."""
import math

import numpy as np
import pytest

from cuesim_bridge import CueSimError, Envelope, EnvelopeLimiter, make_platform_trajectory

pytestmark = pytest.mark.parallel

DEG = math.pi / 180.0


def test_default_envelope_is_table_6_1():
    envelope = Envelope.default()
    np.testing.assert_allclose(envelope.position_limit, [0.285, 0.26, 0.175, 21 * DEG, 21 * DEG, 30 * DEG])
    np.testing.assert_allclose(envelope.rate_limit, [0.7, 0.7, 0.6, 40 * DEG, 40 * DEG, 60 * DEG])


def test_position_clamp_counts_per_axis():
    limiter = EnvelopeLimiter()
    result = limiter.limit([0.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0.03)
    assert not result.limited
    # far outside on x and roll, but 10 s later so the rate limit does not bite
    result = limiter.limit([1.0, 0.1, -0.5, 0.5, 0.0, 0.0], 10.0)
    np.testing.assert_allclose(result.pose, [0.285, 0.1, -0.175, 21 * DEG, 0.0, 0.0])
    assert result.position_clamped.tolist() == [True, False, True, True, False, False]
    assert not result.rate_limited.any()
    counts = limiter.counts.as_dict()
    assert counts["commands"] == 2 and counts["limited_commands"] == 1
    assert counts["position_clamped_x"] == 1 and counts["position_clamped_z"] == 1
    assert counts["position_clamped_roll"] == 1 and counts["position_clamped_y"] == 0


def test_rate_limit_caps_the_step():
    limiter = EnvelopeLimiter()
    result = limiter.limit([0.2, 0.0, 0.0, 0.3, 0.0, 0.0], 0.03)
    np.testing.assert_allclose(result.pose, [0.7 * 0.03, 0.0, 0.0, 40 * DEG * 0.03, 0.0, 0.0])
    assert result.rate_limited.tolist() == [True, False, False, True, False, False]
    assert not result.position_clamped.any()
    # a pose inside the limits is passed unchanged, bit for bit
    inside = np.array([0.03, 0.0, 0.0, 0.02, 0.0, 0.0])
    assert np.array_equal(limiter.limit(inside, 0.03).pose, inside)
    assert limiter.counts.rate_limited.tolist() == [1, 0, 0, 1, 0, 0]


def test_limited_stream_never_leaves_the_envelope():
    rng = np.random.default_rng(0)
    envelope = Envelope.default()
    limiter = EnvelopeLimiter(envelope)
    previous = np.zeros(6)
    for _ in range(2000):
        out = limiter.limit(rng.normal(0.0, 0.5, 6), 0.03).pose
        assert np.all(np.abs(out) <= envelope.position_limit)
        assert np.all(np.abs(out - previous) <= envelope.rate_limit * 0.03 * (1 + 1e-12))
        previous = out
    assert limiter.counts.position_clamped.min() > 0 and limiter.counts.rate_limited.min() > 0


def test_sin_r2p0_exceeds_the_roll_rate_and_is_limited():
    # 0.291 rad * 2 pi / 2.25 s = 0.81 rad/s > 40 deg/s: the thesis trajectory needs the limiter
    trajectory = make_platform_trajectory("sin_r2p0", duration=20.0)
    limiter = EnvelopeLimiter()
    for n in range(1, 600):
        limiter.limit(trajectory.sample(0.03 * n)[0], 0.03)
    assert limiter.counts.rate_limited[3] > 0
    assert limiter.counts.position_clamped.sum() == 0
    assert limiter.counts.rate_limited[[0, 1, 2, 4, 5]].sum() == 0


@pytest.mark.parametrize("pose", [[0.0] * 5, [0.0, 0.0, 0.0, float("nan"), 0.0, 0.0], [float("inf")] * 6])
def test_bad_pose_raises_and_is_not_counted(pose):
    limiter = EnvelopeLimiter()
    with pytest.raises(CueSimError, match="pose"):
        limiter.limit(pose, 0.03)
    assert limiter.counts.commands == 0 and not limiter.previous.any()


@pytest.mark.parametrize("dt", [0.0, -0.03, float("nan"), float("inf")])
def test_bad_dt_raises(dt):
    with pytest.raises(CueSimError, match="dt"):
        EnvelopeLimiter().limit(np.zeros(6), dt)


def test_bad_envelope_and_initial_pose_rejected():
    with pytest.raises(CueSimError, match="position_limit"):
        Envelope(np.zeros(6), np.ones(6))
    with pytest.raises(CueSimError, match="rate_limit"):
        Envelope(np.ones(6), np.ones(5))
    with pytest.raises(CueSimError, match="outside"):
        EnvelopeLimiter(initial_pose=[0.0, 0.0, 0.0, 1.0, 0.0, 0.0])
