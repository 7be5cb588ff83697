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

Guards (issue 14 item 5): only stamps inside the run's span are used. The span is
[0, duration] of the configuration (sim time starts at 0; half a period of tolerance), or the
first to the last joint-state stamp when the configuration has no duration. A message stamped
outside it (an hour late, wall clock) or before an earlier message of its topic (out of order)
is left out and counted (`rejected_stamps`); it never sizes an array. Every row says how many
samples were used of how many the duration implies (`samples`, `expected_samples`) and whether
the run was complete (every state of t_0 .. t_N matched by its reference).

Mixed commands (issue 14 item 6): after a switch through PA10_vel the command topic holds torque
commands (effort) and velocity commands (effort empty). WMISE covers the whole run (tracking does
not depend on the mode). WMCNR is eq. 5.23 over the torque part only: each contiguous stretch of
torque commands is filtered on its own (the zero-phase filter never runs across a mode switch)
and the sums of eq. 5.23 are taken over all of them; the velocity commands are counted in
`velocity_commands` and left out (their torque is the arm's servo's, not the law's). A stretch
too short for the filter is left out and counted there too. `torque_source` is then
"command (torque part)".
"""
from __future__ import annotations

import dataclasses
import os
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from pa10_bags import Bag, BagError, read_bag
from pa10_bags.settings import load_settings
from pa10_graph.stamps import NS_PER_S, step_count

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
    # mixed commands (a switch through PA10_vel): True where the command is a velocity command
    # (its command_torque row is NaN); None when every command has the same mode
    command_velocity_mode: np.ndarray | None = None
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
    expected_samples: int = 0         # states t_0 .. t_N of the configured duration (0: unknown)
    complete: bool = True             # every state of the span matched by its reference
    rejected_stamps: int = 0          # messages stamped outside the run's span or out of order
    velocity_commands: int = 0        # mixed run: velocity-mode commands left out of WMCNR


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


@dataclass(frozen=True)
class RunSpan:
    """The stamps a run may hold [integer ns]: [start_ns, end_ns] (tolerance included), and the
    number of states t_0 .. t_N of its configured duration (0 when the configuration has none)."""

    start_ns: int
    end_ns: int
    expected_samples: int


def _configured_duration_s(config: Mapping[str, Any]) -> float | None:
    value = config.get("duration", config.get("duration_s"))
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    return float(value) if np.isfinite(value) and value > 0 else None


def run_span(run: RunData) -> RunSpan:
    """The run's span (module docstring): [0, duration] with half a period of tolerance, or the
    joint states' first to last stamp when the configuration has no duration."""
    period_ns = int(round(NS_PER_S / metrics.settings()["sample_rate_hz"]))
    duration_s = _configured_duration_s(run.config)
    if duration_s is not None:
        steps = step_count(duration_s, period_ns)
        return RunSpan(-period_ns // 2, steps * period_ns + period_ns // 2, steps + 1)
    stamps = _ns(run.state_stamp_s)
    if stamps.size == 0:
        raise AnalysisError(f"run {run.name}: no joint states")
    return RunSpan(int(stamps.min()), int(stamps.max()), 0)


def _kept(stamp_ns: np.ndarray, span: RunSpan) -> np.ndarray:
    """Mask of the messages to use: inside the span and not before an earlier kept message of
    the topic (arrival order; a repeated stamp is kept here and counted as a duplicate later)."""
    keep = (stamp_ns >= span.start_ns) & (stamp_ns <= span.end_ns)
    if keep.any():
        inside = stamp_ns[keep]
        in_order = inside >= np.maximum.accumulate(inside)
        keep[np.flatnonzero(keep)[~in_order]] = False
    return keep


def guarded(run: RunData) -> tuple[RunData, RunSpan, int]:
    """`run` without the messages stamped outside its span or out of order, the span, and the
    number of messages left out (module docstring)."""
    span = run_span(run)
    masks = {name: _kept(_ns(getattr(run, f"{name}_stamp_s")), span)
             for name in ("state", "reference", "command")}
    rejected = sum(int((~mask).sum()) for mask in masks.values())
    if not rejected:
        return run, span, 0
    state, reference, command = masks["state"], masks["reference"], masks["command"]
    changes: dict[str, Any] = dict(
        state_stamp_s=run.state_stamp_s[state], position=run.position[state], velocity=run.velocity[state],
        applied_torque=run.applied_torque[state], reference_stamp_s=run.reference_stamp_s[reference],
        reference_position=run.reference_position[reference],
        reference_velocity=run.reference_velocity[reference], command_stamp_s=run.command_stamp_s[command],
        command_torque=run.command_torque[command])
    if run.command_velocity_mode is not None:
        changes["command_velocity_mode"] = run.command_velocity_mode[command]
    return dataclasses.replace(run, **changes), span, rejected


def _segments(mask: np.ndarray) -> list[tuple[int, int]]:
    """[start, stop) index ranges of the maximal runs of True in `mask`."""
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(edges == 1).tolist(), np.flatnonzero(edges == -1).tolist()))


