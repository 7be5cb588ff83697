"""A synthetic but realistic run written as a bag of the graph (tests, benchmarks, demos of the tools).

Not a simulation: the signals are closed-form so that tests can compute the expected metrics from
the same arrays. Per 2 ms cycle, in the lockstep order of docs/ARCHITECTURE.md: /clock,
/base/imu, /pa10/joint_states, /pa10/reference, /pa10/command, /pa10/gravity_estimate.

- desired angle  q_d,j(t) = A_j (cos(2 pi t / T_j) - 1) [rad]       (shape of eq. 5.25)
- measured angle q_j(t)   = q_d,j(t - lag) + white noise [rad]
- command torque u_j(t)   = tau_j sin(2 pi t / T_j) + white noise [N m]  (noise: the WMCNR content)
- accelerometer  f(t)     = (0, 0, g) + small roll sway + noise [m/s^2], gravity estimate -f smoothed
"""
from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import schema
from .errors import BagError
from .writer import BagWriter

_DT_NS = 2_000_000  # 2 ms: the 500 Hz cycle (section 5.2)


@dataclass(frozen=True)
class SyntheticSignals:
    """The arrays written to the bag, (N,) stamps [ns] and (N, 6) per joint."""

    stamp_ns: np.ndarray
    joint_names: tuple[str, ...]
    reference_position: np.ndarray
    reference_velocity: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    command_torque: np.ndarray
    imu_acceleration: np.ndarray
    gravity_estimate: np.ndarray


def synthetic_signals(duration_s: float, seed: int, *,
                      amplitude_rad: Sequence[float] = (0.5, 0.35, 0.35, 0.6, 0.5, 0.6),
                      period_s: Sequence[float] = (5.0, 4.5, 4.0, 4.2, 3.0, 4.1), lag_s: float = 0.01,
                      angle_noise_rad: float = 1e-4,
                      torque_amplitude_nm: Sequence[float] = (40.0, 60.0, 20.0, 3.0, 3.0, 2.0),
                      torque_noise_nm: float = 0.5) -> SyntheticSignals:
    """The synthetic signals of a run of `duration_s` [s], noise from numpy Generator(seed)."""
    from pa10_dynamics import JOINT_NAMES

    if not duration_s > 0:
        raise BagError(f"duration_s must be > 0 s, got {duration_s}")
    rng = np.random.default_rng(seed)
    stamp_ns = np.arange(int(round(duration_s * 1e9 / _DT_NS))) * _DT_NS
    t = stamp_ns[:, None] * 1e-9
    a, w = np.asarray(amplitude_rad), 2 * np.pi / np.asarray(period_s)
    q_d = a * (np.cos(w * t) - 1)
    qd_d = -a * w * np.sin(w * t)
    q = a * (np.cos(w * (t - lag_s)) - 1) + angle_noise_rad * rng.standard_normal(q_d.shape)
    qd = -a * w * np.sin(w * (t - lag_s)) + 10 * angle_noise_rad * rng.standard_normal(q_d.shape)
    u = np.asarray(torque_amplitude_nm) * np.sin(w * t) + torque_noise_nm * rng.standard_normal(q_d.shape)
    roll = 0.2 * np.sin(2 * np.pi * t[:, 0] / 2.25)
    f = np.column_stack([np.zeros_like(roll), 9.81 * np.sin(roll), 9.81 * np.cos(roll)])
    f = f + 0.02 * rng.standard_normal(f.shape)
    return SyntheticSignals(stamp_ns, tuple(JOINT_NAMES), q_d, qd_d, q, qd, u, f, -f)


def write_synthetic_bag(path: str | os.PathLike[str], signals: SyntheticSignals, config: dict[str, Any] | None, *,
                        overwrite: bool = False) -> None:
    """Write `signals` as a bag of the graph; `config` None writes a bag without configuration."""
    names = signals.joint_names
    with BagWriter(path, overwrite=overwrite) as bag:
        if config is not None:
            bag.write_config(config, log_time_ns=0)
        for k, ns in enumerate(signals.stamp_ns.tolist()):
            bag.write_message("/clock", schema.clock(ns), ns, ns)
            bag.write_message("/base/imu", schema.imu(ns, signals.imu_acceleration[k]), ns, ns)
            bag.write_message("/pa10/joint_states", schema.joint_state(
                ns, names, signals.position[k], signals.velocity[k], signals.command_torque[k]), ns, ns)
            bag.write_message("/pa10/reference", schema.joint_state(
                ns, names, signals.reference_position[k], signals.reference_velocity[k]), ns, ns)
            bag.write_message("/pa10/command", schema.joint_state(
                ns, names, (), (), signals.command_torque[k]), ns, ns)
            bag.write_message("/pa10/gravity_estimate", schema.vector3_stamped(
                ns, signals.gravity_estimate[k], "pa10_base"), ns, ns)
