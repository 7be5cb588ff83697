"""A synthetic but realistic run (a ``RunData``) and its bag of the graph (tests, benchmarks, demos
of the tools).

Not a simulation: the signals are closed-form so that tests can compute the expected metrics from
the same arrays. Per 2 ms cycle, in the lockstep order of docs/ARCHITECTURE.md: /clock,
/base/imu, /pa10/joint_states, /pa10/reference, /pa10/command, /pa10/gravity_estimate.

- desired angle  q_d,j(t) = A_j (cos(2 pi t / T_j) - 1) [rad]       (shape of eq. 5.25)
- measured angle q_j(t)   = q_d,j(t - lag) + white noise [rad]
- command torque u_j(t)   = tau_j sin(2 pi t / T_j) + white noise [N m]  (noise: the WMCNR content;
  also the applied torque of the joint states)
- accelerometer  f(t)     = (0, 0, g) + small roll sway + noise [m/s^2], gravity estimate -f smoothed
"""
from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .errors import MetricsError
from .run import RunData, _ns

_DT_NS = 2_000_000  # 2 ms: the 500 Hz cycle (section 5.2)


def synthetic_run(duration_s: float, seed: int, *,
                  amplitude_rad: Sequence[float] = (0.5, 0.35, 0.35, 0.6, 0.5, 0.6),
                  period_s: Sequence[float] = (5.0, 4.5, 4.0, 4.2, 3.0, 4.1), lag_s: float = 0.01,
                  angle_noise_rad: float = 1e-4,
                  torque_amplitude_nm: Sequence[float] = (40.0, 60.0, 20.0, 3.0, 3.0, 2.0),
                  torque_noise_nm: float = 0.5, name: str = "synthetic",
                  config: Mapping[str, Any] | None = None) -> RunData:
    """The synthetic run of `duration_s` [s], noise from numpy Generator(seed); every stream
    stamped on the one 2 ms grid (the IMU and the gravity estimate included)."""
    from pa10_dynamics import JOINT_NAMES

    if not duration_s > 0:
        raise MetricsError(f"duration_s must be > 0 s, got {duration_s}")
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
    s = stamp_ns * 1e-9
    return RunData(name=name, config=dict(config or {}), joint_names=tuple(JOINT_NAMES), state_stamp_s=s,
                   position=q, velocity=qd, applied_torque=u, reference_stamp_s=s, reference_position=q_d,
                   reference_velocity=qd_d, command_stamp_s=s, command_torque=u, gravity_stamp_s=s,
                   gravity_estimate=-f, imu_stamp_s=s, imu_acceleration=f)


def write_synthetic_bag(path: str | os.PathLike[str], run: RunData, config: Mapping[str, Any] | None, *,
                        overwrite: bool = False) -> None:
    """Write a ``synthetic_run`` (every stream on the state stamps) as a bag of the graph, one
    message at a time; `config` None writes a bag without configuration."""
    from pa10_bags import BagWriter, schema

    if run.imu_acceleration is None or run.gravity_estimate is None:
        raise MetricsError(f"run {run.name}: a synthetic bag needs the IMU and the gravity estimate")
    names = run.joint_names
    with BagWriter(path, overwrite=overwrite) as bag:
        if config is not None:
            bag.write_config(dict(config), log_time_ns=0)
        for k, ns in enumerate(_ns(run.state_stamp_s).tolist()):
            bag.write_message("/clock", schema.clock(ns), ns, ns)
            bag.write_message("/base/imu", schema.imu(ns, run.imu_acceleration[k]), ns, ns)
            bag.write_message("/pa10/joint_states", schema.joint_state(
                ns, names, run.position[k], run.velocity[k], run.applied_torque[k]), ns, ns)
            bag.write_message("/pa10/reference", schema.joint_state(
                ns, names, run.reference_position[k], run.reference_velocity[k]), ns, ns)
            bag.write_message("/pa10/command", schema.joint_state(
                ns, names, (), (), run.command_torque[k]), ns, ns)
            bag.write_message("/pa10/gravity_estimate", schema.vector3_stamped(
                ns, run.gravity_estimate[k], "pa10_base"), ns, ns)


__all__ = ["synthetic_run", "write_synthetic_bag"]
