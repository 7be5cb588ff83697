"""Every control law of the thesis as one composition: error feedback x model feedforward x
gravity source (chapters 5 and 8, Appendix D), bound once when the law is built.

`Controller` is the one shape every law has. Building it binds its `LawSpec` and gains into a
`law_kernel.LawRow`; one cycle (`compute`) then runs the chain of the C code of Appendix D in
the compiled `law_kernel.law_rows` with that one row (the batch calls the same function with all
its runs' rows: one implementation; `terms` has each term's equation, units and frames):
  1. desired state from the trajectory; raw velocity into the velocity filter (model terms only);
  2. gravity vector from the source (constant, eq. 8.2 roll+pitch, eq. 8.3 accelerometer, or
     the adaptive estimate: `gravity`);
  3. error feedback from the raw measurement, e = q - q_d (eq. 5.13): PD, PID, saturated
     sliding, sliding, linearised PD;
  4. model feedforward at the measurement, along the reference (Wen-Bayard) or with the
     Slotine-Li reference velocity;
  5. saturation at the torque limits;
  6. adaptive gravity update unless the cycle saturated (section 8.2.4), with the adaptation
     error of the feedback;
  7. joint-limit push-back;
  8. PID integrator with the anti-windup of eq. 5.6.
PA10_vel runs steps 1, 2 and the velocity command only.
Gains of Tables 5.1 and 5.2 are on the motor scale: they are multiplied by the gear ratio (50).
The input checks (shapes, finite values, the sensors a law needs, an increasing clock) are here,
before the kernel: a refused input changes no state.
"""
from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, NamedTuple, Protocol

import numpy as np

from . import _checks
from .config import ControllerConfig
from .errors import ControllerError
from .gravity import AdaptiveGravity
from .law_kernel import DIVERGED, NON_FINITE, LawRow, kernel_model, law_rows
from .specs import LawSpec, Need
from .terms import Flags, Vec

if TYPE_CHECKING:
    from pa10_dynamics import PA10Model

_FLOAT64 = np.dtype(np.float64)


class Trajectory(Protocol):
    """A reference: sample(t [s]) -> (q_d rad, qd_d rad/s, qdd_d rad/s^2), each (6,)."""

    def sample(self, t: float) -> tuple[Vec, Vec, Vec]: ...


class ControlResult(NamedTuple):
    """One cycle's output. Joint order S1..W2; torques joint side."""

    torque_nm: Vec                        # (6,) command N m (PA10_vel: zero)
    velocity_command_radps: Vec | None    # (6,) rad/s for PA10_vel, else None
    q_desired_rad: Vec
    qd_desired_radps: Vec
    qdd_desired_radps2: Vec
    gravity_base_mps2: Vec                # (3,) gravity vector in use, arm base frame
    saturated: Flags                      # (6,) bool: joint torque (PA10_vel: velocity) clipped
    adaptation_updated: bool              # the adaptive estimate was updated this cycle
    name: str


_new_tuple = tuple.__new__


@dataclasses.dataclass
class ControllerState:
    """What a law carries from cycle to cycle, and what `reset_from` hands over."""

    t_prev_s: float | None
    integral_error_rad_s: Vec               # PID integrator, int(e) dt
    gravity_base_mps2: Vec                  # gravity in use last cycle (adaptive: the estimate)
    filter_samples: Vec | None              # velocity filter buffer (length, 6) rad/s


_DEFAULT_MODEL: PA10Model | None = None


def default_model() -> PA10Model:
    """A shared PA10Model() with the thesis parameters (built on first use)."""
    global _DEFAULT_MODEL
    if _DEFAULT_MODEL is None:
        from pa10_dynamics import PA10Model
        _DEFAULT_MODEL = PA10Model()
    return _DEFAULT_MODEL


SensorCheck = Callable[[Any, Any], tuple[Any, Any]]


