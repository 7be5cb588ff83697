"""The one run type and its metrics (issue 5 section 1): per run and joint, angle WMISE and WMCNR.

The core works on in-memory arrays (`RunData` -> `analyze_run` -> rows), so the in-process
campaign computes the same numbers as `pa10 analyze` on a bag (`run_data_from_bag`); a RunData
goes to a bag of the graph and back (`write_run_bag`, `run_data_from_bag`).

- angle WMISE (eq. 5.22): x = desired position (/pa10/reference), y = measured position
  (/pa10/joint_states), paired by stamp (never by index; duplicates and drops handled).
- WMCNR (eq. 5.23): u = commanded torque (/pa10/command effort), or, when the command carries
  no torque (PA10_vel: a velocity command), the applied torque the arm reports (joint_states
  effort). A gap in the command stamps is filled by linear interpolation onto the 2 ms grid
  (counted in the row), so that the zero-phase filter sees a uniform signal.
"""
from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from pa10_bags import Bag, BagError, read_bag
from pa10_bags.settings import load_settings

from . import metrics
from .errors import AnalysisError, MetricsError

STATE_TOPIC = "/pa10/joint_states"
COMMAND_TOPIC = "/pa10/command"
REFERENCE_TOPIC = "/pa10/reference"
GRAVITY_TOPIC = "/pa10/gravity_estimate"
IMU_TOPIC = "/base/imu"


def _ns(t_s: npt.ArrayLike) -> np.ndarray:
    return np.round(np.asarray(t_s, dtype=np.float64) * 1e9).astype(np.int64)


@dataclass(frozen=True)
class RunData:
    """One run as arrays. Stamps [s] of sim time; joints along axis 1 in `joint_names` order.

    state_*: /pa10/joint_states (position rad, velocity rad/s, applied_torque N m joint side);
    reference_*: /pa10/reference (desired position rad, velocity rad/s);
    command_*: /pa10/command (torque N m; empty (K, 0) for a velocity command such as PA10_vel);
    gravity_* / imu_*: optional (plots): gravity estimate (base frame, m/s^2) and accelerometer
    specific force (platform frame, m/s^2); command_velocity: optional, the velocity commands
    (K, joints) rad/s of a velocity-mode run stamped command_stamp_s (identification, PA10_vel).
    A run without a reference (an identification run) has empty reference arrays (0, joints).
    """

    name: str
    config: Mapping[str, Any]
    joint_names: tuple[str, ...]
    state_stamp_s: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    applied_torque: np.ndarray
    reference_stamp_s: np.ndarray
    reference_position: np.ndarray
    reference_velocity: np.ndarray
    command_stamp_s: np.ndarray
    command_torque: np.ndarray
    gravity_stamp_s: np.ndarray | None = None
    gravity_estimate: np.ndarray | None = None
    imu_stamp_s: np.ndarray | None = None
    imu_acceleration: np.ndarray | None = None
    command_velocity: np.ndarray | None = None

    def label(self, key: str) -> str:
        return str(self.config.get(key, "?"))


@dataclass(frozen=True)
class ResultRow:
    """One row of results: a run and a joint (CSV columns first, then diagnostics)."""

    controller: str
    platform: str
    arm: str
    joint: str
    wmise: float
    wmcnr: float
    run: str = ""
    samples: int = 0
    torque_source: str = "command"
    unmatched_states: int = 0
    unmatched_references: int = 0
    duplicate_messages: int = 0
    filled_command_gaps: int = 0


def _check_shape(run: RunData, name: str, array: np.ndarray, stamps: np.ndarray,
                 allow_empty: bool = False) -> None:
    width = len(run.joint_names)
    if array.ndim != 2 or array.shape[0] != stamps.shape[0] or (
            array.shape[1] != width and not (allow_empty and array.shape[1] == 0)):
        raise AnalysisError(f"run {run.name}: {name} has shape {array.shape}, expected "
                            f"({stamps.shape[0]}, {width})")


