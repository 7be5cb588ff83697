"""Friction identification from constant-velocity runs (thesis section 4.3.2, steps 1-9).

Protocol (steps 1-2), ``run_protocol``: per joint, through the arm's velocity mode (PA10_vel,
``ArmCommand.velocity``; the other joints commanded to 0), a warm-up along a sinusoid across the
joint's safe window, then every velocity of the thesis' grid (footnote 3), both signs, swept
back and forth across the window centred on its middle, one recorded run each.

Estimation (steps 3-9), ``estimate_point``: keep the constant-velocity part, flag the run when
its mean velocity misses the command by more than 0.05 rad/s (step 4), smooth the applied torque
with a moving average of length N/40 (eq. 4.3), drop the first and last 10 %, subtract the
modelled gravity torque at the measured angle, average. ``friction_table`` turns the accepted
points into a ``pa10_dynamics.FrictionTable`` (eq. 3.19) at the velocities actually reached,
with the number of samples behind each point.

Units: rad, rad/s, N m joint side, s.
"""
from __future__ import annotations

import math
import os
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from pa10_bags import BagError, BagWriter, config_topic, graph_topics, load_metadata, read_bag, schema
from pa10_dynamics import JOINT_NAMES, FrictionTable, PA10Model
from pa10_dynamics.friction import JointFriction
from pa10_metrics.run import RunData
from pa10_sim import ArmCommand, ArmPlant

from .common import PERIOD_S, IdentifyError, Recorder, identification_run, joint_index, run_joint, settings

STATE_TOPIC = "/pa10/joint_states"
COMMAND_TOPIC = "/pa10/command"
EXPERIMENT = "identify_friction"


def thesis_grid(joint: str) -> np.ndarray:
    """The positive velocities [rad/s] of the thesis' grid for ``joint`` (4.3.2 footnote 3),
    increasing; the protocol runs each with both signs."""
    s = settings()["friction"]
    ranges = [*s["grid_common_rad_s"], s["grid_high_rad_s"][JOINT_NAMES[joint_index(joint)]]]
    values: list[float] = []
    for first, last, step in ranges:
        count = int(round((last - first) / step)) + 1
        values.extend(round(first + k * step, 6) for k in range(count))
    return np.array(sorted(set(values)))


def friction_run(name: str, joint: str, commanded_velocity_rad_s: float, stamp_s: np.ndarray, position: np.ndarray,
                 velocity: np.ndarray, applied_torque: np.ndarray,
                 command_velocity: np.ndarray | None = None) -> RunData:
    """One constant-velocity run of one joint as a RunData: stamps (N,) s; position, velocity,
    applied_torque (N, 6) in JOINT_NAMES order (rad, rad/s, N m); command_velocity (N,) rad/s,
    the tested joint's command in force at each sample (the other joints' 0; None when only the
    configuration gives it). The configuration: experiment, name, joint, velocity_rad_s."""
    j = joint_index(joint)
    command = None
    if command_velocity is not None:
        command = np.zeros((len(stamp_s), 6))
        command[:, j] = command_velocity
    return identification_run(name, _run_config(name, joint, commanded_velocity_rad_s), stamp_s, position, velocity,
                              applied_torque, command_velocity=command)


def _run_config(name: str, joint: str, velocity_rad_s: float) -> dict[str, Any]:
    return {"experiment": EXPERIMENT, "name": name, "joint": joint, "velocity_rad_s": float(velocity_rad_s)}


def commanded_velocity(run: RunData) -> float:
    """The commanded velocity [rad/s] of a friction run (its configuration's ``velocity_rad_s``)."""
    return float(run.config["velocity_rad_s"])


def joint_command_velocity(run: RunData) -> np.ndarray | None:
    """(N,) rad/s: the tested joint's velocity command in force at each state, or None."""
    if run.command_velocity is None:
        return None
    return run.command_velocity[:, joint_index(run_joint(run))]


