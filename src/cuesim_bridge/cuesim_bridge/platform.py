"""``PlatformEmulator``: the CueSim platform's response to its 33 Hz pose commands (section 6.4).

Model of the motion queueing (Fig. 6.7: the read-out lags the desired trajectory by about 0.4 s;
the numbers are in the data file, ``motion_queueing``):

1. Each command passes the Table 6.1 limiter again (the platform's own limits) and becomes a
   waypoint w_k at its stamp s_k.
2. The queue input u(tau) moves linearly from w_{k-1} to w_k over [max(s_{k-1}, s_k - T), s_k]
   (T = 0.03 s; holds w_{k-1} before that when a command is missing), so its slope never exceeds
   the rate limits.
3. The actual pose follows u delayed by the transport delay d through a critically damped
   second-order filter per axis: x'' = wn^2 (u(t - d) - x) - 2 zeta wn x'. Its impulse response is
   non-negative with unit area, so the pose stays in the envelope and its rate within the limits.

The filter is propagated exactly (matrix exponential of the input-augmented system, u piecewise
linear), so the result is independent of how often ``motion`` is called. ``motion(t)`` depends only
on the commands stamped before ``needed_before(t)`` (<= t - d + T <= t): the bridge's commands
may arrive up to d - T late without changing anything. Time is handled in integer nanoseconds.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .config import NS_PER_S, LinkTiming, MotionQueueing, as_pose, seconds_to_ns
from .envelope import Envelope, EnvelopeLimiter, LimitResult
from .errors import CueSimError, LateCommandError


@dataclass(frozen=True)
class PlatformMotion:
    """True motion of the platform centre at stamp_ns.

    pose, rate, acc: (6,) (x, y, z, roll, pitch, yaw) and time derivatives (m, rad, /s, /s^2).
    World-frame form (what /platform/motion carries): rotation_platform_in_world (3, 3),
    quaternion_xyzw (4,), position_platform_in_world (3,) m, linear_velocity_in_world (3,) m/s,
    angular_velocity_in_world (3,) rad/s, linear_acceleration_in_world (3,) m/s^2,
    angular_acceleration_in_world (3,) rad/s^2.
    """

    stamp_ns: int
    pose: np.ndarray
    rate: np.ndarray
    acc: np.ndarray
    rotation_platform_in_world: np.ndarray
    quaternion_xyzw: np.ndarray
    position_platform_in_world: np.ndarray
    linear_velocity_in_world: np.ndarray
    angular_velocity_in_world: np.ndarray
    linear_acceleration_in_world: np.ndarray
    angular_acceleration_in_world: np.ndarray

    @property
    def stamp_s(self) -> float:
        return self.stamp_ns / NS_PER_S

    @classmethod
    def from_pose(cls, stamp_ns: int, pose, rate, acc) -> PlatformMotion:
        """World-frame motion from the pose and its derivatives (R = Rz Ry Rx, ``kinematics``)."""
        return cls._build(int(stamp_ns), as_pose("pose", pose), as_pose("rate", rate), as_pose("acc", acc))

    @classmethod
    def _build(cls, stamp_ns: int, pose: np.ndarray, rate: np.ndarray, acc: np.ndarray,
               lists: tuple | None = None) -> PlatformMotion:
        """``from_pose`` without the input checks (finite (6,) arrays by construction; ``lists``:
        the same three as Python float lists when the caller has them).

        The world-frame form of ``kinematics`` (rotation_from_rpy, quaternion_from_rpy,
        angular_velocity_in_world, angular_acceleration_in_world), fused: each sine and cosine
        computed once, Python floats, the same expressions (the same values, tested), and the
        frozen dataclass filled without its per-field ``__init__``.
        """
        pose_list, rate_list, acc_list = lists if lists is not None else (pose.tolist(), rate.tolist(), acc.tolist())
        x, y, z, roll, pitch, yaw = pose_list
        dx, dy, dz, d_roll, d_pitch, d_yaw = rate_list
        ddx, ddy, ddz, dd_roll, dd_pitch, dd_yaw = acc_list
        cr, sr = math.cos(roll), math.sin(roll)
        cp, sp = math.cos(pitch), math.sin(pitch)
        cy, sy = math.cos(yaw), math.sin(yaw)
        rotation = np.array([
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ])
        hcr, hsr = math.cos(roll / 2), math.sin(roll / 2)
        hcp, hsp = math.cos(pitch / 2), math.sin(pitch / 2)
        hcy, hsy = math.cos(yaw / 2), math.sin(yaw / 2)
        quaternion = [hsr * hcp * hcy - hcr * hsp * hsy, hcr * hsp * hcy + hsr * hcp * hsy,
                      hcr * hcp * hsy - hsr * hsp * hcy, hcr * hcp * hcy + hsr * hsp * hsy]
        if not quaternion[3] >= 0.0:
            quaternion = [-e for e in quaternion]
        angular_velocity = np.array([
            d_roll * cy * cp - d_pitch * sy,
            d_roll * sy * cp + d_pitch * cy,
            d_yaw - d_roll * sp,
        ])
        angular_acceleration = np.array([
            dd_roll * cy * cp - d_roll * (sy * d_yaw * cp + cy * sp * d_pitch) - dd_pitch * sy - d_pitch * cy * d_yaw,
            dd_roll * sy * cp + d_roll * (cy * d_yaw * cp - sy * sp * d_pitch) + dd_pitch * cy - d_pitch * sy * d_yaw,
            dd_yaw - dd_roll * sp - d_roll * cp * d_pitch,
        ])
        motion = cls.__new__(cls)
        motion.__dict__.update(
            stamp_ns=stamp_ns, pose=pose, rate=rate, acc=acc, rotation_platform_in_world=rotation,
            quaternion_xyzw=np.array(quaternion), position_platform_in_world=np.array((x, y, z)),
            linear_velocity_in_world=np.array((dx, dy, dz)), angular_velocity_in_world=angular_velocity,
            linear_acceleration_in_world=np.array((ddx, ddy, ddz)),
            angular_acceleration_in_world=angular_acceleration)
        return motion


class PlatformEmulator:
    """The platform: ``command(stamp, pose)`` in stamp order, then ``motion(t)`` at non-decreasing t.

    Args:
        queueing: lag model (default: data file). envelope: limits (default: Table 6.1).
        timing: link timing (default: data file). start_time: s, the platform rests at
        initial_pose (default neutral) until then.
    """

    def __init__(self, queueing: MotionQueueing | None = None, envelope: Envelope | None = None,
                 timing: LinkTiming | None = None, start_time: float = 0.0, initial_pose=np.zeros(6)):
        self.timing = timing or LinkTiming.default()
        self.queueing = (queueing or MotionQueueing.default()).validate(self.timing.command_period_s)
        self.limiter = EnvelopeLimiter(envelope, initial_pose)
        self._period_ns = self.timing.command_period_ns
        self._delay_ns = seconds_to_ns(self.queueing.transport_delay_s)
        self._time_ns = seconds_to_ns(start_time)       # output time of the filter state
        self._x = self.limiter.previous.copy()
        self._v = np.zeros(6)
        # Waypoints of the input polyline, (input time ns, value); before the first one u holds.
        self._tau = [self._time_ns - self._delay_ns]
        self._value = [self._x.copy()]
        self._segment = 0                                # vertex at or before the state's input time
        wn, zeta = self.queueing.natural_frequency_rad_s, self.queueing.damping_ratio
        self._wn2, self._damping = wn * wn, 2.0 * zeta * wn
        self._a = np.array([[0.0, 1.0, 0.0, 0.0], [-wn * wn, -2.0 * zeta * wn, wn * wn, 0.0],
                            [0.0, 0.0, 0.0, 1.0], [0.0, 0.0, 0.0, 0.0]])
        self._phi_cache: dict[int, np.ndarray] = {}
        # scipy (~0.5 s to import here) only where an emulator is built: the bridge, the
        # orchestrator and the CLI import this package for its names and never step one
        from scipy.linalg import expm
        self._expm = expm
        self._zero6 = np.zeros(6)
        self._slope_key: tuple[int, int] | None = None  # (start, end) ns of the segment whose slope is cached
        self._slope: np.ndarray = self._zero6

    @property
    def limits(self):
        """``LimitCounts`` of the platform-side limiter."""
        return self.limiter.counts

    @property
    def time_ns(self) -> int:
        """Output time of the last ``motion`` query (or the start time), ns."""
        return self._time_ns

    def needed_before_ns(self, t_ns: int) -> int:
        """Commands stamped strictly before this bound (ns) must be given before ``motion(t)``."""
        return int(t_ns) - self._delay_ns + self._period_ns

    def command(self, stamp: float, pose) -> LimitResult:
        """Queue the desired pose (6,) (m, rad) for sim time ``stamp`` (s).

        Raises LateCommandError if stamps do not increase or the command would change motion
        already reported; CueSimError for a bad pose. Returns what the platform limiter did.
        """
        stamp_ns = seconds_to_ns(stamp)
        pose = as_pose("pose", pose)
        last_tau = self._tau[-1]
        if stamp_ns <= last_tau:
            raise LateCommandError(f"command stamp {stamp_ns} ns does not follow the previous one ({last_tau} ns)")
        start = max(last_tau, stamp_ns - self._period_ns)
        if start < self._time_ns - self._delay_ns:
            raise LateCommandError(f"command stamped {stamp_ns} ns arrived after motion up to "
                                   f"{self._time_ns} ns that it would change was reported")
        result = self.limiter.limit(pose, (stamp_ns - start) / NS_PER_S)
        if start > last_tau:
            self._tau.append(start)
            self._value.append(self._value[-1])
        self._tau.append(stamp_ns)
        self._value.append(result.pose)
        return result

    def _phi(self, dt_ns: int) -> np.ndarray:
        phi = self._phi_cache.get(dt_ns)
        if phi is None:
            if len(self._phi_cache) > 512:      # irregular query times: keep the cache bounded
                self._phi_cache.clear()
            phi = self._phi_cache[dt_ns] = self._expm(self._a * (dt_ns / NS_PER_S))
        return phi

    def _input(self, index: int, tau: int) -> tuple[np.ndarray, np.ndarray]:
        """u(tau) and its slope (per s) on the segment starting at vertex ``index``."""
        if index + 1 >= len(self._tau):
            return self._value[index], self._zero6
        t0, t1 = self._tau[index], self._tau[index + 1]
        key = (t0, t1)
        if self._slope_key != key:  # one slope per segment, not two per motion query
            self._slope = (self._value[index + 1] - self._value[index]) * (NS_PER_S / (t1 - t0))
            self._slope_key = key
        slope = self._slope
        return self._value[index] + slope * ((tau - t0) / NS_PER_S), slope

    def motion(self, t: float) -> PlatformMotion:
        """True platform-centre motion at sim time t (s), t not before the previous query."""
        t_ns = seconds_to_ns(t)
        if t_ns < self._time_ns:
            raise CueSimError(f"motion time {t_ns} ns is before the previous query ({self._time_ns} ns)")
        tau, target = self._time_ns - self._delay_ns, t_ns - self._delay_ns
        while tau < target:
            while self._segment + 1 < len(self._tau) and self._tau[self._segment + 1] <= tau:
                self._segment += 1
            end = target
            if self._segment + 1 < len(self._tau):
                end = min(end, self._tau[self._segment + 1])
            u, slope = self._input(self._segment, tau)
            state = self._phi(end - tau) @ np.array((self._x, self._v, u, slope))
            self._x, self._v = state[0], state[1]  # rows of a fresh array, never modified in place
            tau = end
        self._time_ns = t_ns
        while self._segment + 1 < len(self._tau) and self._tau[self._segment + 1] <= tau:
            self._segment += 1
        if self._segment > 64:                    # drop the polyline's past, keep the current vertex
            del self._tau[:self._segment], self._value[:self._segment]
            self._segment = 0
        u, _ = self._input(self._segment, tau)
        # acc = wn^2 (u - x) - 2 zeta wn v per axis, on Python floats (the numpy form's operations)
        wn2, damping = self._wn2, self._damping
        x, v = self._x.tolist(), self._v.tolist()
        acc = [wn2 * (a - b) - damping * c for a, b, c in zip(u.tolist(), x, v)]
        return PlatformMotion._build(t_ns, self._x, self._v, np.array(acc), (x, v, acc))
