"""PlatformEmulator: the ~0.4 s motion-queueing lag (Fig. 6.7), limits, determinism, bad input."""
import dataclasses

import numpy as np
import pytest

from cuesim_bridge import (
    CueSimError,
    Envelope,
    LateCommandError,
    MotionQueueing,
    PlatformEmulator,
    PlatformMotion,
    make_platform_trajectory,
)

pytestmark = pytest.mark.parallel

T = 0.03
DT = 0.002
ROLL, PITCH = 3, 4


def _run(trajectory, seconds, feed_all_first=False, query_step=1):
    """Lockstep like the node: commands stamped <= t are given before motion(t)."""
    emulator = PlatformEmulator()
    stamps = T * np.arange(int(seconds / T) + 2)
    if feed_all_first:
        for s in stamps:
            emulator.command(s, trajectory.sample(s)[0])
    n, out = 0, []
    ticks = DT * np.arange(int(round(seconds / DT)))
    for k, t in enumerate(ticks):
        while not feed_all_first and n < len(stamps) and stamps[n] <= t + 1e-12:
            emulator.command(stamps[n], trajectory.sample(stamps[n])[0])
            n += 1
        if k % query_step == 0:
            out.append(emulator.motion(t))
    return ticks[::query_step], out, emulator


def _lag(desired, actual, step):
    lags = np.arange(0, 400)
    errors = [np.mean((desired[:len(desired) - lag] - actual[lag:]) ** 2) for lag in lags]
    return lags[int(np.argmin(errors))] * step


@pytest.mark.parametrize("name, axis", [("sin_r2p2", ROLL), ("sin_r1p2_pi2", PITCH), ("sin2_s20_2", ROLL)])
def test_actual_pose_lags_the_command_by_about_0_4_s(name, axis):
    trajectory = make_platform_trajectory(name, duration=40.0)
    ticks, motions, _ = _run(trajectory, 12.0)
    actual = np.array([m.pose[axis] for m in motions])
    desired = trajectory.sample_many(ticks)[0][:, axis]
    after_ramp = ticks > 2.0
    assert _lag(desired[after_ramp], actual[after_ramp], DT) == pytest.approx(0.4, abs=0.03)


def test_slow_sine_is_followed_with_little_attenuation():
    trajectory = make_platform_trajectory("sin_r2p2", duration=40.0)
    ticks, motions, _ = _run(trajectory, 12.0)
    actual = np.array([m.pose[ROLL] for m in motions])
    assert np.abs(actual[ticks > 3.0]).max() == pytest.approx(0.274, rel=0.02)


def test_rest_before_and_state_derivatives_consistent():
    trajectory = make_platform_trajectory("sin2_s20", duration=40.0)
    ticks, motions, _ = _run(trajectory, 4.0)
    pose = np.array([m.pose for m in motions])
    rate = np.array([m.rate for m in motions])
    acc = np.array([m.acc for m in motions])
    assert not pose[ticks < 0.3 - 1e-9].any()          # transport delay: nothing moves before it
    # trapezoid rule: the exact propagation makes rate the derivative of pose and acc that of rate
    np.testing.assert_allclose(np.diff(pose, axis=0), 0.5 * DT * (rate[1:] + rate[:-1]), atol=1e-6)
    np.testing.assert_allclose(np.diff(rate, axis=0), 0.5 * DT * (acc[1:] + acc[:-1]), atol=1e-4)
    assert np.abs(acc).max() > 1.0    # the check above is not vacuous


def test_motion_depends_only_on_commands_not_on_their_arrival_or_query_times():
    trajectory = make_platform_trajectory("sea_all_2", duration=40.0, seed=5)
    _, on_time, _ = _run(trajectory, 3.0)
    _, upfront, _ = _run(trajectory, 3.0, feed_all_first=True)
    _, sparse, _ = _run(trajectory, 3.0, query_step=7)
    for a, b in zip(on_time, upfront):
        assert np.array_equal(a.pose, b.pose) and np.array_equal(a.acc, b.acc)
    for a, b in zip(on_time[::7], sparse):
        np.testing.assert_allclose(a.pose, b.pose, atol=1e-12)
    _, again, _ = _run(trajectory, 3.0)
    assert all(np.array_equal(a.pose, b.pose) for a, b in zip(on_time, again))


def test_out_of_envelope_commands_are_limited_and_never_reached():
    envelope = Envelope.default()
    emulator = PlatformEmulator()
    rng = np.random.default_rng(1)
    peak_pose, peak_rate = np.zeros(6), np.zeros(6)
    for n in range(200):
        emulator.command(n * T, rng.normal(0.0, 1.0, 6))     # wildly outside, jumping every cycle
        for k in range(15):
            m = emulator.motion(n * T + k * DT)
            peak_pose, peak_rate = np.maximum(peak_pose, np.abs(m.pose)), np.maximum(peak_rate, np.abs(m.rate))
    assert np.all(peak_pose <= envelope.position_limit)
    assert np.all(peak_rate <= envelope.rate_limit * (1 + 1e-9))
    assert emulator.limits.position_clamped.min() > 0 and emulator.limits.rate_limited.min() > 0