@dataclass(frozen=True)
class FrictionPoint:
    """Steps 3-9 on one run: the friction torque [N m] at the velocity reached [rad/s] (the mean
    over the constant-velocity part), ``samples`` = N-bar of step 9. ``accepted`` False flags a
    run discarded by step 4 (or a torque against the motion) with the ``reason``."""

    run: str
    joint: str
    commanded_rad_s: float
    reached_rad_s: float
    torque_nm: float
    samples: int
    accepted: bool
    reason: str = ""

    def to_dict(self) -> dict[str, Any]:
        return {"run": self.run, "joint": self.joint, "commanded_rad_s": self.commanded_rad_s,
                "reached_rad_s": round(self.reached_rad_s, 6), "torque_nm": round(self.torque_nm, 6),
                "samples": self.samples, "accepted": self.accepted, "reason": self.reason}


# --- steps 3-9 ---------------------------------------------------------------------------------

def _moving_average(x: np.ndarray, length: int) -> np.ndarray:
    """Centred moving average of odd ``length`` (eq. 4.3 divided by 2n + 1), zero padded at the
    ends: the boundary effects that step 6 removes."""
    return np.convolve(x, np.full(length, 1.0 / length), mode="same")


def _period(run: RunData) -> float:
    steps = np.diff(run.state_stamp_s)
    if steps.size == 0 or not np.all(steps > 0.0):
        raise IdentifyError(f"run {run.name}: stamps must increase strictly (got {run.state_stamp_s.size} samples)")
    return float(np.median(steps))