def _mixed_wmcnr(run: RunData) -> tuple[np.ndarray, int, int]:
    """WMCNR over the torque part of a mixed run (module docstring): (per joint, filled samples,
    commands left out: velocity mode or stretches too short for the filter)."""
    assert run.command_velocity_mode is not None
    order = np.argsort(_ns(run.command_stamp_s), kind="stable")
    torque_mode = ~run.command_velocity_mode[order]
    stamps, torque = run.command_stamp_s[order], run.command_torque[order]
    pad = 3 * (2 * len(metrics.torque_filter_sos()) + 1)
    error = np.zeros(len(run.joint_names))
    energy = np.zeros(len(run.joint_names))
    filled = used = 0
    for start, stop in _segments(torque_mode):
        t, u, gaps = _uniform_command(run, stamps[start:stop], torque[start:stop])
        if t.size <= pad:
            continue
        weights = metrics.sample_weights(t)[:, None]
        u_f = metrics.filter_torque(u)
        error += np.sum((u_f - u) ** 2 * weights, axis=0)
        energy += np.sum(u_f ** 2 * weights, axis=0)
        filled, used = filled + gaps, used + (stop - start)
    if not used:
        raise AnalysisError(f"run {run.name}: no stretch of torque commands long enough for the WMCNR "
                            f"filter (more than {pad} samples) between the velocity commands")
    if np.any(energy == 0.0):
        raise AnalysisError(f"run {run.name}: the filtered torque of the torque part is identically zero")
    return error / energy, filled, int(torque_mode.size - used)


def analyze_run(run: RunData) -> list[ResultRow]:
    """Angle WMISE and WMCNR per joint of one run (see the module docstring)."""
    _check_shape(run, "position", run.position, run.state_stamp_s)
    _check_shape(run, "applied_torque", run.applied_torque, run.state_stamp_s, allow_empty=True)
    _check_shape(run, "reference_position", run.reference_position, run.reference_stamp_s)
    _check_shape(run, "command_torque", run.command_torque, run.command_stamp_s, allow_empty=True)
    if run.command_velocity_mode is not None and run.command_velocity_mode.shape != run.command_stamp_s.shape:
        raise AnalysisError(f"run {run.name}: command_velocity_mode has shape {run.command_velocity_mode.shape}, "
                            f"expected {run.command_stamp_s.shape}")
    run, span, rejected = guarded(run)
    velocity_commands = command_duplicates = 0
    try:
        match = metrics.match_by_stamp(_ns(run.reference_stamp_s), _ns(run.state_stamp_s))
        if match.index_a.size < 2:
            raise AnalysisError(f"run {run.name}: fewer than 2 reference stamps match a joint "
                                f"state stamp")
        t = run.state_stamp_s[match.index_b]
        angle = np.asarray(metrics.wmise(run.reference_position[match.index_a], run.position[match.index_b], t))
        if run.command_velocity_mode is not None and run.command_velocity_mode.any():
            source = "command (torque part)"
            noise, filled, velocity_commands = _mixed_wmcnr(run)
            command_duplicates = int(run.command_stamp_s.size - np.unique(_ns(run.command_stamp_s)).size)
        else:
            if run.command_torque.shape[1]:
                source, u_t, u = "command", run.command_stamp_s, run.command_torque
            elif run.applied_torque.shape[1]:
                source, u_t, u = "applied", run.state_stamp_s, run.applied_torque
            else:
                raise AnalysisError(f"run {run.name}: neither the command nor the joint states carry "
                                    f"a torque (effort) for WMCNR")
            if u_t.size < 2:
                raise AnalysisError(f"run {run.name}: fewer than 2 torque samples inside the run's span")
            command_duplicates = int(u_t.size - np.unique(_ns(u_t)).size)
            u_t, u, filled = _uniform_command(run, u_t, u)
            noise = np.asarray(metrics.wmcnr(u, u_t))
    except MetricsError as error:
        raise AnalysisError(f"run {run.name}: {error}") from None
    samples = int(match.index_a.size)
    complete = samples == span.expected_samples if span.expected_samples else (
        match.unmatched_a == 0 and match.unmatched_b == 0)
    return [ResultRow(controller=run.label("controller"), platform=run.label("platform"),
                      arm=run.label("arm"), joint=joint, wmise=float(angle[j]),
                      wmcnr=float(noise[j]), run=run.name, samples=samples,
                      torque_source=source, unmatched_states=match.unmatched_b,
                      unmatched_references=match.unmatched_a,
                      duplicate_messages=match.duplicates_a + match.duplicates_b + command_duplicates,
                      filled_command_gaps=int(filled), expected_samples=span.expected_samples,
                      complete=bool(complete), rejected_stamps=rejected, velocity_commands=velocity_commands)
            for j, joint in enumerate(run.joint_names)]


