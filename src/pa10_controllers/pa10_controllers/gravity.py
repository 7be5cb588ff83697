"""Gravity sources of chapter 8: the gravity vector g (arm base frame, m/s^2) a law uses.

The arm base frame is the platform frame moved by rX along x (eq. 7.33), so its axes are the
platform axes: a base-frame vector equals the platform-frame vector. Per cycle (`law_kernel.law_rows`):

- constant: the fixed-base gravity (0, 0, -g) (chapter 5 laws, Table 8.1 'constant');
- roll_pitch, eq. 8.2: gravity rotated by the clinometer's roll a and pitch b [rad],
  g_base = (Rot(Y, b) Rot(X, a))^T (0, 0, -g) = g (sin b, -sin a cos b, -cos a cos b);
- accelerometer, eq. 8.3: the measured acceleration. The accelerometer reads the specific force f
  (platform frame, m/s^2; (0, 0, +g) at rest on a level base), so the gravity the arm must hold is
  -f (which also contains the platform centre's own acceleration, section 8.2);
- adaptive (sections 8.2.2-8.2.4, eqs. 8.9, 8.11, 8.13-8.15): the estimate g_hat, updated as in
  Appendix D, g_hat <- g_hat - Gamma dt (G(q) / k)^T err, Gamma the gain per axis on the motor scale
  (6400), k the gear ratio (G(q) the joint-scale 6 x 3 gravity matrix of eq. 8.1), err the
  adaptation error of the feedback law; not updated in a cycle that saturated (section 8.2.4).
"""
from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from .specs import GravityKind
from .terms import Vec

GRAVITY_SOURCES: tuple[GravityKind, ...] = ("constant", "roll_pitch", "accelerometer", "adaptive")


class AdaptiveGravity(NamedTuple):
    """The adaptive estimate's parameters: start (3,) m/s^2 base frame and Gamma / k (3,) (the
    motor-scale gain per axis over the gear ratio: the joint-scale gain of the update)."""

    start: Vec
    gain_joint: Vec

    @classmethod
    def of(cls, g_mps2: float, start_mps2: Any, gain_motor: Any, gear_ratio: float) -> AdaptiveGravity:
        """The thesis' start is (0, 0, -g) when `start_mps2` is None."""
        start = (0.0, 0.0, -g_mps2) if start_mps2 is None else start_mps2
        return cls(np.array(start, dtype=float), np.asarray(gain_motor, dtype=float) / gear_ratio)