def constant_velocity_part(run: RunData) -> slice:
    """Step 3: the samples where the joint moved at a constant velocity (see data/identify.yaml,
    friction.constant_velocity). IdentifyError when it never does in the commanded direction."""
    c = settings()["friction"]["constant_velocity"]
    j = joint_index(run_joint(run))
    command = commanded_velocity(run)
    if not (math.isfinite(command) and command != 0.0):
        raise IdentifyError(f"run {run.name}: the commanded velocity must be finite and nonzero, got {command}")
    joint_command = joint_command_velocity(run)
    if joint_command is not None:
        phase = np.flatnonzero(np.isclose(joint_command, command, rtol=0.0, atol=1e-9))
        if phase.size == 0:
            raise IdentifyError(f"run {run.name}: joint {run_joint(run)} is never commanded "
                                f"{command} rad/s")
        begin, end = int(phase[0]), int(phase[-1]) + 1
    else:
        begin, end = 0, run.state_stamp_s.size
    period = _period(run)
    width = max(1, int(round(c["smoothing_s"] / period)) | 1)
    velocity = run.velocity[begin:end, j]
    if velocity.size < width:
        raise IdentifyError(f"run {run.name}: joint {run_joint(run)} never reaches a constant velocity: "
                            f"the commanded phase lasts only {velocity.size} samples")
    smooth = np.convolve(velocity, np.full(width, 1.0 / width), mode="valid")
    offset = width // 2  # smooth[i] is centred on velocity[i + offset]
    # the plateau: the median of the commanded phase's second half, after any slow breakaway
    plateau = float(np.median(smooth[smooth.size // 2:]))
    band = max(c["band_abs_rad_s"], c["band_rel"] * abs(plateau))
    if plateau * command <= 0.0 or abs(plateau) < c["band_abs_rad_s"]:
        raise IdentifyError(f"run {run.name}: joint {run_joint(run)} never reaches a constant velocity in "
                            f"the commanded direction (median {plateau:.4f} rad/s for a command of "
                            f"{command} rad/s)")
    inside = np.flatnonzero(np.abs(smooth - plateau) <= band)
    first, last = int(inside[0]) + offset, int(inside[-1]) + offset + 1
    minimum = int(math.ceil(c["min_duration_s"] / period))
    if last - first < minimum:
        raise IdentifyError(f"run {run.name}: joint {run_joint(run)} never reaches a constant velocity: "
                            f"it stays within {band:.4f} rad/s of {plateau:.4f} rad/s for "
                            f"{(last - first) * period:.3f} s, less than {c['min_duration_s']} s")
    segment = velocity[first:last]
    t = np.arange(segment.size) * period
    drift = float(np.polyfit(t, segment, 1)[0] * t[-1])
    if abs(drift) > band:
        raise IdentifyError(f"run {run.name}: joint {run_joint(run)} never reaches a constant velocity: "
                            f"it drifts by {drift:.4f} rad/s over the selected {t[-1]:.2f} s "
                            f"(band {band:.4f} rad/s)")
    return slice(begin + first, begin + last)


def estimate_point(run: RunData, model: PA10Model) -> FrictionPoint:
    """Steps 3-9 of section 4.3.2 on one run; the gravity of step 7 is ``model.gravity`` at the
    measured angles (joint side N m)."""
    s = settings()["friction"]
    j = joint_index(run_joint(run))
    for name in ("position", "velocity", "applied_torque"):
        array = getattr(run, name)
        if array.shape != (run.state_stamp_s.size, 6) or not np.all(np.isfinite(array)):
            raise IdentifyError(f"run {run.name}: {name} must be finite with shape "
                                f"({run.state_stamp_s.size}, 6), got {array.shape}")
    part = constant_velocity_part(run)                                   # step 3
    reached = float(np.mean(run.velocity[part, j]))                      # steps 4 and 9
    torque = run.applied_torque[part, j]
    n = torque.size
    # step 5: 2n+1 = N/40, N = the samples of the selected part (what the filter runs over),
    # rounded up to an odd length
    length = max(1, int(round(n * s["filter_length_fraction"])) | 1)
    smoothed = _moving_average(torque, length)
    cut = int(n * s["trim_fraction"])                                    # step 6
    kept = slice(cut, n - cut)
    positions = run.position[part][kept]
    gravity = np.array([model.gravity(q)[j] for q in positions])        # step 7
    residual = smoothed[kept] - gravity
    estimate = float(np.mean(residual))                                  # steps 8-9
    command = commanded_velocity(run)
    tolerance = s["velocity_tolerance_rad_s"]
    accepted, reason = True, ""
    if abs(reached - command) > tolerance:                               # step 4
        accepted = False
        reason = (f"mean velocity {reached:.4f} rad/s misses the command {command} rad/s by more "
                  f"than {tolerance} rad/s")
    elif estimate * reached <= 0.0:
        accepted = False
        reason = f"friction torque {estimate:.4f} N m does not oppose the motion"
    return FrictionPoint(run.name, run_joint(run), float(command), reached, estimate, int(residual.size),
                         accepted, reason)


def estimate_or_flag(run: RunData, model: PA10Model) -> FrictionPoint:
    """``estimate_point``, or for a run without a constant-velocity part a flagged point (reason:
    the refusal; reached = mean velocity of the commanded phase, torque NaN, 0 samples): the
    protocol's runs at velocities the arm cannot hold are reported, not fatal."""
    try:
        return estimate_point(run, model)
    except IdentifyError as error:
        j = joint_index(run_joint(run))
        joint_command = joint_command_velocity(run)
        phase = (np.ones(run.state_stamp_s.size, dtype=bool) if joint_command is None
                 else joint_command == commanded_velocity(run))
        reached = float(np.mean(run.velocity[phase, j])) if phase.any() else 0.0
        return FrictionPoint(run.name, run_joint(run), float(commanded_velocity(run)), reached, math.nan, 0,
                             False, str(error))


def friction_table(points: Iterable[FrictionPoint], prior: FrictionTable) -> FrictionTable:
    """The identified table (eq. 3.19): for every joint with accepted points, those points at
    their reached velocities (runs of one commanded velocity merged, sample-weighted), static
    levels = the torques at the lowest velocity of each sign (4.3.2: "the torque required to
    initialise motion is estimated using the lowest possible velocity"); the other joints, and a
    side without points, keep ``prior``'s curve or static level."""
    by_joint: dict[str, dict[float, list[FrictionPoint]]] = {}
    for p in points:
        if p.accepted:
            by_joint.setdefault(p.joint, {}).setdefault(p.commanded_rad_s, []).append(p)
    curves = []
    for name, old in zip(JOINT_NAMES, prior.joints):
        groups = by_joint.get(name)
        if not groups:
            curves.append(old)
            continue
        rows = []
        for members in groups.values():
            weights = np.array([m.samples for m in members], dtype=float)
            rows.append((float(np.average([m.reached_rad_s for m in members], weights=weights)),
                         float(np.average([m.torque_nm for m in members], weights=weights)),
                         float(weights.sum())))
        rows.sort()
        velocity = np.array([r[0] for r in rows])
        if np.any(np.diff(velocity) <= 0.0):
            raise IdentifyError(f"joint {name}: two commanded velocities reached the same mean "
                                f"velocity {velocity.tolist()}")
        if velocity.size < 2:
            raise IdentifyError(f"joint {name}: only {velocity.size} accepted point; a table needs 2")
        torque = np.array([r[1] for r in rows])
        positive, negative = velocity > 0.0, velocity < 0.0
        static_positive = float(torque[positive][0]) if positive.any() else old.static_positive
        static_negative = float(torque[negative][-1]) if negative.any() else old.static_negative
        curves.append(JointFriction(velocity, torque, static_positive, static_negative,
                                    np.array([r[2] for r in rows])))
    return FrictionTable(curves, prior.stick_velocity)


def identify(runs: Iterable[RunData], model: PA10Model) -> list[FrictionPoint]:
    """``estimate_point`` of every run (IdentifyError of the first unusable run)."""
    return [estimate_point(run, model) for run in runs]


def save_table(path: str | os.PathLike[str], table: FrictionTable, points: Sequence[FrictionPoint]) -> Path:
    """Write the table (FrictionTable.save) with a header listing every run's outcome, and the
    per-run report next to it (``<path stem>.report.yaml``); returns the report's path."""
    flagged = [p for p in points if not p.accepted]
    joints = sorted({p.joint for p in points}, key=JOINT_NAMES.index)
    lines = [f"Identified by `pa10 identify friction` (thesis 4.3.2 steps 3-9) for joints {', '.join(joints)};",
             "the other joints are copied from the prior table.",
             f"{len(points) - len(flagged)} of {len(points)} runs accepted; flagged (not in the table):"]
    lines += [f"  {p.joint} {p.commanded_rad_s:+.3f} rad/s: {p.reason}" for p in flagged] or ["  none"]
    target = Path(path)
    table.save(target, header="\n".join(lines))
    report = target.with_name(target.stem + ".report.yaml")
    report.write_text(yaml.safe_dump({"runs": [p.to_dict() for p in points]}, sort_keys=False))
    return report


# --- steps 1-2: the protocol on the (simulated) arm ------------------------------------------

def _move(recorder: Recorder, target: np.ndarray) -> None:
    """Velocity-mode P control of every joint to ``target`` [rad], then at rest (not a run)."""
    s = settings()["friction"]
    plant = recorder.plant
    for _ in range(int(s["positioning_timeout_s"] / PERIOD_S)):
        m = plant.measure()
        error = target - m.position
        if np.max(np.abs(error)) < s["positioning_tolerance_rad"] and np.max(np.abs(plant.velocity)) < 1e-3:
            return
        command = np.clip(s["positioning_gain_per_s"] * error, -s["positioning_speed_rad_s"],
                          s["positioning_speed_rad_s"])
        recorder.step(ArmCommand.velocity(command))
    raise IdentifyError(f"positioning to {np.round(target, 4).tolist()} rad did not settle within "
                        f"{s['positioning_timeout_s']} s")


def _hold(recorder: Recorder, duration_s: float) -> None:
    for _ in range(int(round(duration_s / PERIOD_S))):
        recorder.step(ArmCommand.velocity(np.zeros(6)))


def _warmup(recorder: Recorder, j: int, centre: float, amplitude: float, duration_s: float) -> None:
    """Step 1: the joint follows centre + amplitude sin(w t) (velocity mode) for duration_s."""
    omega = 2.0 * math.pi / settings()["friction"]["warmup_period_s"]
    command = np.zeros(6)
    for k in range(int(round(duration_s / PERIOD_S))):
        command[j] = amplitude * omega * math.cos(omega * k * PERIOD_S)
        recorder.step(ArmCommand.velocity(command))


def _window(joint: str) -> tuple[float, float]:
    lo, hi = (float(x) for x in settings()["friction"]["safe_window_rad"][joint])
    return lo, hi


@dataclass(frozen=True)
class PlannedRun:
    """One constant-velocity run of the protocol: ``joint`` at ``velocity_rad_s`` from the
    posture with the joint at ``start_rad`` (the whole start posture ``start_posture``, rad),
    over ``travel_rad``; ``limit_cycles``: where a joint that cannot follow ends its run (three
    times the planned duration plus 2 s), in 2 ms cycles."""

    joint: str
    velocity_rad_s: float
    start_posture: np.ndarray
    travel_rad: float

    @property
    def start_rad(self) -> float:
        return float(self.start_posture[joint_index(self.joint)])

    @property
    def limit_cycles(self) -> int:
        return int(3.0 * self.travel_rad / abs(self.velocity_rad_s) / PERIOD_S) + int(2.0 / PERIOD_S)

    @property
    def name(self) -> str:
        v = self.velocity_rad_s
        return f"friction_{self.joint}_{'p' if v > 0 else 'n'}{abs(v):.3f}"


@dataclass(frozen=True)
class JointPlan:
    """The protocol of one joint: its posture (rad), the warm-up's centre and amplitude (rad)
    and its runs, in the order the sequential protocol runs them."""

    joint: str
    posture: np.ndarray
    centre_rad: float
    amplitude_rad: float
    runs: tuple[PlannedRun, ...]


def plan_protocol(joints: Sequence[str], velocities: Mapping[str, Sequence[float]] | None = None,
                  warmup_s: float | None = None, max_run_s: float | None = None) -> tuple[float, list[JointPlan]]:
    """Steps 1-2 as a plan: (warm-up duration s, per joint its posture and runs); the options
    checked (IdentifyError naming the bad one). See ``run_protocol``."""
    s = settings()["friction"]
    warmup_s = float(s["warmup_s"] if warmup_s is None else warmup_s)
    if not (math.isfinite(warmup_s) and warmup_s >= 0.0):
        raise IdentifyError(f"warmup_s must be finite and >= 0, got {warmup_s}")
    if max_run_s is not None and not (math.isfinite(max_run_s) and max_run_s > 0.0):
        raise IdentifyError(f"max_run_s must be finite and > 0, got {max_run_s}")
    plans = []
    for joint in joints:
        j = joint_index(joint)
        grid = thesis_grid(joint) if not velocities or joint not in velocities else np.asarray(
            velocities[joint], dtype=float)
        if grid.size == 0 or np.any(grid <= 0.0) or not np.all(np.isfinite(grid)):
            raise IdentifyError(f"joint {joint}: velocities must be finite and > 0 (magnitudes), "
                                f"got {grid.tolist()}")
        lo, hi = _window(joint)
        centre, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
        posture = np.array(s["posture_rad"], dtype=float)
        posture[j] = centre
        runs = []
        for magnitude in grid:
            travel = 2.0 * (half - magnitude * s["brake_time_s"])
            if max_run_s is not None:
                travel = min(travel, magnitude * max_run_s)
            if travel <= 0.0:
                raise IdentifyError(f"joint {joint}: the safe window [{lo}, {hi}] rad is too small "
                                    f"to run at {magnitude} rad/s")
            for sign in (1.0, -1.0):
                start = posture.copy()
                start[j] = centre - sign * travel / 2.0
                runs.append(PlannedRun(joint, float(sign * magnitude), start, float(travel)))
        plans.append(JointPlan(joint, posture, centre, half * 0.9, tuple(runs)))
    return warmup_s, plans


def run_protocol(plant: ArmPlant, joints: Sequence[str], velocities: Mapping[str, Sequence[float]] | None = None,
                 warmup_s: float | None = None, max_run_s: float | None = None,
                 on_run: Callable[[RunData], None] | None = None) -> list[RunData]:
    """Steps 1-2 on ``plant`` for each joint: the warm-up (``warmup_s``, default the thesis' 10
    minutes), then per velocity magnitude of ``velocities[joint]`` (default ``thesis_grid``) a run
    at +v and one at -v, centred on the safe window's middle, covering the window (less the
    braking margin |v| brake_time at each end) or |v| max_run_s when that is shorter.
    ``on_run`` sees every run as it finishes (e.g. to write its bag). One run after the other on
    the one arm; ``friction_batch.run_protocol_batch`` runs them together."""
    warmup_s, plans = plan_protocol(joints, velocities, warmup_s, max_run_s)
    recorder = Recorder(plant)
    runs = []
    for plan in plans:
        j = joint_index(plan.joint)
        _move(recorder, plan.posture)
        if warmup_s > 0.0:
            _warmup(recorder, j, plan.centre_rad, plan.amplitude_rad, warmup_s)
            _move(recorder, plan.posture)
        for planned in plan.runs:
            _move(recorder, planned.start_posture)
            runs.append(_one_run(recorder, planned))
            if on_run is not None:
                on_run(runs[-1])
    return runs


def _one_run(recorder: Recorder, planned: PlannedRun) -> RunData:
    s = settings()["friction"]
    j = joint_index(planned.joint)
    plant = recorder.plant
    recorder.start()
    _hold(recorder, s["rest_before_s"])
    command = np.zeros(6)
    command[j] = planned.velocity_rad_s
    sign = math.copysign(1.0, planned.velocity_rad_s)
    for _ in range(planned.limit_cycles):   # a joint that cannot follow still ends its run
        if sign * (plant.measure().position[j] - planned.start_rad) >= planned.travel_rad:
            break
        recorder.step(ArmCommand.velocity(command))
    _hold(recorder, s["rest_after_s"])
    return recorder.stop(planned.name, _run_config(planned.name, planned.joint, planned.velocity_rad_s))


# --- bags -------------------------------------------------------------------------------------

def write_bag(path: str | os.PathLike[str], run: RunData, config: Mapping[str, Any] | None = None, *, overwrite: bool = False) -> None:
    """The run as a bag of the graph: the configuration (experiment, joint, velocity_rad_s, ...),
    /clock, /pa10/joint_states (position, velocity, effort = applied torque) and /pa10/command
    (velocity = the commanded joint velocities, stamped like the state it answers)."""
    stamps = np.round(run.state_stamp_s * 1e9).astype(np.int64)
    command = np.zeros((stamps.size, 6))
    j = joint_index(run_joint(run))
    joint_command = joint_command_velocity(run)
    command[:, j] = joint_command if joint_command is not None else commanded_velocity(run)
    types = graph_topics()
    states = schema.joint_state_batch(stamps, JOINT_NAMES, run.position, run.velocity, run.applied_torque)
    commands = schema.joint_state_batch(stamps, JOINT_NAMES, velocity=command)
    document = {"experiment": EXPERIMENT, "name": run.name, "joint": run_joint(run),
                "velocity_rad_s": commanded_velocity(run), **(config or {})}
    with BagWriter(path, overwrite=overwrite) as bag:
        bag.write_config(document, log_time_ns=int(stamps[0]))
        for topic in ("/clock", STATE_TOPIC, COMMAND_TOPIC):
            bag.add_topic(topic, types[topic])
        for k, t in enumerate(stamps.tolist()):
            bag.write("/clock", schema.serialize(schema.clock(t)), t, t)
            bag.write(STATE_TOPIC, states[k], t, t)
            bag.write(COMMAND_TOPIC, commands[k], t, t)


def _columns(names: tuple[str, ...], array: np.ndarray, path: object, topic: str) -> np.ndarray:
    """``array`` (N, len(names)) with its columns in JOINT_NAMES order."""
    missing = [n for n in JOINT_NAMES if n not in names]
    if missing:
        raise IdentifyError(f"bag {path}: {topic} has no joint(s) {missing}")
    return array[:, [names.index(n) for n in JOINT_NAMES]]


def run_from_bag(path: str | os.PathLike[str]) -> RunData:
    """A RunData from a bag: the applied torque = effort of /pa10/joint_states; the commanded
    velocity from the velocity field of /pa10/command (the command in force at each state), or
    from the configuration (``joint``, ``velocity_rad_s``). IdentifyError / BagError naming the
    bag and what is missing."""
    # checked on metadata.yaml first: read_bag(topics=...) of a bag holding none of them fails
    # with an unrelated message (rosbags reads every connection when given an empty list)
    present = sorted(entry["topic_metadata"]["name"] for entry in
                     load_metadata(Path(path))["topics_with_message_count"] if entry["message_count"])
    if STATE_TOPIC not in present:
        raise BagError(f"bag {path}: missing topic {STATE_TOPIC} (the measured angles, velocities and "
                       f"applied torques); topics with messages: {', '.join(present) or 'none'}")
    bag = read_bag(path, topics=[STATE_TOPIC, COMMAND_TOPIC, config_topic()])
    state = bag.joint_states(STATE_TOPIC)
    if state.effort.shape[1] == 0 or state.position.shape[1] == 0 or state.velocity.shape[1] == 0:
        raise IdentifyError(f"bag {path}: {STATE_TOPIC} must carry position, velocity and effort "
                            f"(the applied torque); it has {state.position.shape[1]}, "
                            f"{state.velocity.shape[1]}, {state.effort.shape[1]} values per message")
    position, velocity, effort = (_columns(state.names, a, path, STATE_TOPIC)
                                  for a in (state.position, state.velocity, state.effort))
    config = bag.config if bag.has_config else {}
    command = None
    if bag.has_topic(COMMAND_TOPIC):
        series = bag.joint_states(COMMAND_TOPIC)
        if series.velocity.shape[1]:
            series_velocity = _columns(series.names, series.velocity, path, COMMAND_TOPIC)
            # the command in force at each state: the latest one stamped at or before it
            index = np.searchsorted(series.stamp_ns, state.stamp_ns, side="right") - 1
            command = np.where(index[:, None] >= 0, series_velocity[np.clip(index, 0, None)], 0.0)
    joint = config.get("joint")
    if joint is None and command is not None:
        moving = [JOINT_NAMES[i] for i in range(6) if np.any(command[:, i] != 0.0)]
        if len(moving) != 1:
            raise IdentifyError(f"bag {path}: cannot tell the tested joint: {len(moving)} joints "
                                f"have a nonzero velocity command {moving} and the configuration "
                                f"names no 'joint'")
        joint = moving[0]
    if joint is None:
        raise IdentifyError(f"bag {path}: no commanded velocity: {COMMAND_TOPIC} carries no velocity "
                            f"and the configuration has no 'joint' / 'velocity_rad_s'")
    j = joint_index(str(joint))
    commanded = config.get("velocity_rad_s")
    if commanded is None:
        if command is None:
            raise IdentifyError(f"bag {path}: no commanded velocity: {COMMAND_TOPIC} carries no "
                                f"velocity and the configuration has no 'velocity_rad_s'")
        values, counts = np.unique(command[command[:, j] != 0.0, j], return_counts=True)
        if values.size == 0:
            raise IdentifyError(f"bag {path}: joint {joint} is never commanded a nonzero velocity")
        commanded = float(values[np.argmax(counts)])
    return friction_run(str(config.get("name", Path(path).name)), str(joint), float(commanded),
                       state.stamp_s, position, velocity, effort,
                       None if command is None else command[:, j].copy())
