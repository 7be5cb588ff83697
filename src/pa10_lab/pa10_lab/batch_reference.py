"""Reference implementations of the batch interfaces of issue 11 (docs: coord PLAN4), by looping
over the scalar objects: ``ArmPlant`` per run for ``pa10_sim.batch.BatchPlant`` and the controller
node's ``ControlLoop`` per run for ``pa10_controllers.batch.BatchControlLoop``.

They are the test oracle of the vectorised ones: row i of every output is, by construction,
the scalar object's answer to row i of the inputs (the contract the vectorised classes must meet
to 1e-12), whatever the other rows are. ``pa10_lab.batch`` runs on either (``BatchEngine``).

Shapes: N runs; joint vectors (N, 6) in JOINT_NAMES order (rad, rad/s, N m), specific force (N, 3)
m/s^2 in the platform frame, (roll, pitch) (N, 2) rad, base motions world frame
(``pa10_dynamics.BaseMotion``). ``active`` (N,) bool: rows False are not stepped (finished or
failed runs); their outputs are left as they were (plant) or filled with NaN / the last answer.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from pa10_controllers.loop import Command, ControlLoop, Log, LoopSettings
from pa10_dynamics import BaseMotion, PA10Model
from pa10_sim import ArmCommand, ArmMeasurement, ArmPlant, PlantError
from pa10_sim.plant import PlantStats

from .errors import ExperimentError


@dataclass(frozen=True)
class ReferenceBaseMotionBatch:
    """N base motions (None: a fixed level base), one per run, in row order."""

    motions: tuple[BaseMotion | None, ...]

    @classmethod
    def stack(cls, motions: Sequence[BaseMotion | None]) -> ReferenceBaseMotionBatch:
        return cls(tuple(motions))

    @classmethod
    def gather(cls, motions: Sequence[BaseMotion | None], index: np.ndarray) -> ReferenceBaseMotionBatch:
        """Row i is ``motions[index[i]]``."""
        return cls(tuple(motions[k] for k in np.asarray(index).tolist()))

    @property
    def n(self) -> int:
        return len(self.motions)


@dataclass(frozen=True)
class ReferenceBatchMeasurement:
    """The servo units' reports of N arms: position (N, 6) rad, velocity (N, 6) rad/s, effort =
    applied joint torque (N, 6) N m."""

    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray


class ReferenceBatchPlant:
    """N ``ArmPlant`` stepped one after another (each its own model, PlantConfig, rng and state)."""

    def __init__(self, plants: Sequence[ArmPlant]) -> None:
        self.plants = list(plants)
        self.n = len(self.plants)
        self._position, self._velocity, self._effort = np.zeros((self.n, 6)), np.zeros((self.n, 6)), np.zeros((self.n, 6))
        self.failed: list[str | None] = [None] * self.n   # why a run's step raised; it is not stepped again
        self._failed_mask = np.zeros(self.n, dtype=bool)
        for i, plant in enumerate(self.plants):
            self._store(i, plant.measure())

    def _store(self, i: int, measurement: ArmMeasurement) -> None:
        self._position[i], self._velocity[i], self._effort[i] = (measurement.position, measurement.velocity,
                                                                 measurement.effort)

    def step(self, command: np.ndarray, velocity_mode: np.ndarray, base: ReferenceBaseMotionBatch | None,
             dt: float = 0.002, active: np.ndarray | None = None) -> ReferenceBatchMeasurement:
        """Row i: ``ArmPlant.step`` of plant i under command[i] (velocity rad/s where
        velocity_mode[i], else torque N m) on base.motions[i] (None: fixed level base). A row
        whose step raises PlantError (a non-finite command, a singular inertia) is marked failed
        (``failed[i]``: the message) and is not stepped again; the others go on."""
        command = np.asarray(command, dtype=float)
        if command.shape != (self.n, 6):
            raise PlantError(f"command must have shape ({self.n}, 6), got {command.shape}")
        velocity_mode = np.broadcast_to(np.asarray(velocity_mode, dtype=bool), (self.n,))
        for i, plant in enumerate(self.plants):
            if (active is not None and not active[i]) or self._failed_mask[i]:
                continue
            motion = None if base is None else base.motions[i]
            try:
                arm_command = ArmCommand.velocity(command[i]) if velocity_mode[i] else ArmCommand.torque(command[i])
                self._store(i, plant.step(arm_command, motion, dt))
            except PlantError as error:
                self.failed[i], self._failed_mask[i] = str(error), True
        return self.measure()

    def measure(self) -> ReferenceBatchMeasurement:
        return ReferenceBatchMeasurement(self._position.copy(), self._velocity.copy(), self._effort.copy())

    @property
    def position(self) -> np.ndarray:
        """True motor-side joint positions (N, 6) rad."""
        return np.array([plant.position for plant in self.plants])

    @property
    def velocity(self) -> np.ndarray:
        """True motor-side joint velocities (N, 6) rad/s."""
        return np.array([plant.velocity for plant in self.plants])

    @property
    def failed_mask(self) -> np.ndarray:
        """(N,) bool: rows marked failed (``failed[i]`` says why)."""
        return self._failed_mask.copy()

    def write_back(self) -> None:
        """The ArmPlants hold the state already (nothing to write back)."""

    @property
    def stats(self) -> list[PlantStats]:
        return [plant.stats for plant in self.plants]


@dataclass(frozen=True)
class ReferenceBatchCommand:
    """N commands: torque_nm (N, 6) (0 where velocity), velocity_radps (N, 6) (NaN where torque),
    velocity_mode (N,), q_desired_rad / qd_desired_radps (N, 6) and gravity_base_mps2 (N, 3) of
    the law's result (NaN where it gave none), answered (N,) (False: the safe command, no
    reference), safe_reason per row."""

    torque_nm: np.ndarray
    velocity_radps: np.ndarray
    velocity_mode: np.ndarray
    q_desired_rad: np.ndarray
    qd_desired_radps: np.ndarray
    gravity_base_mps2: np.ndarray
    answered: np.ndarray
    safe_reason: list[str | None]


class ReferenceBatchControlLoop:
    """N controller-node ``ControlLoop`` answered one after another."""

    def __init__(self, settings: Sequence[LoopSettings], model: PA10Model, log: Log | None = None) -> None:
        self.loops = [ControlLoop(s, model, log) for s in settings]
        self.n = len(self.loops)

    def step(self, stamp_ns: int, q: np.ndarray, qd: np.ndarray, tau: np.ndarray, specific_force: np.ndarray,
             roll_pitch: np.ndarray, active: np.ndarray | None = None) -> ReferenceBatchCommand:
        """Row i: ``ControlLoop.step`` of loop i on row i of the inputs (lockstep: the IMU sample
        of the state's stamp first, then the state)."""
        n = self.n
        torque, velocity = np.zeros((n, 6)), np.full((n, 6), np.nan)
        velocity_mode, answered = np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
        q_desired, qd_desired, gravity = np.full((n, 6), np.nan), np.full((n, 6), np.nan), np.full((n, 3), np.nan)
        reasons: list[str | None] = [None] * n
        for i, loop in enumerate(self.loops):
            if active is not None and not active[i]:
                continue
            command: Command | None = loop.step(stamp_ns, q[i], qd[i], tau[i], specific_force[i], roll_pitch[i])
            if command is None:
                raise ExperimentError(f"t = {stamp_ns} ns: the controller did not answer the state")
            if command.velocity_radps is not None:
                velocity[i], velocity_mode[i] = command.velocity_radps, True
            else:
                torque[i] = command.torque_nm
            result = command.result
            if result is not None:
                answered[i] = True
                q_desired[i], qd_desired[i] = result.q_desired_rad, result.qd_desired_radps
                gravity[i] = result.gravity_base_mps2
            reasons[i] = command.safe_reason
        return ReferenceBatchCommand(torque, velocity, velocity_mode, q_desired, qd_desired, gravity, answered,
                                     reasons)


__all__ = ["ReferenceBaseMotionBatch", "ReferenceBatchCommand", "ReferenceBatchControlLoop",
           "ReferenceBatchMeasurement", "ReferenceBatchPlant"]
