"""The batched lab cycle (issue 11): N in-process runs stepped together, one cycle at a time.

``run_batch(configs, model, tapes)`` runs N experiments (any controllers, arm trajectories,
platforms, seeds, plant effects and durations) in lockstep: per cycle k the platform side's base
motion and IMU reading of t_k are gathered per run from the runs' tapes into arrays, ONE
``BatchControlLoop.step`` answers every state t_k and ONE ``BatchPlant.step`` integrates every arm
t_k -> t_k+1, the state, command, reference and gravity estimate of every run going into (steps,
N, 6) arrays. It is steps 4-6 of ``lab.ArmSide.cycle`` for N runs at once, on the same objects per
run (the sim node's plant ``lab.arm_plant``, the controller node's settings ``lab.loop_settings``),
so each run's ``RunData`` equals ``lab.run_in_process(config)`` (bit for bit on the reference
engine; within the batch classes' contract, 1e-12, on the vectorised ones), whatever the batch
and the run's position in it: every run keeps its own noise streams (its plant's rng, its
tape's sensor noise).

Engines (``BatchEngine``): which batch classes step the runs. ``VECTORISED`` (the default,
``DEFAULT_ENGINE``): ``pa10_sim.batch.BatchPlant`` and ``pa10_controllers.batch.BatchControlLoop``,
every run's plant and law in numpy over the runs; ``REFERENCE`` loops over the scalar
``ArmPlant`` / ``ControlLoop`` per run (pa10_lab.batch_reference: the test oracle).

Runs of different durations share a batch: a run that has answered its last state t_N is
masked out (``active``) and handed back at once (``iter_batch`` yields runs as they finish).
A run that fails is handed back as a ``BatchFailure`` with its reason and the others go on:
a non-finite arm state or a run the plant marked failed (its ``failed[i]``: a singular inertia,
a state gone non-finite; the row is masked out from that cycle), or an exception from a batched
step (a plant error, a law error the controller's loop could not turn into its safe command):
the step cannot say which row raised, so the unfinished runs are run again in two halves
(each from its start: the runs do not depend on their batch) until the run that raises is alone.

Memory: the recording holds RECORD_BYTES_PER_CYCLE per run and cycle (about 3.6 MB per 20 s
run) plus each run's plant and loop; ``batch_bytes`` estimates a batch up front and a batch over
``memory_limit_bytes`` is refused with the numbers (ExperimentError).
"""
from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from pa10_controllers.batch import BatchControlLoop
from pa10_controllers.loop import LoopSettings
from pa10_dynamics import BaseMotion, PA10Model
from pa10_graph import NS_PER_S
from pa10_metrics.run import RunData
from pa10_sim import ArmPlant
from pa10_sim.batch import BaseMotionBatch, BatchPlant

from .batch_reference import (
    ReferenceBaseMotionBatch,
    ReferenceBatchControlLoop,
    ReferenceBatchPlant,
)
from .config import PERIOD_NS
from .errors import ExperimentError
from .lab import (
    ExperimentConfig,
    PlatformTape,
    arm_plant,
    loop_settings,
    platform_side,
    recorded_run,
    sim_loop_config,
    tape_key,
    velocity_mode,
)


class _Measurement(Protocol):
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray


class _Plant(Protocol):
    n: int
    failed: list[str | None]

    @property
    def failed_mask(self) -> np.ndarray: ...

    def step(self, command: np.ndarray, velocity_mode: np.ndarray, base: Any, dt: float = ...,
             active: np.ndarray | None = ...) -> Any: ...

    def measure(self) -> Any: ...


class _Command(Protocol):
    torque_nm: np.ndarray
    velocity_radps: np.ndarray
    velocity_mode: np.ndarray
    q_desired_rad: np.ndarray
    qd_desired_radps: np.ndarray
    gravity_base_mps2: np.ndarray
    answered: np.ndarray


class _Control(Protocol):
    n: int

    def step(self, stamp_ns: int, q: np.ndarray, qd: np.ndarray, tau: np.ndarray, specific_force: np.ndarray,
             roll_pitch: np.ndarray, active: np.ndarray | None = ...) -> Any: ...


