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


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b for 3-vectors (numpy.cross costs ten times more at this size)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _cross_list(a, b) -> list:
    """a x b for 3-vectors given as Python float sequences (same IEEE arithmetic as ``_cross``)."""
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def _rotation(name: str, value) -> np.ndarray:
    rotation = np.asarray(value, dtype=float)
    if rotation.shape != (3, 3):
        raise DynamicsError(f"{name} must be a finite (3, 3) rotation matrix")
    rows = rotation.tolist()
    (a, b, c), (d, e, f), (g, h, i) = rows
    if not all(map(math.isfinite, (a, b, c, d, e, f, g, h, i))):
        raise DynamicsError(f"{name} must be a finite (3, 3) rotation matrix")
    # R^T R = I (columns orthonormal, 1e-6) and det R = +1, on Python floats (a 3x3 check in
    # numpy costs ~10 us, this ~2 us)
    c0, c1, c2 = (a, d, g), (b, e, h), (c, f, i)
    gram = (a * a + d * d + g * g - 1.0, b * b + e * e + h * h - 1.0, c * c + f * f + i * i - 1.0,
            a * b + d * e + g * h, a * c + d * f + g * i, b * c + e * f + h * i)
    if max(map(abs, gram)) > 1e-6 or sum(x * y for x, y in zip(_cross_list(c0, c1), c2)) < 0.0:
        raise DynamicsError(f"{name} is not a rotation matrix")
    return rotation


@functools.lru_cache(maxsize=1)
def _data_file_offset() -> float:
    from .parameters import PA10Parameters  # the data file's rX (an assumption, see there)

    return PA10Parameters.default().offset_x