def _sensor_check(law: LawSpec) -> SensorCheck | None:
    """The check of the base-sensor input a law needs (None: it needs none)."""
    name = law.name
    if law.needs == "specific_force":
        def check_specific_force(specific_force: Any, roll_pitch: Any) -> tuple[Any, Any]:
            if specific_force is None:
                raise ControllerError(f"{name}: specific_force (accelerometer) is required")
            return _checks.state("specific_force", specific_force, 3), roll_pitch
        return check_specific_force
    if law.needs == "roll_pitch":
        def check_roll_pitch(specific_force: Any, roll_pitch: Any) -> tuple[Any, Any]:
            if roll_pitch is None:
                raise ControllerError(f"{name}: roll_pitch (clinometer) is required")
            return specific_force, _checks.state("roll_pitch", roll_pitch, 2)
        return check_roll_pitch
    return None


class _Gains(NamedTuple):
    """The joint-scale gains of a config (Tables 5.1, 5.2 are motor scale: x gear ratio)."""

    kp: Vec
    ki: Vec
    kd: Vec
    lam: Vec
    phi: Vec
    k_sl: Vec
    kp_lin: Vec
    kd_lin: Vec

    @classmethod
    def of(cls, config: ControllerConfig, gear_ratio: float) -> _Gains:
        k = gear_ratio
        return cls(config.kp_motor * k, config.ki_motor * k, config.kd_motor * k,
                   config.sliding_lambda.copy(), config.sliding_phi.copy(), config.sliding_k_motor * k,
                   config.lin_kp.copy(), config.lin_kd.copy())