@dataclass(frozen=True)
class BatchEngine:
    """The batch classes a batch runs on: ``plant(plants)`` (pa10_sim.batch.BatchPlant's
    interface), ``control(settings, model)`` (pa10_controllers.batch.BatchControlLoop's) and
    ``gather(motions, index)`` (BaseMotionBatch.gather: row i the base motion
    ``motions[index[i]]``, None = fixed level base)."""

    name: str
    plant: Callable[[Sequence[ArmPlant]], _Plant]
    control: Callable[[Sequence[LoopSettings], PA10Model], _Control]
    gather: Callable[[Sequence[BaseMotion | None], np.ndarray], Any]


REFERENCE = BatchEngine("reference", ReferenceBatchPlant, ReferenceBatchControlLoop, ReferenceBaseMotionBatch.gather)
VECTORISED = BatchEngine("vectorised", BatchPlant, BatchControlLoop, BaseMotionBatch.gather)
ENGINES = {REFERENCE.name: REFERENCE, VECTORISED.name: VECTORISED}
DEFAULT_ENGINE = VECTORISED


def engine_named(name: str | None) -> BatchEngine:
    """The engine of that name (None: ``DEFAULT_ENGINE``); ExperimentError listing the valid ones."""
    if name is None:
        return DEFAULT_ENGINE
    if name not in ENGINES:
        raise ExperimentError(f"unknown batch engine {name!r}; valid: {', '.join(ENGINES)}")
    return ENGINES[name]

# What the recording holds per run and cycle: position, velocity, effort, reference position and
# velocity, torque and velocity command (6 each), gravity estimate (3) as float64, answered (bool).
RECORD_BYTES_PER_CYCLE = (7 * 6 + 3) * 8 + 1
# A run's plant (its true model), controller loop and law, measured with tracemalloc (~0.3 MB)
# and rounded up; the finished run's own copy of its arrays is counted with the recording.
RUN_OVERHEAD_BYTES = 1 << 20
DEFAULT_MEMORY_LIMIT_BYTES = 3 << 30


@dataclass(frozen=True)
class BatchFailure:
    """A run of a batch that did not finish: ``reason`` (one line), the cycle it failed at (-1:
    before the first)."""

    config: ExperimentConfig
    reason: str
    cycle: int = -1


def run_bytes(config: ExperimentConfig, cycles: int | None = None) -> int:
    """Bytes one run of a batch needs (its share of the recording over ``cycles`` cycles,
    default its own steps + 1, the copy handed back, its plant and loop)."""
    n = config.steps + 1 if cycles is None else cycles
    return 2 * n * RECORD_BYTES_PER_CYCLE + RUN_OVERHEAD_BYTES


def batch_bytes(configs: Sequence[ExperimentConfig]) -> int:
    """Bytes a batch of ``configs`` needs (the recording is sized by the longest run)."""
    if not configs:
        return 0
    cycles = max(c.steps for c in configs) + 1
    return sum(run_bytes(c, cycles) for c in configs)


def check_memory(configs: Sequence[ExperimentConfig], memory_limit_bytes: int) -> None:
    """ExperimentError with the numbers when the batch would need more than the limit."""
    need = batch_bytes(configs)
    if need > memory_limit_bytes:
        cycles = max(c.steps for c in configs) + 1
        raise ExperimentError(
            f"a batch of {len(configs)} runs of up to {cycles} cycles needs about {need / 2**20:.0f} MiB "
            f"({run_bytes(configs[0], cycles) / 2**20:.1f} MiB per run), over the memory limit of "
            f"{memory_limit_bytes / 2**20:.0f} MiB: use smaller batches or a higher limit")


def nonfinite_state(position: np.ndarray, velocity: np.ndarray, effort: np.ndarray, first_cycle: int = 0) -> str | None:
    """Why a recorded state (rows = cycles from ``first_cycle``) is unusable: the first cycle
    with a non-finite position, velocity or applied torque, or None."""
    bad = ~(np.isfinite(position).all(axis=-1) & np.isfinite(velocity).all(axis=-1) & np.isfinite(effort).all(axis=-1))
    if not bad.any():
        return None
    k = first_cycle + int(np.argmax(bad))
    return f"non-finite arm state at t = {k * PERIOD_NS / NS_PER_S:.3f} s (cycle {k})"