def _default_offset(offset_x):
    if offset_x is None:
        return _data_file_offset()
    offset_x = float(offset_x)
    if not np.isfinite(offset_x):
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
        "angular_acceleration_base_in_world", "_free_flyer", "_is_fixed",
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
    def _trusted(cls, r, p, v, w, a, dw) -> "BaseMotion":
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
        self._free_flyer = None
        self._is_fixed = None

    def _free_flyer_form(self) -> tuple:
        """The Pinocchio free-flyer form, computed once: configuration (7,) (position, quaternion
        xyzw), body twist (6,) in the LOCAL frame, spatial acceleration (6,) in the local frame.
        The model's hot path only copies these."""
        if self._free_flyer is None:
            r, v, w = self.rotation_base_in_world, self.linear_velocity_base_in_world, self.angular_velocity_base_in_world
            rt = r.T
            v_local, w_local = rt @ v, rt @ w
            self._free_flyer = (
                np.concatenate((self.position_base_in_world, pin.Quaternion(r).coeffs())),
                np.concatenate((v_local, w_local)),
                np.concatenate((rt @ self.linear_acceleration_base_in_world - _cross(w_local, v_local),
                                rt @ self.angular_acceleration_base_in_world)),
            )
        return self._free_flyer

    @property
    def ff_configuration(self) -> np.ndarray:
        """Free-flyer configuration (7,): base position in world (m), quaternion (x, y, z, w)."""
        return self._free_flyer_form()[0]

    @property
    def ff_velocity(self) -> np.ndarray:
        """Free-flyer twist (6,): linear (m/s) and angular (rad/s) velocity in the base frame."""
        return self._free_flyer_form()[1]

    @property
    def ff_acceleration(self) -> np.ndarray:
        """Free-flyer spatial acceleration (6,) in the base frame (m/s^2, rad/s^2)."""
        return self._free_flyer_form()[2]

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
    def fixed(cls) -> "BaseMotion":
        """The level, fixed base: frame 0 = world."""
        zero = np.zeros(3)
        return cls(np.eye(3), zero, zero, zero, zero, zero)

    @classmethod
    def from_platform(cls, rotation_platform_in_world, position_platform_in_world, linear_velocity_in_world,
                      angular_velocity_in_world, linear_acceleration_in_world, angular_acceleration_in_world,
                      offset_x=None) -> "BaseMotion":
        """Arm-base motion from the platform-centre motion (world-frame vectors of the centre).

        The base sits at r = R (rX, 0, 0) from the centre on the same rigid body:
        p0 = p + r, v0 = v + w x r, a0 = a + dw x r + w x (w x r).
        """
        r_p = _rotation("rotation_platform_in_world", rotation_platform_in_world)
        p = _vector("position_platform_in_world", position_platform_in_world)
        v = _vector("linear_velocity_in_world", linear_velocity_in_world)
        w = _vector("angular_velocity_in_world", angular_velocity_in_world)
        a = _vector("linear_acceleration_in_world", linear_acceleration_in_world)
        dw = _vector("angular_acceleration_in_world", angular_acceleration_in_world)
        return cls._from_checked_platform(r_p, p, v, w, a, dw, _default_offset(offset_x))

    @classmethod
    def _from_checked_platform(cls, r_p, p, v, w, a, dw, offset_x: float) -> "BaseMotion":
        # On Python floats (the same IEEE operations as the numpy form, bit for bit, at a third
        # of the cost for 3-vectors).
        arm = [row[0] * offset_x for row in r_p.tolist()]
        w_list, dw_list = w.tolist(), dw.tolist()
        w_x_arm = _cross_list(w_list, arm)
        dw_x_arm, w_x_w_x_arm = _cross_list(dw_list, arm), _cross_list(w_list, w_x_arm)
        p_list, v_list, a_list = p.tolist(), v.tolist(), a.tolist()
        return cls._trusted(r_p, np.array([p_list[i] + arm[i] for i in range(3)]),
                            np.array([v_list[i] + w_x_arm[i] for i in range(3)]), w,
                            np.array([a_list[i] + dw_x_arm[i] + w_x_w_x_arm[i] for i in range(3)]), dw)

    @classmethod
    def from_cuesim(cls, pose, rate=(0.0,) * 6, acc=(0.0,) * 6, offset_x=None) -> "BaseMotion":
        """Arm-base motion from a CueSim pose (x, y, z, roll, pitch, yaw) of the platform centre
        and its first and second time derivatives (m, rad, /s, /s^2).

        R = Rz(yaw) Ry(pitch) Rx(roll): the 6-DOF generalisation of eq. 7.33 (reference sheet).
        Angular velocity w = yaw' ez + Rz (pitch' ey + Ry roll' ex); its derivative by the product rule.
        """
        pose, rate, acc = _vector("pose", pose, 6), _vector("rate", rate, 6), _vector("acc", acc, 6)
        roll, pitch, yaw = pose[3:]
        d_roll, d_pitch, d_yaw = rate[3:]
        dd_roll, dd_pitch, dd_yaw = acc[3:]
        rz, ry, rx = _rot_z(yaw), _rot_y(pitch), _rot_x(roll)
        rotation = rz @ ry @ rx
        inner = d_pitch * _EY + ry @ _EX * d_roll                     # (pitch, roll) rates in the yawed frame
        w = d_yaw * _EZ + rz @ inner
        d_inner = dd_pitch * _EY + ry @ _EX * dd_roll + _cross(d_pitch * _EY, ry @ _EX * d_roll)
        dw = dd_yaw * _EZ + rz @ d_inner + _cross(d_yaw * _EZ, rz @ inner)
        return cls._from_checked_platform(rotation, pose[:3], rate[:3], w, acc[:3], dw, _default_offset(offset_x))

    @classmethod
    def from_roll_pitch(cls, roll, pitch, roll_rate=0.0, pitch_rate=0.0, roll_acc=0.0, pitch_acc=0.0,
                        offset_x=None) -> "BaseMotion":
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

    def extrapolate(self, dt: float) -> "BaseMotion":
        """The motion ``dt`` seconds later, at constant linear and angular acceleration.

        Second order in dt; the simulator uses it inside one 2 ms control step.
        """
        if not (isinstance(dt, (int, float)) and math.isfinite(dt)):
            raise DynamicsError(f"dt must be a finite number of seconds, got {dt!r}")
        # Python floats, the same IEEE operations in the same order as the vector form
        # w dt + dw dt^2 / 2, p + v dt + a dt^2 / 2, v + a dt, w + dw dt (bit for bit, 3x cheaper).
        w, dw = self.angular_velocity_base_in_world.tolist(), self.angular_acceleration_base_in_world.tolist()
        v, a = self.linear_velocity_base_in_world.tolist(), self.linear_acceleration_base_in_world.tolist()
        p = self.position_base_in_world.tolist()
        turn = np.array([w[i] * dt + 0.5 * dw[i] * dt * dt for i in range(3)])
        rotation = pin.exp3(turn) @ self.rotation_base_in_world
        return BaseMotion._trusted(rotation, np.array([p[i] + v[i] * dt + 0.5 * a[i] * dt * dt for i in range(3)]),
                                   np.array([v[i] + a[i] * dt for i in range(3)]),
                                   np.array([w[i] + dw[i] * dt for i in range(3)]),
                                   self.linear_acceleration_base_in_world, self.angular_acceleration_base_in_world)

    def __repr__(self) -> str:
        rpy = pin.rpy.matrixToRpy(self.rotation_base_in_world)
        return (f"BaseMotion(position={self.position_base_in_world.round(4).tolist()}, "
                f"rpy={rpy.round(4).tolist()}, w={self.angular_velocity_base_in_world.round(4).tolist()})")
