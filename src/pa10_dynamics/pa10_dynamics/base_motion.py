"""Prescribed 6-DOF motion of the arm base (frame 0), thesis section 7.3.1.

The arm base stands on the platform at ``offset_x`` = rX along the platform x axis (eq. 7.33):

    A_p = Trans(x, y, z) Rot(Z, yaw) Rot(Y, pitch) Rot(X, roll) Trans(rX, 0, 0)

(``from_roll_pitch`` is eq. 7.33 itself: x = y = z = yaw = 0). A ``BaseMotion`` holds the arm base's
pose, twist and acceleration in the WORLD frame and, precomputed once, the same motion in the form a
Pinocchio free-flyer root takes it (configuration, body twist in the LOCAL frame, and the SPATIAL
acceleration in the local frame: a_lin = R^T p_ddot - omega_local x v_local, not the classical one).
"""
from __future__ import annotations

import functools
import math

import numpy as np
import pinocchio as pin

from .errors import DynamicsError

_EX, _EY, _EZ = np.eye(3)


def _rot_x(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _rot_y(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rot_z(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _vector(name: str, value, n: int = 3) -> np.ndarray:
    if type(value) is np.ndarray and value.dtype == np.float64 and value.shape == (n,):
        array = value  # the per-cycle case: no conversion (asarray would not copy either)
    else:
        array = np.asarray(value, dtype=float)
        if array.shape != (n,):
            raise DynamicsError(f"{name} must have shape ({n},), got {array.shape}")
    # Python floats: several times cheaper than np.isfinite(...).all() on 3 elements
    if not all(map(math.isfinite, array.tolist())):
        raise DynamicsError(f"{name} must be finite, got {array.tolist()}")
    return array


_FLOAT64 = np.dtype(np.float64)


def _is_float_array(value, shape: tuple) -> bool:
    """value is a float64 ndarray of that shape (the per-cycle inputs; anything else takes the
    converting, checking path)."""
    return type(value) is np.ndarray and value.dtype is _FLOAT64 and value.shape == shape


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b for 3-vectors (numpy.cross costs ten times more at this size)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _cross_list(a, b) -> list:
    """a x b for 3-vectors given as Python float sequences (same IEEE arithmetic as ``_cross``)."""
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def _rotation_error(rows) -> str | None:
    """Why the (3, 3) rows (Python floats, finite) are not a rotation, or None. R^T R = I (columns
    orthonormal, 1e-6) and det R = +1, on Python floats (a 3x3 check in numpy costs ~10 us, this ~1 us)."""
    (a, b, c), (d, e, f), (g, h, i) = rows
    if (abs(a * a + d * d + g * g - 1.0) > 1e-6 or abs(b * b + e * e + h * h - 1.0) > 1e-6
            or abs(c * c + f * f + i * i - 1.0) > 1e-6 or abs(a * b + d * e + g * h) > 1e-6
            or abs(a * c + d * f + g * i) > 1e-6 or abs(b * c + e * f + h * i) > 1e-6
            or a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g) < 0.0):   # det R
        return "is not a rotation matrix"
    return None


def _rotation(name: str, value) -> np.ndarray:
    rotation = np.asarray(value, dtype=float)
    if rotation.shape != (3, 3):
        raise DynamicsError(f"{name} must be a finite (3, 3) rotation matrix")
    rows = rotation.tolist()
    if not all(map(math.isfinite, rows[0] + rows[1] + rows[2])):
        raise DynamicsError(f"{name} must be a finite (3, 3) rotation matrix")
    error = _rotation_error(rows)
    if error is not None:
        raise DynamicsError(f"{name} {error}")
    return rotation


_PLATFORM_VECTORS = ("position_platform_in_world", "linear_velocity_in_world", "angular_velocity_in_world",
                     "linear_acceleration_in_world", "angular_acceleration_in_world")


@functools.lru_cache(maxsize=1)
def _data_file_offset() -> float:
    from .parameters import PA10Parameters  # the data file's rX (an assumption, see there)

    return PA10Parameters.default().offset_x


def _default_offset(offset_x):
    if offset_x is None:
        return _data_file_offset()
    offset_x = float(offset_x)
    if not math.isfinite(offset_x):
        raise DynamicsError(f"offset_x must be finite, got {offset_x}")
    return offset_x


class BaseMotion:
    """Motion of the arm base frame 0 in the world frame (all vectors world frame, SI units).

    Attributes:
        rotation_base_in_world (3, 3), position_base_in_world (3,) m,
        linear_velocity_base_in_world (3,) m/s, angular_velocity_base_in_world (3,) rad/s,
        linear_acceleration_base_in_world (3,) m/s^2 (classical: second derivative of the position),
        angular_acceleration_base_in_world (3,) rad/s^2.
    """

    __slots__ = (
        "rotation_base_in_world", "position_base_in_world", "linear_velocity_base_in_world",
        "angular_velocity_base_in_world", "linear_acceleration_base_in_world",
        "angular_acceleration_base_in_world", "_free_flyer", "_ff_configuration", "_is_fixed", "_frozen",
        "_extrapolated",
    )

    def __init__(self, rotation_base_in_world, position_base_in_world, linear_velocity_base_in_world,
                 angular_velocity_base_in_world, linear_acceleration_base_in_world,
                 angular_acceleration_base_in_world):
        self._set(_rotation("rotation_base_in_world", rotation_base_in_world),
                  _vector("position_base_in_world", position_base_in_world),
                  _vector("linear_velocity_base_in_world", linear_velocity_base_in_world),
                  _vector("angular_velocity_base_in_world", angular_velocity_base_in_world),
                  _vector("linear_acceleration_base_in_world", linear_acceleration_base_in_world),
                  _vector("angular_acceleration_base_in_world", angular_acceleration_base_in_world))

    @classmethod
    def _trusted(cls, r, p, v, w, a, dw) -> BaseMotion:
        """Construct from values this module computed from checked inputs (no second check)."""
        motion = cls.__new__(cls)
        motion._set(r, p, v, w, a, dw)
        return motion

    def _set(self, r, p, v, w, a, dw) -> None:
        self.rotation_base_in_world, self.position_base_in_world = r, p
        self.linear_velocity_base_in_world, self.angular_velocity_base_in_world = v, w
        self.linear_acceleration_base_in_world, self.angular_acceleration_base_in_world = a, dw
        # Derived on first use: a motion that is only extrapolated (the simulator's input sample)
        # or only read never pays for them.
        self._free_flyer: tuple[np.ndarray, np.ndarray] | None = None
        self._ff_configuration: np.ndarray | None = None  # apart: the compiled terms never need the quaternion
        self._is_fixed: bool | None = None
        self._frozen = False
        self._extrapolated: tuple[float, BaseMotion] | None = None  # memo of a frozen motion's last extrapolation

    def freeze(self) -> BaseMotion:
        """Make this motion immutable and shareable; returns it.

        Its arrays become read-only (an in-place write by a consumer raises instead of changing
        another run's input), and so do the arrays it derives later (free-flyer form,
        extrapolations). A frozen motion memoises its last ``extrapolate(dt)``: the simulator's
        midpoint sample of a shared motion (pa10_lab's platform tape, the same motion for
        every configuration of a campaign) is computed once. Values are unchanged.
        """
        if not self._frozen:
            for array in (self.rotation_base_in_world, self.position_base_in_world,
                          self.linear_velocity_base_in_world, self.angular_velocity_base_in_world,
                          self.linear_acceleration_base_in_world, self.angular_acceleration_base_in_world):
                array.setflags(write=False)
            for derived in (*(self._free_flyer or ()), self._ff_configuration):
                if derived is not None:
                    derived.setflags(write=False)
            self._frozen = True
        return self

    @property
    def frozen(self) -> bool:
        """True once ``freeze()`` made the motion read-only."""
        return self._frozen

    def _free_flyer_form(self) -> tuple:
        """The Pinocchio free-flyer motion, computed once: body twist (6,) in the LOCAL frame,
        spatial acceleration (6,) in the local frame. The model's hot path only copies these."""
        if self._free_flyer is None:
            r, v, w = self.rotation_base_in_world, self.linear_velocity_base_in_world, self.angular_velocity_base_in_world
            rt = r.T
            v_local, w_local = rt @ v, rt @ w
            self._free_flyer = (
                np.concatenate((v_local, w_local)),
                np.concatenate((rt @ self.linear_acceleration_base_in_world - _cross(w_local, v_local),
                                rt @ self.angular_acceleration_base_in_world)),
            )
            if self._frozen:
                for array in self._free_flyer:
                    array.setflags(write=False)
        return self._free_flyer

    @property
    def ff_configuration(self) -> np.ndarray:
        """Free-flyer configuration (7,): base position in world (m), quaternion (x, y, z, w)."""
        if self._ff_configuration is None:
            self._ff_configuration = np.concatenate((self.position_base_in_world,
                                                     pin.Quaternion(self.rotation_base_in_world).coeffs()))
            if self._frozen:
                self._ff_configuration.setflags(write=False)
        return self._ff_configuration

    @property
    def ff_velocity(self) -> np.ndarray:
        """Free-flyer twist (6,): linear (m/s) and angular (rad/s) velocity in the base frame."""
        return self._free_flyer_form()[0]

    @property
    def ff_acceleration(self) -> np.ndarray:
        """Free-flyer spatial acceleration (6,) in the base frame (m/s^2, rad/s^2)."""
        return self._free_flyer_form()[1]

    @property
    def is_fixed(self) -> bool:
        """True for the level fixed base (identity pose, no motion)."""
        if self._is_fixed is None:
            # With R = I the local-frame twist and acceleration are the world ones, so "no motion"
            # is the world vectors being zero (what the free-flyer form would say, without it).
            self._is_fixed = bool(
                self.rotation_base_in_world.tolist() == [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
                and not any(self.position_base_in_world.tolist() + self.linear_velocity_base_in_world.tolist()
                            + self.angular_velocity_base_in_world.tolist()
                            + self.linear_acceleration_base_in_world.tolist()
                            + self.angular_acceleration_base_in_world.tolist()))
        return self._is_fixed

    # -- constructors --------------------------------------------------------------------------
    @classmethod
    def fixed(cls) -> BaseMotion:
        """The level, fixed base: frame 0 = world."""
        zero = np.zeros(3)
        return cls(np.eye(3), zero, zero, zero, zero, zero)

    @classmethod
    def from_platform(cls, rotation_platform_in_world, position_platform_in_world, linear_velocity_in_world,
                      angular_velocity_in_world, linear_acceleration_in_world, angular_acceleration_in_world,
                      offset_x=None) -> BaseMotion:
        """Arm-base motion from the platform-centre motion (world-frame vectors of the centre).

        The base sits at r = R (rX, 0, 0) from the centre on the same rigid body:
        p0 = p + r, v0 = v + w x r, a0 = a + dw x r + w x (w x r).
        """
        vectors = (position_platform_in_world, linear_velocity_in_world, angular_velocity_in_world,
                   linear_acceleration_in_world, angular_acceleration_in_world)
        p, v, w, a, dw = vectors
        if (_is_float_array(rotation_platform_in_world, (3, 3)) and _is_float_array(p, (3,))
                and _is_float_array(v, (3,)) and _is_float_array(w, (3,)) and _is_float_array(a, (3,))
                and _is_float_array(dw, (3,))):
            # The per-cycle case (float64 arrays, e.g. the emulator's PlatformMotion): one finite
            # check over all 24 numbers and the rotation check, on Python floats. A non-finite sum
            # (a NaN or Inf, or finite values overflowing) falls back to the argument-naming checks.
            rows = rotation_platform_in_world.tolist()
            lists = [p.tolist(), v.tolist(), w.tolist(), a.tolist(), dw.tolist()]
            if math.isfinite(sum(rows[0] + rows[1] + rows[2] + lists[0] + lists[1] + lists[2] + lists[3] + lists[4])):
                if _rotation_error(rows) is None:
                    return cls._from_checked_platform(rotation_platform_in_world, rows, lists, w, dw,
                                                      _default_offset(offset_x))
        r_p = _rotation("rotation_platform_in_world", rotation_platform_in_world)
        checked = [_vector(name, value) for name, value in zip(_PLATFORM_VECTORS, vectors)]
        return cls._from_checked_platform(r_p, r_p.tolist(), [x.tolist() for x in checked], checked[2], checked[4],
                                          _default_offset(offset_x))

    @classmethod
    def _from_checked_platform(cls, r_p, rows, lists, w, dw, offset_x: float) -> BaseMotion:
        """r_p (3, 3) and its rows as lists; lists: p, v, w, a, dw as Python float lists; w, dw the
        arrays themselves (kept as the base's angular velocity and acceleration)."""
        # On Python floats (the same IEEE operations as the numpy form, bit for bit, at a third
        # of the cost for 3-vectors).
        arm = [row[0] * offset_x for row in rows]
        p_list, v_list, w_list, a_list, dw_list = lists
        w_x_arm = _cross_list(w_list, arm)
        dw_x_arm, w_x_w_x_arm = _cross_list(dw_list, arm), _cross_list(w_list, w_x_arm)
        return cls._trusted(r_p, np.array([p_list[0] + arm[0], p_list[1] + arm[1], p_list[2] + arm[2]]),
                            np.array([v_list[0] + w_x_arm[0], v_list[1] + w_x_arm[1], v_list[2] + w_x_arm[2]]), w,
                            np.array([a_list[i] + dw_x_arm[i] + w_x_w_x_arm[i] for i in range(3)]), dw)

    @classmethod
    def from_cuesim(cls, pose, rate=(0.0,) * 6, acc=(0.0,) * 6, offset_x=None) -> BaseMotion:
        """Arm-base motion from a CueSim pose (x, y, z, roll, pitch, yaw) of the platform centre
        and its first and second time derivatives (m, rad, /s, /s^2).

        R = Rz(yaw) Ry(pitch) Rx(roll): the 6-DOF generalisation of eq. 7.33 (reference sheet).
        Angular velocity w = yaw' ez + Rz (pitch' ey + Ry roll' ex); its derivative by the product rule.
        """
        pose, rate, acc = _vector("pose", pose, 6), _vector("rate", rate, 6), _vector("acc", acc, 6)
        x, y, z, roll, pitch, yaw = pose.tolist()
        dx, dy, dz, d_roll, d_pitch, d_yaw = rate.tolist()
        ddx, ddy, ddz, dd_roll, dd_pitch, dd_yaw = acc.tolist()
        # Python floats (a 3x3 numpy product costs ~1 us, the numpy form of this ~60 us in all):
        # R = Rz Ry Rx entry by entry, and with ry_ex = Ry ex = (cp, 0, -sp)
        cr, sr, cp, sp, cy, sy = (math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch),
                                  math.cos(yaw), math.sin(yaw))
        rows = [[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                [-sp, cp * sr, cp * cr]]
        # inner = pitch' ey + Ry ex roll' (the rates in the yawed frame), w = yaw' ez + Rz inner
        inner = (cp * d_roll, d_pitch, -sp * d_roll)
        w = [cy * inner[0] - sy * inner[1], sy * inner[0] + cy * inner[1], d_yaw + inner[2]]
        # d_inner = pitch'' ey + Ry ex roll'' + (pitch' ey) x (Ry ex roll'');
        # dw = yaw'' ez + Rz d_inner + (yaw' ez) x (Rz inner)
        rz_inner = (w[0], w[1])
        d_inner = (cp * dd_roll + d_pitch * (-sp * d_roll), dd_pitch, -sp * dd_roll - d_pitch * (cp * d_roll))
        dw = [cy * d_inner[0] - sy * d_inner[1] - d_yaw * rz_inner[1],
              sy * d_inner[0] + cy * d_inner[1] + d_yaw * rz_inner[0],
              dd_yaw + d_inner[2]]
        return cls._from_checked_platform(np.array(rows), rows, [[x, y, z], [dx, dy, dz], w, [ddx, ddy, ddz], dw],
                                          np.array(w), np.array(dw), _default_offset(offset_x))

    @classmethod
    def from_roll_pitch(cls, roll, pitch, roll_rate=0.0, pitch_rate=0.0, roll_acc=0.0, pitch_acc=0.0,
                        offset_x=None) -> BaseMotion:
        """Eq. 7.33: A_p = Rot(Y, pitch) Rot(X, roll) Trans(rX, 0, 0), platform centre fixed (rad, rad/s, rad/s^2)."""
        return cls.from_cuesim(
            (0.0, 0.0, 0.0, roll, pitch, 0.0),
            (0.0, 0.0, 0.0, roll_rate, pitch_rate, 0.0),
            (0.0, 0.0, 0.0, roll_acc, pitch_acc, 0.0),
            offset_x,
        )

    # -- uses ----------------------------------------------------------------------------------
    def gravity_in_base(self, g_world=(0.0, 0.0, -9.81)) -> np.ndarray:
        """The world gravity vector expressed in the arm base frame, R^T g (eq. 7.31), m/s^2."""
        return self.rotation_base_in_world.T @ _vector("g_world", g_world)

    def homogeneous(self) -> np.ndarray:
        """A_p as a 4x4 matrix: the arm base frame in the world."""
        a_p = np.eye(4)
        a_p[:3, :3], a_p[:3, 3] = self.rotation_base_in_world, self.position_base_in_world
        return a_p

    def extrapolate(self, dt: float) -> BaseMotion:
        """The motion ``dt`` seconds later, at constant linear and angular acceleration.

        Second order in dt; the simulator uses it inside one 2 ms control step.
        """
        if not (isinstance(dt, (int, float)) and math.isfinite(dt)):
            raise DynamicsError(f"dt must be a finite number of seconds, got {dt!r}")
        memo = self._extrapolated
        if memo is not None and memo[0] == dt:
            return memo[1]
        # Python floats, the same IEEE operations in the same order as the vector form
        # w dt + dw dt^2 / 2, p + v dt + a dt^2 / 2, v + a dt, w + dw dt (bit for bit, 3x cheaper).
        w, dw = self.angular_velocity_base_in_world.tolist(), self.angular_acceleration_base_in_world.tolist()
        v, a = self.linear_velocity_base_in_world.tolist(), self.linear_acceleration_base_in_world.tolist()
        p = self.position_base_in_world.tolist()
        turn = np.array([w[i] * dt + 0.5 * dw[i] * dt * dt for i in range(3)])
        rotation = pin.exp3(turn) @ self.rotation_base_in_world
        later = BaseMotion._trusted(rotation, np.array([p[i] + v[i] * dt + 0.5 * a[i] * dt * dt for i in range(3)]),
                                    np.array([v[i] + a[i] * dt for i in range(3)]),
                                    np.array([w[i] + dw[i] * dt for i in range(3)]),
                                    self.linear_acceleration_base_in_world, self.angular_acceleration_base_in_world)
        if self._frozen:
            # a shared motion: its extrapolation is shared too, read-only like it
            self._extrapolated = (dt, later.freeze())
        return later

    def __repr__(self) -> str:
        rpy = pin.rpy.matrixToRpy(self.rotation_base_in_world)
        return (f"BaseMotion(position={self.position_base_in_world.round(4).tolist()}, "
                f"rpy={rpy.round(4).tolist()}, w={self.angular_velocity_base_in_world.round(4).tolist()})")
