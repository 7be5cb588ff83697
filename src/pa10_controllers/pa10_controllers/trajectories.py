"""Reference joint trajectories of section 5.2 (eqs. 5.24-5.28, Table 5.3) and a hold.

Every trajectory has `sample(t) -> (q_d, qd_d, qdd_d)`: desired joint position [rad], velocity
[rad/s] and acceleration [rad/s^2], analytic, t in seconds since the trajectory started.
For t < 0 the trajectory holds its start.

Gentle start (project choice, data file `ramp_time_s` = T): the thesis' equation q = q0 + f(t)
is run on a warped clock tau(t) whose rate rises smoothly from 0 to 1 over T:

    q_d(t) = q0 + f(tau(t)),   tau' = b(s),  b(s) = 10 s^3 - 15 s^4 + 6 s^5,  s = t / T,
    tau(t) = T (5/2 s^4 - 3 s^5 + s^6)  for 0 <= t < T,   tau(t) = t - T/2  for t >= T,
    qd_d = f'(tau) b(s),   qdd_d = f''(tau) b(s)^2 + f'(tau) b'(s) / T.

Since 0 <= b <= 1, |qd_d| never exceeds the equation's peak |R_i| omega_i (Table 8.2), and the
peak acceleration stays within about 6 % of R_i omega_i^2; q_d = q0 and qd_d = qdd_d = 0 at
t = 0 (b = b' = 0: no torque step), qd_d and qdd_d are continuous at t = T (b = 1, b' = 0).
From t = T on the reference is the thesis' equation exactly, delayed by the constant lag T/2
(`Trajectory.lag_s`); the steps of eqs. 5.26-5.28 are on the same clock, so they happen at
Delta_i + T/2, at the same phase of the other joints' sines as in the thesis. (The fade-in
before this one multiplied the motion by b, q = q0 + b f, which added b' f to the velocity:
peaks 8-41 % above Table 8.2 and about twice the acceleration.) ramp_time_s = 0 gives the
pure thesis equations, tau = t.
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

    Joint i follows R_i (cos(omega_i tau) - 1) when it is a sine joint, R_i 1(tau - Delta_i) when
    it is a step joint; every joint is offset by q0_i [rad]. tau is the gentle start's warped
    clock (module docstring; `clock`), tau = t when ramp_time_s = 0.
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
        self.lag_s = 0.5 * ramp_time_s  # from t = ramp_time_s on: q_d(t) = q0 + f(t - lag_s)
        for array in (range_rad, omega_radps, delay_s, step_mask, q0_rad):
            array.setflags(write=False)
        sine = np.where(step_mask, 0.0, range_rad)
        # One cosine call per sample: cos(omega tau + (0, -pi/2, 0)) gives (cos, sin, cos) and
        # (f, f', f'') = coefficient * that + offset, stacked as the rows of a (3, 6) array.
        self._omega3 = np.array([omega_radps] * 3)
        self._shift3 = np.array([np.zeros(6), np.full(6, -0.5 * math.pi), np.zeros(6)])
        self._coef3 = np.array([sine, -sine * omega_radps, -sine * omega_radps ** 2])
        self._offset3 = np.array([q0_rad - sine, np.zeros(6), np.zeros(6)])  # q = q0 + R (cos - 1)
        self._moving = bool(np.any(range_rad != 0.0))
        self._has_steps = bool(step_mask.any())
        self._step_range = np.where(step_mask, range_rad, 0.0)
        self._zero = np.zeros(6)

    def clock(self, t: float) -> tuple[float, float, float]:
        """The warped clock at t >= 0 [s]: (tau [s], tau' = b(s) [-], tau'' = b'(s) / T [1/s]).

        tau = T (5/2 s^4 - 3 s^5 + s^6), s = t / T, below T = ramp_time_s; tau = t - T/2 from T
        on; tau = t when T = 0.
        """
        ramp = self.ramp_time_s
        if ramp <= 0.0:
            return t, 1.0, 0.0
        if t >= ramp:
            return t - self.lag_s, 1.0, 0.0
        return ramp_clock(t / ramp, ramp)

    def sample(self, t: float) -> tuple[Vec, Vec, Vec]:
        """(q_d [rad], qd_d [rad/s], qdd_d [rad/s^2]) at time t [s] (eqs. 5.24-5.28 at tau(t))."""
        t = float(t)
        if not math.isfinite(t):
            raise ControllerError(f"t: must be finite, got {t}")
        if t <= 0.0 or not self._moving:
            return self.q0_rad.copy(), self._zero.copy(), self._zero.copy()
        tau, rate, rate_dot = self.clock(t)
        # in place on the one fresh array (the same operations; no temporaries)
        out = self._omega3 * tau
        out += self._shift3
        np.cos(out, out=out)
        out *= self._coef3
        out += self._offset3
        q, qd, qdd = out[0], out[1], out[2]
        if self._has_steps:
            q = q + np.where(tau >= self.delay_s, self._step_range, 0.0)
        if rate_dot != 0.0 or rate != 1.0:
            # inside the gentle start: chain rule through tau(t); qdd first, it needs f'(tau)
            qdd *= rate * rate
            qdd += rate_dot * qd
            qd *= rate
        return q, qd, qdd


def ramp_clock(s: Any, ramp: Any) -> tuple[Any, Any, Any]:
    """The warped clock inside the gentle start, s = t / T in [0, 1), T = ramp [s]: (tau [s],
    b(s), b'(s) / T [1/s]) (module docstring); floats, or arrays of a batch elementwise."""
    s3 = s * s * s
    tau = ramp * s3 * s * (2.5 - 3.0 * s + s * s)
    rate = s3 * (10.0 - 15.0 * s + 6.0 * s * s)
    rate_dot = 30.0 * s * s * (1.0 - s) ** 2 / ramp
    return tau, rate, rate_dot


class TrajectoryRows:
    """The trajectories of a batch of runs, one row each (any mix of names, origins, ramps):
    `sample(t)` with t (N,) [s] -> (q_d, qd_d, qdd_d) (N, 6), row i what trajectories[i].sample
    gives at t[i] (the same operations elementwise: `Trajectory.sample`, `ramp_clock`)."""

    def __init__(self, trajectories: list[Trajectory]):
        if not trajectories:
            raise ControllerError("TrajectoryRows: no trajectory")
        self.trajectories = list(trajectories)
        rows = self.trajectories
        self._omega3 = np.stack([tr._omega3 for tr in rows])
        self._shift3 = np.stack([tr._shift3 for tr in rows])
        self._coef3 = np.stack([tr._coef3 for tr in rows])
        self._offset3 = np.stack([tr._offset3 for tr in rows])
        self._q0 = np.stack([tr.q0_rad for tr in rows])
        self._step_range = np.stack([tr._step_range for tr in rows])
        self._delay = np.stack([tr.delay_s for tr in rows])
        self._has_steps = np.array([tr._has_steps for tr in rows])
        self._any_steps = bool(self._has_steps.any())
        self._moving = np.array([tr._moving for tr in rows])
        self._ramp = np.array([tr.ramp_time_s for tr in rows])
        self._lag = np.array([tr.lag_s for tr in rows])
        self._ramped = self._ramp > 0.0
        self._safe_ramp = np.where(self._ramped, self._ramp, 1.0)   # no 0/0 on unramped rows

    def sample(self, t: Vec, rows: Any = slice(None)) -> tuple[Vec, Vec, Vec]:
        """(q_d [rad], qd_d [rad/s], qdd_d [rad/s^2]) (n, 6) of the rows `rows` (an index array
        or slice) at their times t (n,) [s] (eqs. 5.24-5.28 at tau(t))."""
        t = np.asarray(t, dtype=float)
        ramp, lag = self._ramp[rows], self._lag[rows]
        # after the gentle start tau = t - T/2, and T = 0 gives tau = t (lag 0)
        tau = t - lag
        inside = self._ramped[rows] & (t < ramp)
        warped = inside.any()
        if warped:
            safe_ramp = self._safe_ramp[rows]
            s_tau, s_rate, s_rate_dot = ramp_clock(t / safe_ramp, safe_ramp)
            tau = np.where(inside, s_tau, tau)
            rate = np.where(inside, s_rate, 1.0)
            rate_dot = np.where(inside, s_rate_dot, 0.0)
        out = self._omega3[rows] * tau[:, None, None]
        out += self._shift3[rows]
        np.cos(out, out=out)
        out *= self._coef3[rows]
        out += self._offset3[rows]
        q, qd, qdd = out[:, 0], out[:, 1], out[:, 2]
        if self._any_steps:
            has_steps = self._has_steps[rows]
            stepped = q + np.where(tau[:, None] >= self._delay[rows], self._step_range[rows], 0.0)
            q = np.where(has_steps[:, None], stepped, q)
        if warped:
            # inside the gentle start: chain rule through tau(t), as Trajectory.sample
            r, rd, h = rate[:, None], rate_dot[:, None], inside[:, None]
            qdd = np.where(h, qdd * (r * r) + rd * qd, qdd)
            qd = np.where(h, qd * r, qd)
        held = (t <= 0.0) | ~self._moving[rows]
        if held.any():
            h = held[:, None]
            q = np.where(h, self._q0[rows], q)
            qd = np.where(h, 0.0, qd)
            qdd = np.where(h, 0.0, qdd)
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
    file, E1). q0_rad: (6,) offset / hold position [rad], default zeros. ramp_time_s: T of the
    gentle start's time warp [s] (default data file; 0 = none, the pure equations; lag T/2).
    range_rad, period_s, delay_s: Table 5.3 overrides.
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
