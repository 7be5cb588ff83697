"""The friction protocol of section 4.3.2 (steps 1-2) with its runs as one batch (issue 11).

``run_protocol_batch`` runs the plan of ``friction.plan_protocol`` (the thesis' grid, both
signs, the safe windows) on a batch of simulated arms stepped together by a
``pa10_lab.batch`` engine's ``BatchPlant`` (velocity mode, fixed level base), instead of one run
after the other on one arm (``friction.run_protocol``):

1. the warm-up, one arm per joint in one batch: positioning to the joint's posture, the
   sinusoid across its window for warmup_s (step 1), positioning back;
2. every constant-velocity run of every joint in one batch, each on its own arm that starts
   where its joint's warm-up left the arm (its position and velocity; ``ArmPlant.reset``):
   positioning to the run's start, rest, the commanded velocity until the joint has covered
   the run's travel (or its cycle limit), rest; recorded from the first rest on, as
   ``friction.run_protocol`` records.

Each arm is a copy of the given plant (its nominal model and PlantConfig) with its own noise
stream, ``numpy.random.default_rng([seed, joint index])`` for a warm-up arm and
``[seed, joint index, run number]`` for a run's (run number 1, 2, ... in its joint's plan), so a
run's numbers do not depend on which other joints are in the batch. Each step of
the protocol is the sequential one's (the same positioning law and settle test on the true
velocity, the same rests, the same stop test on the measured angle); what differs is that
the runs no longer follow each other on one arm (no run starts where the previous one ended).

Units: rad, rad/s, N m joint side; s (2 ms cycles).
"""
from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any, Protocol, cast

import numpy as np

from pa10_dynamics import PA10Model
from pa10_lab.batch import engine_named
from pa10_metrics.run import RunData
from pa10_sim import ArmPlant, PlantConfig

from .common import PERIOD_S, IdentifyError, joint_index, settings
from .friction import PlannedRun, friction_run, plan_protocol


class _BatchPlant(Protocol):
    """What the protocol needs of pa10_sim.batch.BatchPlant (and pa10_lab's reference one)."""

    n: int
    failed: list[str | None]

    def step(self, command: np.ndarray, velocity_mode: Any, base: Any, dt: float = ...,
             active: np.ndarray | None = ...) -> Any: ...

    def measure(self) -> Any: ...

    @property
    def position(self) -> np.ndarray: ...

    @property
    def velocity(self) -> np.ndarray: ...

    @property
    def failed_mask(self) -> np.ndarray: ...


def _arm(model: PA10Model, config: PlantConfig, *entropy: int) -> ArmPlant:
    return ArmPlant(model, config, np.random.default_rng(list(entropy)))