def _tapes_of(configs: Sequence[ExperimentConfig], model: PA10Model,
              tapes: Sequence[PlatformTape] | None) -> list[PlatformTape]:
    offset_x = model.params.offset_x
    if tapes is None:
        cache: dict[tuple[str, float, int, float], PlatformTape] = {}
        for config in configs:
            key = tape_key(config, offset_x)
            if key not in cache:
                cache[key] = platform_side(config, offset_x)
        return [cache[tape_key(c, offset_x)] for c in configs]
    if len(tapes) != len(configs):
        raise ExperimentError(f"{len(tapes)} platform tapes for {len(configs)} configurations")
    for config, tape in zip(configs, tapes):
        if tape.key != tape_key(config, offset_x) or tape.steps != config.steps:
            raise ExperimentError(f"platform tape {tape.key} ({tape.steps} steps) does not belong to "
                                  f"{tape_key(config, offset_x)} ({config.steps} steps)")
    return list(tapes)


def iter_batch(configs: Sequence[ExperimentConfig], model: PA10Model | None = None,
               tapes: Sequence[PlatformTape] | None = None, *, engine: BatchEngine | None = None,
               memory_limit_bytes: int = DEFAULT_MEMORY_LIMIT_BYTES) -> Iterator[tuple[int, RunData | BatchFailure]]:
    """Run ``configs`` as one batch; yields (index in configs, RunData or BatchFailure) as each
    run finishes (every index once). ``tapes``: each run's platform tape
    (``platform_side(config, model.params.offset_x)``; shared objects welcome), computed here
    when not given. ExperimentError up front for a batch over ``memory_limit_bytes`` or a tape
    that belongs to another configuration."""
    configs = list(configs)
    if not configs:
        return
    check_memory(configs, memory_limit_bytes)
    model = model or PA10Model()
    yield from _Batch(configs, model, _tapes_of(configs, model, tapes), engine or DEFAULT_ENGINE).run(
        list(range(len(configs))))


def run_batch(configs: Sequence[ExperimentConfig], model: PA10Model | None = None,
              tapes: Sequence[PlatformTape] | None = None, *, engine: BatchEngine | None = None,
              memory_limit_bytes: int = DEFAULT_MEMORY_LIMIT_BYTES) -> list[RunData | BatchFailure]:
    """``iter_batch`` collected in the order of ``configs``."""
    results: dict[int, RunData | BatchFailure] = dict(
        iter_batch(configs, model, tapes, engine=engine, memory_limit_bytes=memory_limit_bytes))
    return [results[i] for i in range(len(configs))]