def torque_wmise(experiment: RunData, simulation: RunData) -> np.ndarray:
    """(joints,) torque WMISE (eq. 5.22) of the simulation's commanded torque [N m] against the
    section 5.2 low-pass of the experiment's commanded torque, sample by sample on the 2 ms grid
    (sections 5.2.1 and 7.4: the PID experiment's filtered torques against a model's simulation
    under the same PID; the model's torques are not filtered, it has no control noise).
    MetricsError naming the run when either has no torque or they are not on one time grid."""
    for name, run in (("experiment", experiment), ("simulation", simulation)):
        if run.command_torque.ndim != 2 or run.command_torque.shape[1] == 0:
            raise MetricsError(f"{name} run {run.name}: no commanded torque (a velocity-mode run?)")
    if (experiment.command_torque.shape != simulation.command_torque.shape
            or not np.array_equal(experiment.command_stamp_s, simulation.command_stamp_s)):
        raise MetricsError(f"runs {experiment.name} and {simulation.name} are not on the same time grid: "
                           f"{experiment.command_torque.shape} vs {simulation.command_torque.shape}")
    metrics.check_uniform(experiment.command_stamp_s)
    filtered = metrics.filter_torque(experiment.command_torque)
    return np.asarray(metrics.wmise(filtered, simulation.command_torque, experiment.command_stamp_s))


def completeness(rows: list[ResultRow]) -> str:
    """One line of a run's rows: samples used of expected, complete or not, what was left out."""
    if not rows:
        return "no rows"
    row = rows[0]
    of = f" of {row.expected_samples}" if row.expected_samples else ""
    parts = [f"{row.samples}{of} samples", "complete" if row.complete else "INCOMPLETE"]
    if row.rejected_stamps:
        parts.append(f"{row.rejected_stamps} messages stamped outside the run's span or out of order left out")
    if row.duplicate_messages:
        parts.append(f"{row.duplicate_messages} messages repeating a stamp left out (a second publisher?)")
    if row.velocity_commands:
        parts.append(f"WMCNR over the torque part: {row.velocity_commands} velocity-mode commands left out")
    return ", ".join(parts)


def flagged(rows: list[ResultRow]) -> bool:
    """True when the rows rest on less than a whole, clean run (completeness() says what)."""
    return bool(rows) and (not rows[0].complete or bool(rows[0].rejected_stamps or rows[0].duplicate_messages
                                                        or rows[0].velocity_commands))