class _Positioning:
    """The protocol's moves between runs (``friction._move``), for rows of a batch: velocity-mode
    P control of every joint to the row's target, settled once every angle is within the
    tolerance and every true velocity below 1e-3 rad/s; IdentifyError after the timeout."""

    def __init__(self) -> None:
        s = settings()["friction"]
        self.gain, self.speed = float(s["positioning_gain_per_s"]), float(s["positioning_speed_rad_s"])
        self.tolerance, self.timeout_s = float(s["positioning_tolerance_rad"]), float(s["positioning_timeout_s"])
        self.timeout_cycles = int(self.timeout_s / PERIOD_S)

    def __call__(self, target: np.ndarray, position: np.ndarray,
                 true_velocity: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(velocity command (N, 6) rad/s, settled (N,)) for targets (N, 6) rad."""
        error = target - position
        settled = (np.abs(error).max(axis=1) < self.tolerance) & (np.abs(true_velocity).max(axis=1) < 1e-3)
        return np.clip(self.gain * error, -self.speed, self.speed), settled

    def check(self, moving: np.ndarray, cycles: np.ndarray, target: np.ndarray) -> None:
        late = moving & (cycles >= self.timeout_cycles)
        if late.any():
            r = int(np.flatnonzero(late)[0])
            raise IdentifyError(f"positioning to {np.round(target[r], 4).tolist()} rad did not settle within "
                                f"{self.timeout_s} s")


def _fail_check(plant: _BatchPlant, active: np.ndarray, what: Callable[[int], str]) -> None:
    lost = plant.failed_mask & active
    if lost.any():
        r = int(np.flatnonzero(lost)[0])
        raise IdentifyError(f"{what(r)}: the simulated arm failed: {plant.failed[r]}")


def warm_up(batch_plant: Callable[[Sequence[ArmPlant]], _BatchPlant], arms: Sequence[ArmPlant],
            postures: np.ndarray, joints: Sequence[int], centres: np.ndarray, amplitudes: np.ndarray,
            warmup_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Step 1 for one arm per joint, together: positioning to the posture (J, 6), the sinusoid
    centre + amplitude sin(w t) of joint ``joints[i]`` for warmup_s (velocity mode), positioning
    back. Returns the true positions (J, 6) rad and velocities (J, 6) rad/s at the end and the
    cycles each arm took (J,)."""
    s = settings()["friction"]
    move = _Positioning()
    omega = 2.0 * np.pi / float(s["warmup_period_s"])
    warm_cycles = int(round(warmup_s / PERIOD_S))
    plant = batch_plant(arms)
    n = plant.n
    rows = np.arange(n)
    velocity_mode = np.ones(n, dtype=bool)   # every command of the protocol is a velocity (PA10_vel)
    phase = np.zeros(n, dtype=int)          # 0 positioning, 1 warm-up, 2 positioning back, 3 done
    count = np.zeros(n, dtype=int)          # cycles in the current phase
    total = np.zeros(n, dtype=int)
    joint = np.asarray(joints)
    amplitude_omega = np.asarray(amplitudes) * omega
    while True:
        position, true_velocity = plant.measure().position, plant.velocity
        command, settled = move(postures, position, true_velocity)
        entering = (phase == 0) & settled
        phase[entering], count[entering] = (1 if warm_cycles > 0 else 3), 0
        back = (phase == 1) & (count >= warm_cycles)
        phase[back], count[back] = 2, 0
        arrived = (phase == 2) & settled
        phase[arrived] = 3
        active = phase < 3
        if not active.any():
            break
        positioning = (phase == 0) | (phase == 2)
        move.check(positioning, count, postures)
        warming = phase == 1
        command[warming] = 0.0
        command[rows[warming], joint[warming]] = amplitude_omega[warming] * np.cos(omega * count[warming] * PERIOD_S)
        plant.step(command, velocity_mode, None, PERIOD_S, active)
        _fail_check(plant, active, lambda r: f"warm-up of joint {r}")
        count[active] += 1
        total[active] += 1
    return plant.position, plant.velocity, total


class _Recording:
    """The recorded samples of the runs of a batch, kept in blocks of ``BLOCK`` cycles for every
    row and handed to each row's list at the end of a block (a row's share: its recorded cycles)."""

    BLOCK = 256

    def __init__(self, n: int) -> None:
        b = self.BLOCK
        self.t, self.position, self.velocity, self.effort = (np.empty((b, n)), np.empty((b, n, 6)),
                                                            np.empty((b, n, 6)), np.empty((b, n, 6)))
        self.command, self.mask = np.empty((b, n)), np.zeros((b, n), dtype=bool)
        self.chunks: list[list[tuple[np.ndarray, ...]]] = [[] for _ in range(n)]
        self.b = 0

    def add(self, t: np.ndarray, measurement: Any, command: np.ndarray, recording: np.ndarray) -> None:
        b = self.b
        self.t[b], self.command[b], self.mask[b] = t, command, recording
        self.position[b], self.velocity[b], self.effort[b] = measurement.position, measurement.velocity, measurement.effort
        self.b += 1
        if self.b == self.BLOCK:
            self.flush()

    def flush(self) -> None:
        b = self.b
        mask = self.mask[:b]
        for r in np.flatnonzero(mask.any(axis=0)).tolist():
            keep = mask[:, r]
            self.chunks[r].append((self.t[:b, r][keep], self.position[:b, r][keep], self.velocity[:b, r][keep],
                                   self.effort[:b, r][keep], self.command[:b, r][keep]))
        self.b = 0

    def take(self, r: int) -> tuple[np.ndarray, ...]:
        """Row r's samples (stamps, position, velocity, effort, command), released here."""
        parts, self.chunks[r] = self.chunks[r], []
        return tuple(np.concatenate(column) for column in zip(*parts))


def constant_velocity_runs(batch_plant: Callable[[Sequence[ArmPlant]], _BatchPlant], arms: Sequence[ArmPlant],
                           planned: Sequence[PlannedRun], start_cycles: np.ndarray,
                           on_run: Callable[[RunData], None] | None = None) -> list[RunData]:
    """Step 2 for every run together, run i on arm i from its current state (stamped from
    start_cycles[i] cycles on): positioning to its start posture, rest, the joint at the
    commanded velocity until it has covered the run's travel (or the run's cycle limit), rest;
    recorded from the first rest on, the last state answered by a zero command (as
    ``friction.Recorder``). Runs in the order of ``planned``; ``on_run`` sees each as it ends."""
    s = settings()["friction"]
    move = _Positioning()
    n_before, n_after = int(round(s["rest_before_s"] / PERIOD_S)), int(round(s["rest_after_s"] / PERIOD_S))
    plant = batch_plant(arms)
    n = plant.n
    rows = np.arange(n)
    velocity_mode = np.ones(n, dtype=bool)   # every command of the protocol is a velocity (PA10_vel)
    joint = np.array([joint_index(p.joint) for p in planned])
    velocity = np.array([p.velocity_rad_s for p in planned])
    sign = np.sign(velocity)
    start = np.array([p.start_rad for p in planned])
    travel = np.array([p.travel_rad for p in planned])
    limit = np.array([p.limit_cycles for p in planned])
    target = np.array([p.start_posture for p in planned])
    phase = np.zeros(n, dtype=int)   # 0 positioning, 1 rest before, 2 constant velocity, 3 rest after, 4 done
    count = np.zeros(n, dtype=int)
    cycles = np.asarray(start_cycles, dtype=int).copy()
    recording = _Recording(n)
    runs: list[RunData | None] = [None] * n
    while True:
        measurement = plant.measure()
        command, settled = move(target, measurement.position, plant.velocity)
        went = (phase == 0) & settled
        phase[went], count[went] = 1, 0
        went = (phase == 1) & (count >= n_before)
        phase[went], count[went] = 2, 0
        reached = sign * (measurement.position[rows, joint] - start) >= travel
        went = (phase == 2) & (reached | (count >= limit))
        phase[went], count[went] = 3, 0
        ending = (phase == 3) & (count >= n_after)
        phase[ending] = 4
        active = phase < 4
        move.check(phase == 0, count, target)
        command[phase > 0] = 0.0
        running = phase == 2
        command[rows[running], joint[running]] = velocity[running]
        recording.add(cycles * PERIOD_S, measurement, command[rows, joint], (phase > 0) & (active | ending))
        if ending.any():
            recording.flush()
            for r in np.flatnonzero(ending).tolist():
                p = planned[r]
                t, position, measured, effort, joint_command = recording.take(r)
                run = friction_run(p.name, p.joint, p.velocity_rad_s, t, position, measured, effort, joint_command)
                runs[r] = run
                if on_run is not None:
                    on_run(run)
        if not active.any():
            break
        plant.step(command, velocity_mode, None, PERIOD_S, active)
        _fail_check(plant, active, lambda r: f"run {planned[r].name}")
        count[active] += 1
        cycles[active] += 1
    return [run for run in runs if run is not None]


def run_protocol_batch(plant: ArmPlant, joints: Sequence[str], velocities: Mapping[str, Sequence[float]] | None = None,
                       warmup_s: float | None = None, max_run_s: float | None = None,
                       on_run: Callable[[RunData], None] | None = None, *, seed: int = 0,
                       engine: str | None = None) -> list[RunData]:
    """Steps 1-2 of ``friction.run_protocol``'s plan (same arguments) in two batches (module
    docstring) on copies of ``plant`` (its nominal model and PlantConfig; noise streams from
    ``seed``), stepped by the pa10_lab.batch engine named ``engine`` (default its default).
    Runs in the plan's order (joint, magnitude, + then -); ``on_run`` sees each as it ends."""
    warmup_s, plans = plan_protocol(joints, velocities, warmup_s, max_run_s)
    batch_plant = cast(Callable[[Sequence[ArmPlant]], _BatchPlant], engine_named(engine).plant)
    model, config = plant.model, plant.config
    indices = [joint_index(p.joint) for p in plans]
    warm = [_arm(model, config, seed, j) for j in indices]
    position, true_velocity, took = warm_up(
        batch_plant, warm, np.array([p.posture for p in plans]), indices,
        np.array([p.centre_rad for p in plans]), np.array([p.amplitude_rad for p in plans]), warmup_s)
    planned, arms, start_cycles = [], [], []
    for row, plan in enumerate(plans):
        for number, run in enumerate(plan.runs, start=1):
            arm = _arm(model, config, seed, indices[row], number)
            arm.reset(position[row], true_velocity[row], float(took[row]) * PERIOD_S)
            planned.append(run)
            arms.append(arm)
            start_cycles.append(int(took[row]))
    return constant_velocity_runs(batch_plant, arms, planned, np.array(start_cycles), on_run)


__all__ = ["constant_velocity_runs", "run_protocol_batch", "warm_up"]