class _Batch:
    """The configurations, model, tapes and engine of one batch; ``run(indices)`` steps a subset."""

    def __init__(self, configs: list[ExperimentConfig], model: PA10Model, tapes: list[PlatformTape],
                 engine: BatchEngine) -> None:
        self.configs, self.model, self.tapes, self.engine = configs, model, tapes, engine
        self.cycle = -1

    def run(self, indices: list[int]) -> Iterator[tuple[int, RunData | BatchFailure]]:
        """Step the runs ``indices`` together; on an exception of a batched step, the runs not
        finished yet again in two halves (alone: that run failed with the exception)."""
        rows: list[int] = []
        settings: list[LoopSettings] = []
        plants: list[ArmPlant] = []
        period_ns = PERIOD_NS
        for index in indices:   # what the nodes build at start-up; a bad configuration fails alone
            config = self.configs[index]
            try:
                loop = loop_settings(config, self.model)
                plant = arm_plant(config, self.model)
                period_ns = sim_loop_config(config).period_ns
            except Exception as error:
                yield index, BatchFailure(config, f"{type(error).__name__}: {error}")
                continue
            rows.append(index)
            settings.append(loop)
            plants.append(plant)
        if not rows:
            return
        done: set[int] = set()
        try:
            for index, result in self._step(rows, settings, plants, period_ns):
                done.add(index)
                yield index, result
        except Exception as error:
            left = [index for index in rows if index not in done]
            if len(left) == 1:
                yield left[0], BatchFailure(self.configs[left[0]], f"{type(error).__name__}: {error}", self.cycle)
                return
            half = len(left) // 2
            yield from self.run(left[:half])
            yield from self.run(left[half:])

    def _step(self, rows: list[int], settings: list[LoopSettings], plants: list[ArmPlant],
              period_ns: int) -> Iterator[tuple[int, RunData | BatchFailure]]:
        configs = [self.configs[i] for i in rows]
        engine, n = self.engine, len(rows)
        steps = np.array([c.steps for c in configs])
        cycles = int(steps.max()) + 1
        # the distinct tapes of the batch (usually one per platform motion), gathered per cycle by row
        distinct: dict[int, int] = {}
        tape_of_row = np.array([distinct.setdefault(id(self.tapes[i]), len(distinct)) for i in rows])
        tapes = list({id(self.tapes[i]): self.tapes[i] for i in rows}.values())
        force, roll_pitch = np.zeros((len(tapes), cycles, 3)), np.zeros((len(tapes), cycles, 2))
        for t, tape in enumerate(tapes):
            force[t, :tape.steps + 1], roll_pitch[t, :tape.steps + 1] = tape.specific_force_platform, tape.roll_pitch_rad
        bases = [tape.base for tape in tapes]
        last = [tape.steps for tape in tapes]
        one_tape = len(tapes) == 1
        # the recording, time-major: each cycle writes one contiguous (N, 6) block
        position, velocity, effort = (np.empty((cycles, n, 6)) for _ in range(3))
        q_ref, qd_ref, torque, velocity_command = (np.empty((cycles, n, 6)) for _ in range(4))
        gravity, answered = np.empty((cycles, n, 3)), np.empty((cycles, n), dtype=bool)
        velocity_rows = [velocity_mode(c) for c in configs]
        plant = engine.plant(plants)
        control = engine.control(settings, self.model)
        dt = period_ns / NS_PER_S
        active = np.ones(n, dtype=bool)
        state = plant.measure()
        for k in range(cycles):
            self.cycle = k   # where a batched step that raises stopped (its failure's cycle)
            position[k], velocity[k], effort[k] = state.position, state.velocity, state.effort
            finite = (np.isfinite(state.position).all(axis=1) & np.isfinite(state.velocity).all(axis=1)
                      & np.isfinite(state.effort).all(axis=1))
            if not finite[active].all():
                for r in np.flatnonzero(active & ~finite).tolist():
                    active[r] = False
                    reason = nonfinite_state(position[k:k + 1, r], velocity[k:k + 1, r], effort[k:k + 1, r], k)
                    yield rows[r], BatchFailure(configs[r], str(reason), k)
                if not active.any():
                    return
            if one_tape:
                sf, rp = np.broadcast_to(force[0, k], (n, 3)), np.broadcast_to(roll_pitch[0, k], (n, 2))
            else:
                sf, rp = force[tape_of_row, k], roll_pitch[tape_of_row, k]
            command = control.step(k * period_ns, state.position, state.velocity, state.effort, sf, rp, active)
            base = engine.gather([bases[t][min(k, last[t])] for t in range(len(tapes))], tape_of_row)
            torque[k], velocity_command[k] = command.torque_nm, command.velocity_radps
            q_ref[k], qd_ref[k], gravity[k] = command.q_desired_rad, command.qd_desired_radps, command.gravity_base_mps2
            answered[k] = command.answered
            mode = command.velocity_mode
            applied = np.where(mode[:, None], command.velocity_radps, command.torque_nm)
            state = plant.step(applied, mode, base, dt, active)
            lost = plant.failed_mask & active
            if lost.any():   # the plant could not step these runs (a singular inertia, a non-finite state)
                for r in np.flatnonzero(lost).tolist():
                    active[r] = False
                    yield rows[r], BatchFailure(configs[r], f"plant at t = {k * dt:.3f} s: {plant.failed[r]}", k)
                if not active.any():
                    return
            ending = np.flatnonzero(active & (steps == k)).tolist()
            for r in ending:
                active[r] = False
                config = configs[r]
                tape = self.tapes[rows[r]]
                m = config.steps + 1
                yield rows[r], recorded_run(
                    config, position[:m, r].copy(), velocity[:m, r].copy(), effort[:m, r].copy(),
                    q_ref[:m, r].copy(), qd_ref[:m, r].copy(), torque[:m, r].copy(), gravity[:m, r].copy(),
                    answered[:m, r].copy(), velocity_command[:m, r].copy() if velocity_rows[r] else None,
                    tape.specific_force_platform)


__all__ = [
    "DEFAULT_ENGINE",
    "ENGINES",
    "REFERENCE",
    "VECTORISED",
    "BatchEngine",
    "BatchFailure",
    "batch_bytes",
    "check_memory",
    "engine_named",
    "iter_batch",
    "nonfinite_state",
    "run_batch",
    "run_bytes",
]