def _commands(bag: Bag) -> tuple[np.ndarray, np.ndarray, tuple[str, ...], np.ndarray | None, np.ndarray | None]:
    """/pa10/command as (stamps s, torque (K, joints) or (K, 0), joint names, velocity-mode mask,
    commanded velocities (K, joints) rad/s or None when no command carries one).

    A bag of one mode reads as one series (mask None). A bag of both (a switch through PA10_vel:
    torque commands with effort, velocity commands with effort empty) reads message by message:
    torque rows NaN where the command is a velocity command, and the mask says which."""
    try:
        command = bag.joint_states(COMMAND_TOPIC)
        velocity = command.velocity if command.velocity.shape[1] else None
        return command.stamp_s, command.effort, command.names, None, velocity
    except BagError as error:
        first_error = error
    messages = bag.messages(COMMAND_TOPIC)
    names = tuple(messages[0].name)
    width = len(names)
    sizes = {(len(m.name), len(m.effort), len(m.velocity)) for m in messages}
    # torque commands carry an effort per joint; velocity commands none (a velocity, or nothing
    # in a bag written from a RunData, which keeps no commanded velocity)
    layouts = {(width, width, 0), (width, width, width), (width, 0, width), (width, 0, 0)}
    if not sizes <= layouts or len({effort for _, effort, _ in sizes}) < 2 or any(
            tuple(m.name) != names for m in messages):
        raise first_error
    stamp_ns = np.array([int(m.header.stamp.sec) * NS_PER_S + int(m.header.stamp.nanosec) for m in messages],
                        dtype=np.int64)
    if np.any(np.diff(stamp_ns) < 0):
        raise first_error
    velocity_mode = np.array([len(m.effort) == 0 for m in messages])
    torque = np.full((len(messages), width), np.nan)
    velocity = np.full((len(messages), width), np.nan)
    for k, m in enumerate(messages):
        if len(m.effort):
            torque[k] = m.effort
        if len(m.velocity):
            velocity[k] = m.velocity
    has_velocity = bool(np.isfinite(velocity).any())
    return stamp_ns * 1e-9, torque, names, velocity_mode, velocity if has_velocity else None


def run_data_topics(*, sensors: bool = True) -> list[str]:
    """The topics `run_data_from_bag` reads (a Bag given to it must hold them)."""
    topics = [STATE_TOPIC, COMMAND_TOPIC, REFERENCE_TOPIC, load_settings()["bags"]["config_topic"]]
    return topics + ([GRAVITY_TOPIC, IMU_TOPIC] if sensors else [])


def run_data_from_bag(bag: Bag | str | os.PathLike[str], *, sensors: bool = True) -> RunData:
    """RunData of a bag (BagError naming the bag and the problem: missing topic, no config, ...).

    sensors=False leaves out the gravity estimate and the IMU (only the plots need them).
    """
    if not isinstance(bag, Bag):
        bag = read_bag(bag, topics=run_data_topics(sensors=sensors))
    config = bag.config
    state = bag.joint_states(STATE_TOPIC)
    reference = bag.joint_states(REFERENCE_TOPIC)
    command_stamp_s, command_torque, command_names, velocity_mode, command_velocity = _commands(bag)
    for topic, names in ((REFERENCE_TOPIC, reference.names), (COMMAND_TOPIC, command_names)):
        if names != state.names:
            raise BagError(f"bag {bag.path}: {topic} joints {list(names)} differ "
                           f"from {STATE_TOPIC} joints {list(state.names)}")
    gravity = bag.vector3_stamped(GRAVITY_TOPIC) if bag.has_topic(GRAVITY_TOPIC) else None
    imu = bag.imu(IMU_TOPIC) if bag.has_topic(IMU_TOPIC) else None
    return RunData(
        name=str(bag.path), config=config, joint_names=state.names,
        state_stamp_s=state.stamp_s, position=state.position, velocity=state.velocity,
        applied_torque=state.effort, reference_stamp_s=reference.stamp_s,
        reference_position=reference.position, reference_velocity=reference.velocity,
        command_stamp_s=command_stamp_s, command_torque=command_torque, command_velocity_mode=velocity_mode,
        command_velocity=command_velocity,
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
    if run.command_velocity_mode is None:
        commands = schema.joint_state_batch(command_ns, names, velocity=run.command_velocity,
                                            effort=run.command_torque)
    else:  # a mixed run: a velocity command carries no effort
        commands = [schema.serialize(schema.joint_state(t, names, effort=() if velocity else u))
                    for t, u, velocity in zip(command_ns.tolist(), run.command_torque, run.command_velocity_mode)]
    streams.append((command_ns, 4, COMMAND_TOPIC, commands))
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
