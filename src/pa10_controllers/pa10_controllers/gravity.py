"""Gravity sources of chapter 8: the gravity vector (arm base frame, m/s^2) a law uses.

The arm base frame is the platform frame moved by rX along x (eq. 7.33), so its axes are the
platform axes: a base-frame vector equals the platform-frame vector. Each source is built once
with the law; `value(specific_force, roll_pitch)` is its per-cycle term.
"""
from __future__ import annotations

import math
from typing import Any, Protocol

import numpy as np

from .errors import ControllerError
from .specs import GravityKind, Need
from .terms import Vec


class GravitySource(Protocol):
    """value(specific force (3,) m/s^2 platform frame | None, (roll, pitch) rad | None) -> g (3,)."""

    name: GravityKind
    needs: Need | None

    def value(self, specific_force: Any, roll_pitch: Any) -> Vec: ...


class ConstantGravity:
    """Fixed-base gravity (0, 0, -g) (chapter 5 laws, Table 8.1 'constant')."""

    name: GravityKind = "constant"
    needs: Need | None = None

    def __init__(self, g_mps2: float):
        self.vector: Vec = np.array([0.0, 0.0, -g_mps2])

    def value(self, specific_force: Any, roll_pitch: Any) -> Vec:
        return self.vector


class RollPitchGravity:
    """Eq. 8.2: gravity rotated by the clinometer roll alpha and pitch beta [rad].

    g_base = (Rot(Y, beta) Rot(X, alpha))^T (0, 0, -g) = g (sin b, -sin a cos b, -cos a cos b).
    """

    name: GravityKind = "roll_pitch"
    needs: Need | None = "roll_pitch"

    def __init__(self, g_mps2: float):
        self.g = g_mps2

    def value(self, specific_force: Any, roll_pitch: Any) -> Vec:
        # Python floats: g * (each element), the operations of g * np.array([...]) without two
        # numpy calls on 3 elements
        roll, pitch = roll_pitch.tolist() if type(roll_pitch) is np.ndarray else (roll_pitch[0], roll_pitch[1])
        return np.array(roll_pitch_gravity(self.g, roll, pitch))


def roll_pitch_gravity(g: float, roll: float, pitch: float) -> tuple[float, float, float]:
    """Eq. 8.2 component by component: g (sin b, -sin a cos b, -cos a cos b) [m/s^2], base frame,
    for the clinometer's roll a and pitch b [rad] (`batch_kernel.law_rows` writes the same per row)."""
    cos_p = math.cos(pitch)
    return g * math.sin(pitch), g * (-math.sin(roll) * cos_p), g * (-math.cos(roll) * cos_p)


class AccelerometerGravity:
    """Eq. 8.3: the measured acceleration. The accelerometer reads the specific force f
    (platform frame, m/s^2; (0, 0, +g) at rest on a level base), so the gravity the arm must
    hold is -f (which also contains the platform centre's own acceleration, section 8.2)."""

    name: GravityKind = "accelerometer"
    needs: Need | None = "specific_force"

    def value(self, specific_force: Any, roll_pitch: Any) -> Vec:
        result: Vec = -specific_force
        return result


class AdaptiveGravity:
    """Adaptive gravity estimate g_hat (sections 8.2.2-8.2.4, eqs. 8.9, 8.11, 8.13-8.15).

    Update (Appendix D): g_hat <- g_hat - Gamma dt (G(q) / k)^T err, Gamma = gain per axis on the
    motor scale (6400), k the gear ratio (G(q) is the joint-scale 6x3 gravity matrix of eq. 8.1),
    err the adaptation error of the feedback law.
    """

    name: GravityKind = "adaptive"
    needs: Need | None = None

    def __init__(self, start_mps2: Any, gain_motor: Any, gear_ratio: float):
        self.start: Vec = np.array(start_mps2, dtype=float)
        self.estimate: Vec = self.start.copy()
        self.gain_joint: Vec = np.asarray(gain_motor, dtype=float) / gear_ratio

    def reset(self, start_mps2: Any = None) -> None:
        self.estimate = (self.start if start_mps2 is None else np.asarray(start_mps2, float)).copy()

    def value(self, specific_force: Any, roll_pitch: Any) -> Vec:
        return self.estimate

    def update(self, gravity_matrix: Vec, adaptation_error: Vec, dt_s: float) -> None:
        """One update step; gravity_matrix (6, 3) joint N m per m/s^2, error (6,), dt [s]."""
        estimate = adaptation_step(self.estimate, self.gain_joint, dt_s, gravity_matrix, adaptation_error)
        if not math.isfinite(sum(estimate.tolist())):   # keep the last good estimate
            raise ControllerError(f"adaptive gravity: update diverged to {estimate.tolist()}")
        self.estimate = estimate


def adaptation_step(estimate: Vec, gain_joint: Vec, dt_s: float, gravity_matrix: Vec, error: Vec) -> Vec:
    """The Appendix D update g_hat - Gamma/k dt G(q)^T err [m/s^2]: estimate (3,), gain (3,),
    G (6, 3), err (6,), dt [s]."""
    result: Vec = estimate - (gain_joint * dt_s) * (gravity_matrix.T @ error)
    return result


GRAVITY_SOURCES: tuple[GravityKind, ...] = ("constant", "roll_pitch", "accelerometer", "adaptive")


def make_gravity_source(kind: str, g_mps2: float, start_mps2: Any, gain_motor: Any,
                        gear_ratio: float) -> GravitySource:
    """Build a gravity source by kind (one of GRAVITY_SOURCES)."""
    if kind == "constant":
        return ConstantGravity(g_mps2)
    if kind == "roll_pitch":
        return RollPitchGravity(g_mps2)
    if kind == "accelerometer":
        return AccelerometerGravity()
    if kind == "adaptive":
        start = (0.0, 0.0, -g_mps2) if start_mps2 is None else start_mps2
        return AdaptiveGravity(start, gain_motor, gear_ratio)
    raise ControllerError(f"unknown gravity source {kind!r}; valid: {', '.join(GRAVITY_SOURCES)}")
