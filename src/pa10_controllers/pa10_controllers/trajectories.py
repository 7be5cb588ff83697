"""Reference joint trajectories of section 5.2 (eqs. 5.24-5.28, Table 5.3) and a hold.

Every trajectory has `sample(t) -> (q_d, qd_d, qdd_d)`: desired joint position [rad], velocity
[rad/s] and acceleration [rad/s^2], analytic, t in seconds since the trajectory started.
For t < 0 the trajectory holds its start. The gentle start (project choice, data file
`ramp_time_s`) fades the motion in: q_d = q0 + b(t) f(t) with the quintic blend b
(b = b' = b'' = 0 at t = 0, b = 1 from ramp_time_s on), so the commanded torque does not step
at t = 0; ramp_time_s = 0 gives the pure thesis equations.
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt

from pa10_dynamics import JOINT_NAMES  # ('S1', 'S2', 'E1', 'E2', 'W1', 'W2'), one source of truth

from . import _checks
from .config import load_data
from .errors import ControllerError

Vec = npt.NDArray[np.float64]


def _joint_index(joint: object) -> int:
    if isinstance(joint, str):
        if joint not in JOINT_NAMES:
            raise ControllerError(f"joint: unknown {joint!r}; valid: {', '.join(JOINT_NAMES)}")
        return JOINT_NAMES.index(joint)
    if isinstance(joint, (int, np.integer)) and not isinstance(joint, bool) and 0 <= joint < 6:
        return int(joint)
    raise ControllerError(f"joint: expected one of {', '.join(JOINT_NAMES)} or 0..5, got {joint!r}")


class Trajectory:
    """Cosine / step trajectory family of eqs. 5.24-5.28 (one shape for all of them).

    Joint i follows R_i (cos(omega_i t) - 1) when it is a sine joint, R_i 1(t - Delta_i) when it
    is a step joint; every joint is offset by q0_i [rad].
    """

    def __init__(self, name: str, range_rad: Vec, omega_radps: Vec, delay_s: Vec, step_mask: npt.NDArray[np.bool_],
                 q0_rad: Vec, ramp_time_s: float):
        self.name = name
        self.range_rad = range_rad
        self.omega_radps = omega_radps
        self.delay_s = delay_s
        self.step_mask = step_mask
        self.q0_rad = q0_rad
        self.ramp_time_s = ramp_time_s
        for array in (range_rad, omega_radps, delay_s, step_mask, q0_rad):
            array.setflags(write=False)
        sine = np.where(step_mask, 0.0, range_rad)
        # One cosine call per sample: cos(omega t + (0, -pi/2, 0)) gives (cos, sin, cos) and
        # (q, qd, qdd) = coefficient * that + offset, stacked as the rows of a (3, 6) array.
        self._omega3 = np.array([omega_radps] * 3)
        self._shift3 = np.array([np.zeros(6), np.full(6, -0.5 * math.pi), np.zeros(6)])
        self._coef3 = np.array([sine, -sine * omega_radps, -sine * omega_radps ** 2])
        self._offset3 = np.array([q0_rad - sine, np.zeros(6), np.zeros(6)])  # q = q0 + R (cos - 1)
        self._moving = bool(np.any(range_rad != 0.0))
        self._has_steps = bool(step_mask.any())
        self._step_range = np.where(step_mask, range_rad, 0.0)
        self._zero = np.zeros(6)

    def sample(self, t: float) -> tuple[Vec, Vec, Vec]:
        """(q_d [rad], qd_d [rad/s], qdd_d [rad/s^2]) at time t [s] (eqs. 5.24-5.28)."""
        t = float(t)
        if not math.isfinite(t):
            raise ControllerError(f"t: must be finite, got {t}")
        if t <= 0.0 or not self._moving:
            return self.q0_rad.copy(), self._zero.copy(), self._zero.copy()
        # in place on the one fresh array (the same operations; no temporaries)
        out = self._omega3 * t
        out += self._shift3
        np.cos(out, out=out)
        out *= self._coef3
        out += self._offset3
        q, qd, qdd = out[0], out[1], out[2]
        if self._has_steps:
            q = q + np.where(t >= self.delay_s, self._step_range, 0.0)
        ramp = self.ramp_time_s
        if ramp > 0.0 and t < ramp:
            # quintic blend b(s), s = t / ramp, of the motion f = q - q0: q = q0 + b f, and qd,
            # qdd follow by the product rule
            f = q - self.q0_rad
            s = t / ramp
            b = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)
            bd = 30.0 * s * s * (1.0 - s) ** 2 / ramp
            bdd = 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s) / (ramp * ramp)
            return self.q0_rad + b * f, bd * f + b * qd, bdd * f + 2.0 * bd * qd + b * qdd
        return q, qd, qdd


def _masks(name: str, joint: object) -> npt.NDArray[np.bool_]:
    if name in ("ssine", "sine"):
        return np.zeros(6, dtype=bool)
    if name in ("sstep", "dstep"):
        return np.ones(6, dtype=bool)
    mask = np.zeros(6, dtype=bool)
    mask[_joint_index(joint)] = True  # asinestep: joint k steps, the others follow sine
    return mask


_DESCRIPTIONS = {
    "ssine": "eq. 5.24: every joint R_i (cos(omega_1 t) - 1), one period",
    "sine": "eq. 5.25: every joint R_i (cos(omega_i t) - 1)",
    "sstep": "eq. 5.26: every joint R_i 1(t - Delta_1)",
    "dstep": "eq. 5.27: joint i R_i 1(t - Delta_i)",
    "asinestep": "eq. 5.28: joint k R_k 1(t - Delta_k), the others sine (eq. 5.25)",
    "hold": "constant position q0 (zero velocity and acceleration)",
}


def trajectory_names() -> tuple[str, ...]:
    """Every registered trajectory name."""
    return tuple(_DESCRIPTIONS)


def make_trajectory(name: str, *, joint: object = None, q0_rad: Any = None, ramp_time_s: float | None = None,
                    range_rad: Any = None, period_s: Any = None, delay_s: Any = None) -> Trajectory:
    """Build a reference trajectory by name (see `trajectory_names()`).

    joint: stepping joint of asinestep (name 'S1'..'W2' or index 0..5; default from the data
    file, E1). q0_rad: (6,) offset / hold position [rad], default zeros. ramp_time_s: gentle
    start [s] (default data file, 0 = none). range_rad, period_s, delay_s: Table 5.3 overrides.
    """
    if name not in _DESCRIPTIONS:
        raise ControllerError(f"unknown trajectory {name!r}; valid: {', '.join(_DESCRIPTIONS)}")
    data = load_data()["trajectories"]
    r = _checks.vector("range_rad", data["range_rad"] if range_rad is None else range_rad, 6)
    period = _checks.vector("period_s", data["period_s"] if period_s is None else period_s, 6,
                            positive=True)
    delay = _checks.vector("delay_s", data["delay_s"] if delay_s is None else delay_s, 6,
                           nonnegative=True)
    q0 = np.zeros(6) if q0_rad is None else _checks.vector("q0_rad", q0_rad, 6)
    ramp = _checks.scalar("ramp_time_s", data["ramp_time_s"] if ramp_time_s is None
                          else ramp_time_s, minimum=0.0, maximum=60.0)
    if joint is None:
        joint = data["asinestep_joint"]
    mask = _masks(name, joint) if name != "hold" else np.ones(6, dtype=bool)
    omega = 2.0 * math.pi / period
    if name == "ssine":
        omega = np.full(6, omega[0])  # eq. 5.24: omega_1 for every joint
    if name == "sstep":
        delay = np.full(6, delay[0])  # eq. 5.26: Delta_1 for every joint
    if name == "hold":
        r = np.zeros(6)
    return Trajectory(name, r, omega, delay, mask, q0, ramp)