def _uniform_command(run: RunData, stamp_s: np.ndarray, torque: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray, int]:
    """The command on the uniform grid of the sample rate: (t, u, number of filled samples)."""
    dt = 1.0 / metrics.settings()["sample_rate_hz"]
    stamp_ns = _ns(stamp_s)
    unique_ns, first = np.unique(stamp_ns, return_index=True)
    t_unique, u_unique = unique_ns * 1e-9, torque[first]
    steps = int(round((t_unique[-1] - t_unique[0]) / dt))
    grid = t_unique[0] + dt * np.arange(steps + 1)
    filled = grid.size - unique_ns.size
    if filled == 0:
        return t_unique, u_unique, 0
    u_grid = np.column_stack([np.interp(grid, t_unique, u_unique[:, j])
                              for j in range(u_unique.shape[1])])
    return grid, u_grid, filled


def analyze_run(run: RunData) -> list[ResultRow]:
    """Angle WMISE and WMCNR per joint of one run (see the module docstring)."""
    _check_shape(run, "position", run.position, run.state_stamp_s)
    _check_shape(run, "applied_torque", run.applied_torque, run.state_stamp_s, allow_empty=True)
    _check_shape(run, "reference_position", run.reference_position, run.reference_stamp_s)
    _check_shape(run, "command_torque", run.command_torque, run.command_stamp_s, allow_empty=True)
    try:
        match = metrics.match_by_stamp(_ns(run.reference_stamp_s), _ns(run.state_stamp_s))
        if match.index_a.size < 2:
            raise AnalysisError(f"run {run.name}: fewer than 2 reference stamps match a joint "
                                f"state stamp")
        t = run.state_stamp_s[match.index_b]
        angle = np.asarray(metrics.wmise(run.reference_position[match.index_a], run.position[match.index_b], t))
        if run.command_torque.shape[1]:
            source, u_t, u = "command", run.command_stamp_s, run.command_torque
        elif run.applied_torque.shape[1]:
            source, u_t, u = "applied", run.state_stamp_s, run.applied_torque
        else:
            raise AnalysisError(f"run {run.name}: neither the command nor the joint states carry "
                                f"a torque (effort) for WMCNR")
        u_t, u, filled = _uniform_command(run, u_t, u)
        noise = np.asarray(metrics.wmcnr(u, u_t))
    except MetricsError as error:
        raise AnalysisError(f"run {run.name}: {error}") from None
    return [ResultRow(controller=run.label("controller"), platform=run.label("platform"),
                      arm=run.label("arm"), joint=joint, wmise=float(angle[j]),
                      wmcnr=float(noise[j]), run=run.name, samples=int(match.index_a.size),
                      torque_source=source, unmatched_states=match.unmatched_b,
                      unmatched_references=match.unmatched_a,
                      duplicate_messages=match.duplicates_a + match.duplicates_b,
                      filled_command_gaps=int(filled))
            for j, joint in enumerate(run.joint_names)]