class Controller:
    """One named control law. Build with `make_controller`; step with `compute`."""

    def __init__(self, law: LawSpec, model: PA10Model, trajectory: Trajectory, config: ControllerConfig):
        self.spec = law
        self.name = law.name
        self.model = model
        self.trajectory = trajectory
        self.config = config
        p = model.params
        k = float(p.gear_ratio)
        self.gear_ratio = k
        gains = _Gains.of(config, k)
        rated = np.asarray(p.rated_torque, dtype=float)
        limit = rated if config.torque_limit_nm is None else np.asarray(config.torque_limit_nm, dtype=float)
        if np.any(limit > rated * (1.0 + 1e-9)):  # tolerance: 4.64 * 50 is not exactly 232.0
            raise ControllerError(f"torque_limit_nm {limit.tolist()} exceeds the rated joint torques "
                                  f"{rated.tolist()} of the model")
        # a limit within the tolerance of the rated torque is the rated torque (a parameter file
        # writes 232.0 for 4.64 N m x 50)
        self.torque_limit_nm: Vec = np.where(np.abs(limit - rated) <= rated * 1e-9, rated, limit)
        self.velocity_limit_radps: Vec = np.asarray(p.rated_velocity, dtype=float) * config.velocity_limit_scale
        self._g_level: Vec = np.array([0.0, 0.0, -float(p.gravity)])
        adaptive = (AdaptiveGravity.of(float(p.gravity), config.adaptation_start_mps2, config.adaptation_gain_motor, k)
                    if law.gravity == "adaptive" else None)
        self.needs: tuple[Need, ...] = () if law.needs is None else (law.needs,)
        self._check_sensors = _sensor_check(law)
        self._velocity_mode = law.command == "velocity"
        # the law bound once: its row of the compiled kernel (law_kernel.law_rows)
        self.row = LawRow.of(law, model, config, gains, self.torque_limit_nm, self.velocity_limit_radps,
                             self._g_level if adaptive is None else adaptive.start,
                             np.zeros(3) if adaptive is None else adaptive.gain_joint)
        self._adaptive = adaptive is not None
        self._kernel_model = kernel_model(model)
        self._filtering = config.velocity_filter != "none" and config.velocity_filter_length > 1
        self._filter_length = int(config.velocity_filter_length)
        # the row's state (ControllerState) and the kernel's inputs and outputs, reused every cycle
        self._has_prev, self._t_prev_s = np.zeros(1, dtype=bool), np.zeros(1)
        self._integral, self._estimate, self._last_gravity = np.zeros((1, 6)), np.zeros((1, 3)), np.zeros((1, 3))
        self._buffer, self._count = np.zeros((1, int(self.row.codes[0, 4]), 6)), np.zeros(1, dtype=np.int64)
        self._running, self._t = np.ones(1, dtype=bool), np.zeros(1)
        # the cycle's inputs copied into one block: q, qd, q_d, qd_d, qdd_d (1, 6) each, the IMU
        # samples (1, 3) and (1, 2) (C-contiguous writable views: the one type the kernel is
        # compiled for); qd stays there as the filter's newest raw sample
        self._inputs = np.zeros((5, 1, 6))
        self._inputs_flat = self._inputs.reshape(30)
        self._force, self._roll_pitch = np.zeros((1, 3)), np.zeros((1, 2))
        self._has_sample = False
        self._command, self._gravity_out = np.zeros((1, 6)), np.zeros((1, 3))
        self._good, self._error = np.zeros(1, dtype=bool), np.zeros(1, dtype=np.int64)
        self._bad_estimate = np.zeros((1, 3))
        self._saturated, self._updated = np.zeros((1, 6), dtype=bool), np.zeros(1, dtype=bool)
        # the kernel's arguments: the same arrays every cycle (their contents change)
        row, inputs = self.row, self._inputs
        self._kernel_args = (self._running, self._t, inputs[0], inputs[1], self._force, self._roll_pitch, inputs[2],
                             inputs[3], inputs[4], row.codes, row.source, row.full, row.gains, row.limits, row.period,
                             row.gain_joint, self._kernel_model, self._has_prev, self._t_prev_s, self._integral,
                             self._estimate, self._last_gravity, self._buffer, self._count, self._command,
                             self._gravity_out, self._good, self._error, self._bad_estimate, self._saturated,
                             self._updated)
        self.reset()

    def __repr__(self) -> str:
        return f"Controller({self.name!r}, trajectory={getattr(self.trajectory, 'name', self.trajectory)!r})"

    # -- state ---------------------------------------------------------------------------------
    def reset(self, gravity_start_mps2: Any = None) -> None:
        """Forget everything: integrators zero, filter empty, adaptive estimate at its start
        (or at `gravity_start_mps2`, (3,) m/s^2 base frame), clock unset."""
        self._has_prev[0] = False
        self._integral[:] = 0.0
        self._count[0] = 0
        self._has_sample = False
        start = self.row.gravity_start[0]
        if self._adaptive and gravity_start_mps2 is not None:
            start = _checks.vector("gravity_start_mps2", gravity_start_mps2, 3)
        self._estimate[0] = start
        # before its first measurement a sensed source reports the level-base gravity
        self._last_gravity[0] = self._g_level if (self.spec.needs or not self._adaptive) else start

    @property
    def _t_prev(self) -> float | None:
        return float(self._t_prev_s[0]) if self._has_prev[0] else None

    @property
    def t_prev_s(self) -> float | None:
        """The time of the last cycle [s] (None before the first)."""
        return self._t_prev

    @property
    def gravity_estimate_mps2(self) -> Vec:
        """The gravity vector last used (adaptive: the current estimate), base frame m/s^2."""
        value: Vec = (self._estimate[0] if self._adaptive else self._last_gravity[0]).copy()
        return value

    @property
    def _filter_samples(self) -> Vec | None:
        """The velocity filter's samples (length, 6) rad/s in ring order (not filtering: the newest
        raw sample (1, 6)); None before the first sample."""
        if self._filtering and self._count[0] > 0:
            samples: Vec = self._buffer[0].copy()
            return samples
        return self._inputs[1].copy() if self._has_sample else None

    def state(self) -> ControllerState:
        """A copy of the carried state (see ControllerState)."""
        return ControllerState(self._t_prev, self._integral[0].copy(), self.gravity_estimate_mps2,
                               self._filter_samples)

    def reset_from(self, other: Controller) -> Controller:
        """Take over the state of the law `other` that this one replaces (switch at run time).

        Carried over: the clock (so dt stays the control period), the velocity filter samples
        (all of them when both filters have the same length, else the newest one in every slot),
        the PID integrator (if both laws integrate) and the gravity in use: an adaptive law
        starts its estimate from the gravity vector `other` used last (its estimate, measurement
        or constant). Everything else starts fresh (as `reset`).
        """
        self.reset()
        self._has_prev[0], self._t_prev_s[0] = other._has_prev[0], other._t_prev_s[0]
        if other._has_sample:
            self._inputs[1] = other._inputs[1]
            self._has_sample = True
            if self._filtering:
                if other._filtering and other._filter_length == self._filter_length and other._count[0] > 0:
                    self._buffer[:] = other._buffer
                    self._count[0] = other._count[0]
                else:   # every slot the newest sample, written over from slot 0 on
                    self._buffer[0] = self._inputs[1]
                    self._count[0] = self._filter_length
        if self.spec.feedback == "pid" and other.spec.feedback == "pid":
            self._integral[:] = other._integral
        if self._adaptive and other._t_prev is not None:
            self._estimate[0] = other.gravity_estimate_mps2
        return self

    # -- one cycle -----------------------------------------------------------------------------
    def compute(self, t: float, q: Any, qd: Any, specific_force: Any = None, roll_pitch: Any = None) -> ControlResult:
        """One control cycle at time t [s] (trajectory time, strictly increasing).

        q [rad], qd [rad/s]: measured joint state (6,). specific_force: accelerometer reading
        (3,) m/s^2, platform frame (needed by *_s_acc laws). roll_pitch: clinometer (roll, pitch)
        rad (needed by *_s_rp laws). A non-finite or mis-shaped input raises ControllerError
        before any state changes; the output is always finite.
        """
        if not (type(q) is np.ndarray and q.dtype is _FLOAT64 and q.shape == (6,) and type(qd) is np.ndarray
                and qd.dtype is _FLOAT64 and qd.shape == (6,) and math.isfinite(sum(q.tolist()) + sum(qd.tolist()))):
            # not two finite float (6,) arrays (or finite values summing past the float range):
            # the checks that convert and name the bad argument
            q = _checks.state("q", q, 6)
            qd = _checks.state("qd", qd, 6)
        if self._check_sensors is not None:
            specific_force, roll_pitch = self._check_sensors(specific_force, roll_pitch)
        t = float(t)
        t_prev = self._t_prev
        if not t > (-math.inf if t_prev is None else t_prev) or t == math.inf:
            raise ControllerError(f"t: must be finite and increase, got {t} after {t_prev}")
        q_d, qd_d, qdd_d = self.trajectory.sample(t)
        self._t[0] = t
        np.concatenate((q, qd, q_d, qd_d, qdd_d), out=self._inputs_flat)
        self._has_sample = True
        if self.spec.needs == "specific_force":
            self._force[0] = specific_force
        elif self.spec.needs == "roll_pitch":
            self._roll_pitch[0] = roll_pitch
        law_rows(*self._kernel_args)
        error = self._error[0]
        if error == DIVERGED:
            raise ControllerError(f"adaptive gravity: update diverged to {self._bad_estimate[0].tolist()}")
        if error == NON_FINITE:
            raise ControllerError(f"{self.name}: non-finite command {self._command[0].tolist()} "
                                  f"(gravity {self._gravity_out[0].tolist()})")
        command, g, saturated = self._command[0].copy(), self._gravity_out[0].copy(), self._saturated[0].copy()
        if self._velocity_mode:
            # PA10_vel (section 5.2.2 footnote 3, Appendix D): the desired velocity clipped at the
            # servo's rated velocities; the torque field zero as in the C code (pT = 0)
            return _new_tuple(ControlResult, (np.zeros(6), command, q_d, qd_d, qdd_d, g, saturated, False, self.name))
        # ControlResult(...) without the generated __new__'s argument handling (as its _make does)
        return _new_tuple(ControlResult, (command, None, q_d, qd_d, qdd_d, g, saturated, bool(self._updated[0]),
                                          self.name))