def test_missing_command_holds_then_moves_within_the_rate_limit():
    emulator = PlatformEmulator()
    emulator.command(0.0, np.zeros(6))
    target = np.array([0.0, 0.0, 0.0, 0.01, 0.0, 0.0])
    emulator.command(0.3, target)          # 9 commands missing: hold, then one period of motion
    for k in range(int(1.5 / DT)):
        m = emulator.motion(k * DT)
    assert m.pose[ROLL] == pytest.approx(0.01, abs=1e-6)
    assert emulator.limits.commands == 2 and emulator.limits.limited_commands == 0


def test_late_commands_are_rejected():
    emulator = PlatformEmulator()
    emulator.command(0.0, np.zeros(6))
    with pytest.raises(LateCommandError, match="does not follow"):
        emulator.command(0.0, np.zeros(6))
    emulator.motion(1.0)
    # its queue segment would start at 0.57 s < 1.0 s - 0.3 s: motion already reported
    with pytest.raises(LateCommandError, match="would change"):
        emulator.command(0.6, np.zeros(6))
    assert emulator.needed_before_ns(1_000_000_000) == 730_000_000
    emulator.command(0.75, np.zeros(6))   # starts at 0.72 s >= 0.7 s: still in time
    assert emulator.limits.commands == 2


def test_bad_input_raises():
    emulator = PlatformEmulator()
    emulator.motion(0.5)
    with pytest.raises(CueSimError, match="before the previous"):
        emulator.motion(0.4)
    with pytest.raises(CueSimError, match="pose"):
        emulator.command(1.0, [0.0, float("nan"), 0.0, 0.0, 0.0, 0.0])
    with pytest.raises(CueSimError, match="finite"):
        emulator.motion(float("inf"))
    with pytest.raises(CueSimError, match="damping_ratio"):
        PlatformEmulator(MotionQueueing(0.3, 20.0, 0.5))
    with pytest.raises(CueSimError, match="transport_delay_s"):
        PlatformEmulator(MotionQueueing(0.01, 20.0, 1.0))
    with pytest.raises(CueSimError, match="natural_frequency_rad_s"):
        PlatformEmulator(MotionQueueing(0.3, 0.0, 1.0))


def test_world_frame_fields_of_the_motion():
    trajectory = make_platform_trajectory("sea_all_2", duration=40.0, seed=0)
    _, motions, _ = _run(trajectory, 3.0)
    m = motions[-1]
    np.testing.assert_array_equal(m.position_platform_in_world, m.pose[:3])
    np.testing.assert_array_equal(m.linear_velocity_in_world, m.rate[:3])
    assert np.linalg.norm(m.quaternion_xyzw) == pytest.approx(1.0)
    assert m.stamp_s == pytest.approx(3.0 - DT)


def test_the_motion_build_is_the_kinematics_functions_bit_for_bit():
    """PlatformMotion._build fuses rotation_from_rpy, quaternion_from_rpy, angular_velocity_in_world
    and angular_acceleration_in_world: the very same values."""
    from cuesim_bridge.kinematics import (
        angular_acceleration_in_world,
        angular_velocity_in_world,
        quaternion_from_rpy,
        rotation_from_rpy,
    )

    rng = np.random.default_rng(2)
    for _ in range(500):
        pose, rate, acc = rng.normal(size=6) * 2.0, rng.normal(size=6), rng.normal(size=6) * 3
        motion = PlatformMotion._build(7, pose, rate, acc)
        rpy, rpy_rate, rpy_acc = pose[3:].tolist(), rate[3:].tolist(), acc[3:].tolist()
        expected = {
            "rotation_platform_in_world": rotation_from_rpy(*rpy), "quaternion_xyzw": quaternion_from_rpy(*rpy),
            "position_platform_in_world": pose[:3], "linear_velocity_in_world": rate[:3],
            "angular_velocity_in_world": angular_velocity_in_world(rpy, rpy_rate),
            "linear_acceleration_in_world": acc[:3],
            "angular_acceleration_in_world": angular_acceleration_in_world(rpy, rpy_rate, rpy_acc),
        }
        for name, value in expected.items():
            assert getattr(motion, name).tolist() == value.tolist(), name
        assert motion.pose is pose and motion.rate is rate and motion.acc is acc and motion.stamp_ns == 7
    assert [f.name for f in dataclasses.fields(PlatformMotion)] == list(vars(motion))  # every field, in order