def run_data_from_bag(bag: Bag | str | os.PathLike[str], *, sensors: bool = True) -> RunData:
    """RunData of a bag (BagError naming the bag and the problem: missing topic, no config, ...).

    sensors=False leaves out the gravity estimate and the IMU (only the plots need them).
    """
    if not isinstance(bag, Bag):
        topics = [STATE_TOPIC, COMMAND_TOPIC, REFERENCE_TOPIC, load_settings()["bags"]["config_topic"]]
        bag = read_bag(bag, topics=topics + ([GRAVITY_TOPIC, IMU_TOPIC] if sensors else []))
    config = bag.config
    state = bag.joint_states(STATE_TOPIC)
    reference = bag.joint_states(REFERENCE_TOPIC)
    command = bag.joint_states(COMMAND_TOPIC)
    for series in (reference, command):
        if series.names != state.names:
            raise BagError(f"bag {bag.path}: {series.topic} joints {list(series.names)} differ "
                           f"from {STATE_TOPIC} joints {list(state.names)}")
    gravity = bag.vector3_stamped(GRAVITY_TOPIC) if bag.has_topic(GRAVITY_TOPIC) else None
    imu = bag.imu(IMU_TOPIC) if bag.has_topic(IMU_TOPIC) else None
    return RunData(
        name=str(bag.path), config=config, joint_names=state.names,
        state_stamp_s=state.stamp_s, position=state.position, velocity=state.velocity,
        applied_torque=state.effort, reference_stamp_s=reference.stamp_s,
        reference_position=reference.position, reference_velocity=reference.velocity,
        command_stamp_s=command.stamp_s, command_torque=command.effort,
        command_velocity=command.velocity if command.velocity.shape[1] else None,
        gravity_stamp_s=None if gravity is None else gravity.stamp_s,
        gravity_estimate=None if gravity is None else gravity.vector,
        imu_stamp_s=None if imu is None else imu.stamp_s,
        imu_acceleration=None if imu is None else imu.linear_acceleration)


def write_run_bag(path: str | os.PathLike[str], run: RunData, *, overwrite: bool = False) -> None:
    """Write `run` as a bag of the graph (the campaign's `--bags`): the configuration, /clock,
    /base/imu, /pa10/joint_states, /pa10/reference, /pa10/command, /pa10/gravity_estimate,
    each message logged at its stamp (sim time), in the lockstep order of one cycle."""
    from pa10_bags import BagWriter, schema

    names = run.joint_names
    streams = []  # (stamps ns, lockstep rank, topic, serialized messages)
    state_ns = _ns(run.state_stamp_s)
    streams.append((state_ns, 0, "/clock", [schema.serialize(schema.clock(t)) for t in state_ns.tolist()]))
    if run.imu_acceleration is not None and run.imu_stamp_s is not None:
        imu_ns = _ns(run.imu_stamp_s)
        streams.append((imu_ns, 1, IMU_TOPIC, [schema.serialize(schema.imu(t, f)) for t, f in
                                              zip(imu_ns.tolist(), run.imu_acceleration)]))
    streams.append((state_ns, 2, STATE_TOPIC, schema.joint_state_batch(
        state_ns, names, run.position, run.velocity, run.applied_torque)))
    reference_ns = _ns(run.reference_stamp_s)
    streams.append((reference_ns, 3, REFERENCE_TOPIC, schema.joint_state_batch(
        reference_ns, names, run.reference_position, run.reference_velocity)))
    command_ns = _ns(run.command_stamp_s)
    streams.append((command_ns, 4, COMMAND_TOPIC, schema.joint_state_batch(
        command_ns, names, velocity=run.command_velocity, effort=run.command_torque)))
    if run.gravity_estimate is not None and run.gravity_stamp_s is not None:
        gravity_ns = _ns(run.gravity_stamp_s)
        streams.append((gravity_ns, 5, GRAVITY_TOPIC, [
            schema.serialize(schema.vector3_stamped(t, g, "pa10_base"))
            for t, g in zip(gravity_ns.tolist(), run.gravity_estimate)]))
    types = load_settings()["recorder"]["graph_topics"]
    stamps = np.concatenate([s[0] for s in streams])
    ranks = np.concatenate([np.full(s[0].size, s[1]) for s in streams])
    order = np.lexsort((np.arange(stamps.size), ranks, stamps))  # time, then lockstep rank
    messages = [(s[2], m) for s in streams for m in s[3]]
    with BagWriter(path, overwrite=overwrite) as bag:
        bag.write_config(dict(run.config), log_time_ns=int(stamps.min()) if stamps.size else 0)
        for _, _, topic, _ in sorted(streams, key=lambda s: s[1]):
            bag.add_topic(topic, types[topic])
        for index, stamp in zip(order.tolist(), stamps[order].tolist()):
            topic, data = messages[index]
            bag.write(topic, data, stamp, stamp)
