"""N simulated PA10 arms stepped together: ``BatchPlant``, with states as (N, 6) arrays.

``BatchPlant(plants)`` takes N ``ArmPlant`` objects (each run's nominal model, ``PlantConfig``,
true model, rng and current state) and steps them at once. It integrates exactly what
``ArmPlant.step`` integrates (plant.py's module doc has the scheme), with the same compiled
functions for the terms and the sub-steps, and numpy over the runs for the rest:

- per step, per run: the torque noise drawn from the run's own rng, then saturation (torque
  mode) or the rated-velocity clip (velocity mode); the base at the step midpoint
  (``BaseMotionBatch.extrapolate(dt / 2)``); the slow rigid-body terms once, at the
  step-midpoint configuration q + dt/2 q' with the step-start velocity q': bias = PF + PV q' +
  C q' + g_p (eq. 7.32) and inertia Q(q) + Q_M (rigid) or Q(q) (compliant: Q_M sits on the
  motor), by ``pa10_dynamics.batch`` (``rigid_body="compiled"``, the default: the compiled
  per-row RNEA + CRBA that ``ArmPlant`` calls with one row; ``"pinocchio"``: one
  ``rneaInParallel`` per group of equal arms and one crba per run; ``"numpy"``: a vectorised RNEA +
  CRBA; the three equal to rounding); a run whose model has ablated terms takes its own
  ``PA10Model.rigid_body_terms``;
- the sub-steps of the step (Appendix C.1's 2^n with retries, the servo's PI loop, implicit
  friction, C.2's stiction, limits, the rigid or the compliant two-mass sub-step):
  ``substeps.integrate``, the compiled integrator ``ArmPlant.step`` calls with N = 1, here one
  call for every row (each row its own loop, so a retry re-integrates that run only);
- the servo's report (encoder quantisation, velocity noise drawn after the torque noise).

Contract (tests/pa10_sim/test_batch_plant.py): row i equals ``ArmPlant`` i stepped alone on the
same inputs, whatever the other rows: bit for bit with the default backend and stacked bases
(the terms and the sub-steps are the same compiled functions), to 1e-12 of each quantity's
scale with the pinocchio or numpy backend or bases built from arrays (their extrapolation and rigid-body
terms agree to rounding). Every run draws its noise from its own generator in
ArmPlant's order (blocks of draws, see ``_NoiseBlocks``) and every sum over joints or
components is written out, so a run's numbers are bit for bit the same alone or at any position
of any batch. A run whose command, base or state is not finite, or whose step raises (a
singular inertia), is marked failed (``failed[i]``: the reason) and is not stepped again; the
others go on. ``ArmPlant`` stays the node's path (N = 1): it shares the terms and sub-steps and saves the
batch's gathers, so it is cheaper than a batch of one (bench/results/batch_plant.md).

Units as plant.py: joint side rad, rad/s, N m; time s.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from pa10_dynamics import BaseMotion
from pa10_dynamics.batch import BatchRigidBody, CompiledBatchRigidBody, PinocchioBatchRigidBody
from pa10_sim.plant import ArmMeasurement, ArmPlant, PlantError, PlantStats
from pa10_sim.substeps import STATUS_SINGULAR, SubstepConstants, SubstepCounters, integrate

_DIAG = np.arange(6)
# the rigid-body backends by name (bench/bench_batch_plant.py); "compiled" is ArmPlant's own
RIGID_BODY: dict[str, type[CompiledBatchRigidBody] | type[PinocchioBatchRigidBody] | type[BatchRigidBody]] = {
    "compiled": CompiledBatchRigidBody, "pinocchio": PinocchioBatchRigidBody, "numpy": BatchRigidBody}
_NOISE_BLOCK = 64  # steps of draws (12 numbers each) taken from a run's generator at a time


# -- base motions ----------------------------------------------------------------------------
class BaseMotionBatch:
    """N motions of the arm base frame 0 (a ``pa10_dynamics.BaseMotion`` per row), as arrays.

    World frame, SI units: rotation (N, 3, 3) of frame 0 in the world, position (N, 3) m,
    linear_velocity (N, 3) m/s, angular_velocity (N, 3) rad/s, linear_acceleration (N, 3) m/s^2
    (classical), angular_acceleration (N, 3) rad/s^2; ``moving`` (N,) bool: False rows are the
    level fixed base (identity, zeros). The free-flyer form (``ff_velocity`` (N, 6) body twist in
    frame 0, ``ff_acceleration`` (N, 6) spatial acceleration in frame 0, a_lin = R^T p'' -
    w_local x v_local; ``ff_configuration`` (N, 7) position and quaternion xyzw) is derived on
    first use, as ``BaseMotion`` derives it.

    ``stack(motions)`` keeps the ``BaseMotion`` objects (each distinct object once: a platform
    motion shared by many runs is one), and its ``extrapolate`` and free-flyer form are those of
    the objects themselves (bit for bit what ``ArmPlant`` computes); a batch built from arrays is
    extrapolated in numpy (equal to rounding). Rows are not checked for finiteness: a non-finite
    row fails its run in ``BatchPlant.step``, not the batch.
    """

    def __init__(self, rotation: np.ndarray, position: np.ndarray, linear_velocity: np.ndarray,
                 angular_velocity: np.ndarray, linear_acceleration: np.ndarray,
                 angular_acceleration: np.ndarray, moving: np.ndarray | None = None):
        rotation = np.array(rotation, dtype=float)
        n = rotation.shape[0] if rotation.ndim == 3 else -1
        if rotation.shape != (n, 3, 3) or n < 1:
            raise PlantError(f"BaseMotionBatch: rotation must be (N, 3, 3), got {rotation.shape}")
        vectors = [rotation]
        for name, value in (("position", position), ("linear_velocity", linear_velocity),
                            ("angular_velocity", angular_velocity),
                            ("linear_acceleration", linear_acceleration),
                            ("angular_acceleration", angular_acceleration)):
            array = np.array(value, dtype=float)
            if array.shape != (n, 3):
                raise PlantError(f"BaseMotionBatch: {name} must be ({n}, 3), got {array.shape}")
            vectors.append(array)
        self._arrays: list[np.ndarray] | None = vectors
        self.moving = np.ones(n, dtype=bool) if moving is None else np.array(moving, dtype=bool)
        if self.moving.shape != (n,):
            raise PlantError(f"BaseMotionBatch: moving must be ({n},), got {self.moving.shape}")
        self.n = n
        self._ff: tuple[np.ndarray, np.ndarray] | None = None
        self._ff_configuration: np.ndarray | None = None
        self._objects: list[BaseMotion] | None = None  # stack()'s distinct motions ...
        self._index: np.ndarray | None = None  # ... and each row's one (-1: the fixed base)

    @classmethod
    def stack(cls, motions: Sequence[BaseMotion | None]) -> BaseMotionBatch:
        """The batch of these motions, one per run; None (or a ``BaseMotion.is_fixed`` one) is
        the fixed level base."""
        if len(motions) == 0:
            raise PlantError("BaseMotionBatch.stack needs at least one motion")
        return cls.gather(motions, np.arange(len(motions)))  # gather keeps each distinct motion once

    @classmethod
    def gather(cls, motions: Sequence[BaseMotion | None], index: np.ndarray) -> BaseMotionBatch:
        """The batch whose row i is ``motions[index[i]]``: ``stack([motions[k] for k in index])``
        without a Python pass over the rows (the lab's cycle: a few platform motions, hundreds of
        runs). None (or a ``BaseMotion.is_fixed`` one) is the fixed level base."""
        index = np.asarray(index)
        if index.ndim != 1 or index.size == 0 or index.dtype.kind not in "iu":
            raise PlantError(f"BaseMotionBatch.gather: index must be a non-empty 1-D integer array, got {index!r}")
        if int(index.min()) < 0 or int(index.max()) >= len(motions):
            raise PlantError(f"BaseMotionBatch.gather: index out of range 0..{len(motions) - 1}")
        objects: list[BaseMotion] = []
        seen: dict[int, int] = {}
        remap = np.full(len(motions), -1)
        for k, motion in enumerate(motions):
            if motion is None:
                continue
            if not isinstance(motion, BaseMotion):
                raise PlantError(f"BaseMotionBatch: motion {k} must be a BaseMotion or None, "
                                 f"got {type(motion).__name__}")
            if motion.is_fixed:
                continue  # ArmPlant's fixed-base path: the same motion
            j = seen.get(id(motion))
            if j is None:
                j = seen[id(motion)] = len(objects)
                objects.append(motion)
            remap[k] = j
        return cls._of_objects(objects, remap[index])

    @classmethod
    def _of_objects(cls, objects: list[BaseMotion], index: np.ndarray) -> BaseMotionBatch:
        """The batch of rows ``index`` (-1: the fixed base) into ``objects``; its arrays are
        gathered (or, for one motion shared by every row, broadcast: read-only views)."""
        batch = cls.__new__(cls)
        batch.moving, batch.n = index >= 0, index.size
        batch._arrays = None  # gathered from the objects when first read (_gathered)
        batch._ff, batch._ff_configuration = None, None
        batch._objects, batch._index = objects, index
        return batch

    def _gathered(self) -> list[np.ndarray]:
        """[rotation, position, v, w, a, dw], each (N, ...): from the objects for a stacked batch
        (one motion shared by every row: read-only broadcast views)."""
        if self._arrays is None:
            objects, index, moving, n = self._objects or [], self._index, self.moving, self.n
            assert index is not None
            if objects and len(objects) == 1 and moving.all():
                o = objects[0]
                self._arrays = [np.broadcast_to(x, (n, *x.shape)) for x in (
                    o.rotation_base_in_world, o.position_base_in_world, o.linear_velocity_base_in_world,
                    o.angular_velocity_base_in_world, o.linear_acceleration_base_in_world,
                    o.angular_acceleration_base_in_world)]
            else:
                rotation = np.broadcast_to(np.eye(3), (n, 3, 3)).copy()
                vectors = np.zeros((5, n, 3))
                if objects:
                    table_r = np.array([o.rotation_base_in_world for o in objects])
                    table_v = np.array([(o.position_base_in_world, o.linear_velocity_base_in_world,
                                         o.angular_velocity_base_in_world, o.linear_acceleration_base_in_world,
                                         o.angular_acceleration_base_in_world) for o in objects])  # (U, 5, 3)
                    rotation[moving] = table_r[index[moving]]
                    vectors[:, moving] = np.swapaxes(table_v[index[moving]], 0, 1)
                self._arrays = [rotation, *vectors]
        return self._arrays

    @property
    def rotation(self) -> np.ndarray:
        """(N, 3, 3) rotation of frame 0 in the world."""
        return self._gathered()[0]

    @property
    def position(self) -> np.ndarray:
        """(N, 3) m, world frame."""
        return self._gathered()[1]

    @property
    def linear_velocity(self) -> np.ndarray:
        """(N, 3) m/s, world frame."""
        return self._gathered()[2]

    @property
    def angular_velocity(self) -> np.ndarray:
        """(N, 3) rad/s, world frame."""
        return self._gathered()[3]

    @property
    def linear_acceleration(self) -> np.ndarray:
        """(N, 3) m/s^2 (classical), world frame."""
        return self._gathered()[4]

    @property
    def angular_acceleration(self) -> np.ndarray:
        """(N, 3) rad/s^2, world frame."""
        return self._gathered()[5]

    def finite_rows(self) -> np.ndarray:
        """(N,) bool: rows whose every number is finite (a stacked batch's are: BaseMotion checks)."""
        if self._objects is not None:
            return np.ones(self.n, dtype=bool)
        return np.isfinite(np.concatenate([a.reshape(self.n, -1) for a in self._gathered()], axis=1)).all(axis=1)

    @classmethod
    def fixed(cls, n: int) -> BaseMotionBatch:
        """N level fixed bases."""
        zero = np.zeros((n, 3))
        return cls(np.broadcast_to(np.eye(3), (n, 3, 3)), zero, zero, zero, zero, zero,
                   moving=np.zeros(n, dtype=bool))

    def motion(self, i: int) -> BaseMotion | None:
        """Row i as a ``BaseMotion`` (None: the fixed base)."""
        if not self.moving[i]:
            return None
        if self._objects is not None and self._index is not None:
            return self._objects[int(self._index[i])]
        return BaseMotion(self.rotation[i], self.position[i], self.linear_velocity[i], self.angular_velocity[i],
                          self.linear_acceleration[i], self.angular_acceleration[i])

    def rows(self, index: np.ndarray) -> BaseMotionBatch:
        """The sub-batch of the rows ``index`` (an index array)."""
        if self._objects is not None and self._index is not None:
            picked = self._index[index]
            used = np.unique(picked[picked >= 0])
            remap = np.full(len(self._objects), -1)
            remap[used] = np.arange(used.size)
            return BaseMotionBatch._of_objects([self._objects[k] for k in used.tolist()],
                                               np.where(picked >= 0, remap[picked], -1))
        return BaseMotionBatch(self.rotation[index], self.position[index], self.linear_velocity[index],
                               self.angular_velocity[index], self.linear_acceleration[index],
                               self.angular_acceleration[index], self.moving[index])

    def _free_flyer(self) -> tuple[np.ndarray, np.ndarray]:
        if self._ff is None:
            if self._objects is not None and self._index is not None:
                velocity, acceleration = np.zeros((self.n, 6)), np.zeros((self.n, 6))
                moving = self.moving
                if self._objects and len(self._objects) == 1 and moving.all():
                    o = self._objects[0]
                    velocity = np.broadcast_to(o.ff_velocity, (self.n, 6))
                    acceleration = np.broadcast_to(o.ff_acceleration, (self.n, 6))
                elif self._objects:
                    index = self._index[moving]
                    velocity[moving] = np.array([o.ff_velocity for o in self._objects])[index]
                    acceleration[moving] = np.array([o.ff_acceleration for o in self._objects])[index]
                self._ff = (velocity, acceleration)
            else:
                r = self.rotation
                v_local = _matvec_t(r, self.linear_velocity)
                w_local = _matvec_t(r, self.angular_velocity)
                acc_lin = _matvec_t(r, self.linear_acceleration) - _cross(w_local, v_local)
                self._ff = (np.concatenate((v_local, w_local), axis=1),
                            np.concatenate((acc_lin, _matvec_t(r, self.angular_acceleration)), axis=1))
        return self._ff

    @property
    def ff_velocity(self) -> np.ndarray:
        """(N, 6) free-flyer twist: linear m/s and angular rad/s velocity in frame 0."""
        return self._free_flyer()[0]

    @property
    def ff_acceleration(self) -> np.ndarray:
        """(N, 6) free-flyer spatial acceleration in frame 0 (m/s^2, rad/s^2)."""
        return self._free_flyer()[1]

    @property
    def ff_configuration(self) -> np.ndarray:
        """(N, 7) free-flyer configuration: position m and quaternion (x, y, z, w)."""
        if self._ff_configuration is None:
            import pinocchio as pin  # only here: the quaternion of each row (the plant never needs it)

            quaternions = [pin.Quaternion(r).coeffs() for r in self.rotation]
            self._ff_configuration = np.concatenate((self.position, np.array(quaternions)), axis=1)
        return self._ff_configuration

    def extrapolate(self, dt: float) -> BaseMotionBatch:
        """Every motion ``dt`` seconds later at constant linear and angular acceleration, as
        ``BaseMotion.extrapolate``: R' = exp(w dt + dw dt^2 / 2) R, p' = p + v dt + a dt^2 / 2,
        v' = v + a dt, w' = w + dw dt (in numpy: Rodrigues' formula for the exponential)."""
        if not (isinstance(dt, (int, float)) and math.isfinite(dt)):
            raise PlantError(f"dt must be a finite number of seconds, got {dt!r}")
        if self._objects is not None and self._index is not None:
            return BaseMotionBatch._of_objects([o.extrapolate(dt) for o in self._objects], self._index)
        w, dw = self.angular_velocity, self.angular_acceleration
        v, a = self.linear_velocity, self.linear_acceleration
        turn = w * dt + 0.5 * dw * dt * dt
        rotation = _matmul3(_exp3(turn), self.rotation)
        later = BaseMotionBatch(rotation, self.position + v * dt + 0.5 * a * dt * dt, v + a * dt, w + dw * dt,
                                a, dw, self.moving)
        fixed = ~self.moving
        if fixed.any():  # the fixed base stays the fixed base
            later.rotation[fixed] = np.eye(3)
        return later


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack((a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0), axis=-1)


def _matvec_t(r: np.ndarray, v: np.ndarray) -> np.ndarray:
    """r^T v for (N, 3, 3) and (N, 3), the sums written out."""
    p = r * v[..., :, None]
    return p[..., 0, :] + p[..., 1, :] + p[..., 2, :]


def _matmul3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return (a[..., :, 0, None] * b[..., None, 0, :] + a[..., :, 1, None] * b[..., None, 1, :]
            + a[..., :, 2, None] * b[..., None, 2, :])


def _exp3(turn: np.ndarray) -> np.ndarray:
    """exp of the skew matrix of each row of turn (N, 3): I + sin t / t K + (1 - cos t) / t^2 K^2."""
    theta2 = turn[:, 0] * turn[:, 0] + turn[:, 1] * turn[:, 1] + turn[:, 2] * turn[:, 2]
    theta = np.sqrt(theta2)
    small = theta2 < 1e-12
    safe = np.where(small, 1.0, theta)
    a = np.where(small, 1.0 - theta2 / 6.0, np.sin(safe) / safe)
    b = np.where(small, 0.5 - theta2 / 24.0, (1.0 - np.cos(safe)) / (safe * safe))
    x, y, z = turn[:, 0], turn[:, 1], turn[:, 2]
    out = np.empty((turn.shape[0], 3, 3))
    out[:, 0, 0] = 1.0 - b * (y * y + z * z)
    out[:, 1, 1] = 1.0 - b * (x * x + z * z)
    out[:, 2, 2] = 1.0 - b * (x * x + y * y)
    out[:, 0, 1], out[:, 1, 0] = b * x * y - a * z, b * x * y + a * z
    out[:, 0, 2], out[:, 2, 0] = b * x * z + a * y, b * x * z - a * y
    out[:, 1, 2], out[:, 2, 1] = b * y * z - a * x, b * y * z + a * x
    return out


# -- measurements and noise ------------------------------------------------------------------
@dataclass(frozen=True)
class BatchMeasurement:
    """What every servo unit reports (``ArmMeasurement`` per row): position (N, 6) rad (encoder,
    quantised), velocity (N, 6) rad/s (with noise), effort (N, 6) N m (applied torque)."""

    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray

    def row(self, i: int) -> ArmMeasurement:
        return ArmMeasurement(self.position[i].copy(), self.velocity[i].copy(), self.effort[i].copy())


class _NoiseBlocks:
    """Each run's standard normal draws, 12 per step (6 torque noise, then 6 velocity noise: the
    order of ``ArmPlant.step``), taken from the run's generator ``_NOISE_BLOCK`` steps at a time.
    numpy's Generator draws normals one after the other from its bit stream, so a block of 12 k
    numbers is the same as k steps of two draws of 6 (tests/pa10_sim/test_batch_plant.py).
    ``sync`` puts every generator where ArmPlant's would be: the state before the block, then
    the numbers used so far drawn again."""

    def __init__(self, rngs: Sequence[np.random.Generator]):
        self.rngs = list(rngs)
        n = len(self.rngs)
        self.block = np.zeros((n, _NOISE_BLOCK, 12))
        self.used = np.full(n, _NOISE_BLOCK)  # steps of the current block taken
        self.before: list[dict[str, Any] | None] = [None] * n

    def take(self, rows: np.ndarray) -> np.ndarray:
        """(M, 12) draws of one step for the runs ``rows``."""
        every = rows.size == len(self.rngs)
        index = slice(None) if every else rows
        used = self.used[index]
        empty = used >= _NOISE_BLOCK
        if empty.any():
            for i in rows[empty].tolist():
                rng = self.rngs[i]
                self.before[i] = rng.bit_generator.state
                self.block[i] = rng.standard_normal(_NOISE_BLOCK * 12).reshape(_NOISE_BLOCK, 12)
                self.used[i] = 0
            used = self.used[index]
        first = int(used[0])
        if every and (used == first).all():  # runs stepped in lockstep: one column of the blocks
            draws = self.block[:, first].copy()
        else:
            draws = self.block[rows, used]
        self.used[index] = used + 1
        return draws

    def sync(self) -> None:
        for i, state in enumerate(self.before):
            if state is None:
                continue
            rng = self.rngs[i]
            rng.bit_generator.state = state
            rng.standard_normal(int(self.used[i]) * 12)
            self.before[i] = None
            self.used[i] = _NOISE_BLOCK


def _ix(rows: np.ndarray, n: int) -> np.ndarray | slice:
    """The index of the (sorted, distinct) rows of an n-row array: a slice (views, no gather) when
    they are all of them, the common case of a batch where every run is stepped."""
    return slice(None) if rows.size == n else rows


# -- the batch -------------------------------------------------------------------------------
class BatchPlant:
    """N ``ArmPlant`` runs stepped together; row i is run i.

    ``step(command, velocity_mode, base, dt, active)`` per 2 ms, ``measure()`` reads the servo
    reports, ``write_back()`` puts every run's state, counters and generator back into its
    ``ArmPlant`` (which then goes on exactly as if it had been stepped alone). The plants are
    read at construction: their models, configurations, rngs (one generator per run, not shared)
    and current states (after ``reset`` or any number of steps).
    """

    def __init__(self, plants: Sequence[ArmPlant], rigid_body: str = "compiled"):
        if rigid_body not in RIGID_BODY:
            raise PlantError(f"rigid_body must be one of {list(RIGID_BODY)}, got {rigid_body!r}")
        plants = list(plants)
        if not plants:
            raise PlantError("BatchPlant needs at least one ArmPlant")
        for i, plant in enumerate(plants):
            if not isinstance(plant, ArmPlant):
                raise PlantError(f"BatchPlant: run {i} must be an ArmPlant, got {type(plant).__name__}")
        if len({id(p._rng) for p in plants}) != len(plants):
            raise PlantError("BatchPlant: every run needs its own numpy Generator (two runs share one)")
        if len({id(p) for p in plants}) != len(plants):
            raise PlantError("BatchPlant: the same ArmPlant appears twice")
        self.plants = tuple(plants)
        self.n = n = len(plants)
        configs = [p.config for p in plants]
        self.compliant = np.array([c.compliance for c in configs])
        self.friction_on = np.array([p._friction_on for p in plants])
        # per-run constants, (N, 6) unless named
        self._rated_torque = np.array([p._rated_torque for p in plants])
        self._rated_velocity = np.array([p._rated_velocity for p in plants])
        self._torque_noise = np.array([p._torque_noise for p in plants])
        self._velocity_noise = np.array([p._velocity_noise for p in plants])
        self._resolution = np.array([c.encoder_resolution for c in configs])
        self._motor_inertia = np.array([p._motor_inertia for p in plants])
        self._constants = SubstepConstants.stack([p.substep_constants for p in plants]).as_tuple()
        # rigid-body terms: the vectorised RNEA/CRBA for full models, the run's own call otherwise
        self._full = np.array([p.true_model.terms.is_full for p in plants])
        self._full_rows = np.flatnonzero(self._full)
        self._rigid_body = (RIGID_BODY[rigid_body]([plants[i].true_model for i in self._full_rows.tolist()])
                            if self._full_rows.size else None)
        self._full_index = np.full(n, -1)
        self._full_index[self._full_rows] = np.arange(self._full_rows.size)
        self._noise = _NoiseBlocks([p._rng for p in plants])
        # the state, from each plant
        # (motor_q, motor_qd, link_q, link_qd, integral, applied, stuck): each plant's (1, 6) rows
        self._state = tuple(np.concatenate(rows) for rows in zip(*(p._state for p in plants)))
        self.motor_q, self.motor_qd, self.link_q, self.link_qd, self.integral, self.applied, self.stuck = self._state
        self.substeps = np.concatenate([p._substeps for p in plants])
        self.time = np.array([p.time for p in plants])
        self._position = np.array([p._measurement.position for p in plants])
        self._velocity = np.array([p._measurement.velocity for p in plants])
        self._effort = np.array([p._measurement.effort for p in plants])
        # PlantStats per run, as arrays
        stats = [p.stats for p in plants]
        self.steps = np.array([s.steps for s in stats])
        self.torque_saturations = np.array([s.torque_saturations for s in stats])
        self._counters = SubstepCounters(np.array([[getattr(s, name) for s in stats] for name in (
            "stuck_substeps", "velocity_clamps", "substep_limit_hits", "last_substeps")], dtype=np.int64))
        # (the counters' rows, by their PlantStats names)
        self.stuck_substeps, self.velocity_clamps = self._counters.stuck_substeps, self._counters.velocity_clamps
        self.substep_limit_hits, self.last_substeps = self._counters.substep_limit_hits, self._counters.last_substeps
        self.failed: list[str | None] = [None] * n
        self._failed_mask = np.zeros(n, dtype=bool)

    # -- reading ---------------------------------------------------------------------------
    def measure(self) -> BatchMeasurement:
        """Every run's servo report of its current state (copies; failed runs: their last one)."""
        return BatchMeasurement(self._position.copy(), self._velocity.copy(), self._effort.copy())

    @property
    def position(self) -> np.ndarray:
        """True motor-side joint positions (N, 6) rad."""
        return self.motor_q.copy()

    @property
    def velocity(self) -> np.ndarray:
        """True motor-side joint velocities (N, 6) rad/s."""
        return self.motor_qd.copy()

    @property
    def failed_mask(self) -> np.ndarray:
        """(N,) bool: runs marked failed (``failed[i]`` says why)."""
        return self._failed_mask.copy()

    def stats(self, i: int) -> PlantStats:
        """Run i's ``PlantStats``."""
        return PlantStats(int(self.steps[i]), int(self.last_substeps[i]), int(self.substep_limit_hits[i]),
                          int(self.stuck_substeps[i]), int(self.torque_saturations[i]),
                          int(self.velocity_clamps[i]))

    def write_back(self) -> None:
        """Every run's state, measurement, counters and generator into its ``ArmPlant``."""
        self._noise.sync()
        for i, p in enumerate(self.plants):
            for mine, theirs in zip(self._state, p._state):
                theirs[0] = mine[i]
            p._substeps[0] = self.substeps[i]
            p.time = float(self.time[i])
            p._measurement = ArmMeasurement(self._position[i].copy(), self._velocity[i].copy(),
                                            self._effort[i].copy())
            p.stats = self.stats(i)

    def _fail(self, rows: np.ndarray, reason: str) -> None:
        for i in np.asarray(rows).tolist():
            if self.failed[i] is None:
                self.failed[i] = reason
        self._failed_mask[rows] = True

    # -- stepping --------------------------------------------------------------------------
    def step(self, command: np.ndarray, velocity_mode: np.ndarray | bool = False,
             base: BaseMotionBatch | None = None, dt: float = 0.002,
             active: np.ndarray | None = None) -> BatchMeasurement:
        """Integrate every active run t -> t + dt [s], as ``ArmPlant.step`` does.

        command (N, 6): joint torques N m (held over the step) or, in the rows where
        velocity_mode (N,) bool is True, joint velocities rad/s for the servo's PI loop; base:
        the base motions at t (None: every run on the fixed level base); active (N,) bool: the
        runs to step (default all; failed runs are never stepped). Returns ``measure()``.
        """
        n = self.n
        command = np.asarray(command, dtype=float)
        if command.shape != (n, 6):
            raise PlantError(f"command must be ({n}, 6), got {command.shape}")
        mode = np.asarray(velocity_mode, dtype=bool)
        if mode.shape not in ((), (n,)):
            raise PlantError(f"velocity_mode must be a bool or ({n},) bools, got shape {mode.shape}")
        mode = np.broadcast_to(mode, (n,))
        if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0.0):
            raise PlantError(f"dt must be a finite number > 0, got {dt!r}")
        if base is not None and (not isinstance(base, BaseMotionBatch) or base.n != n):
            raise PlantError(f"base must be a BaseMotionBatch of {n} rows or None")
        run = ~self._failed_mask
        if active is not None:
            active = np.asarray(active, dtype=bool)
            if active.shape != (n,):
                raise PlantError(f"active must be ({n},) bool, got {active.shape}")
            run &= active
        with np.errstate(all="ignore"):
            bad = ~np.isfinite(command).all(axis=1) & run
            if bad.any():
                for i in np.flatnonzero(bad).tolist():
                    kind = "velocity" if mode[i] else "torque"
                    self._fail(np.array([i]), f"{kind} command must be finite, got {command[i].tolist()}")
                run &= ~bad
            rows = np.flatnonzero(run)
            if rows.size:
                self._step_rows(rows, command[rows], mode[rows], base, float(dt))
        return self.measure()

    def _step_rows(self, rows: np.ndarray, value: np.ndarray, mode: np.ndarray,
                   base: BaseMotionBatch | None, dt: float) -> None:
        ix = _ix(rows, self.n)
        draws = self._noise.take(rows)  # noise drawn once per step, before any retry
        noise = self._torque_noise[ix] * draws[:, :6]
        rated_t, rated_v = self._rated_torque[ix], self._rated_velocity[ix]
        if mode.any():
            target = np.where(mode[:, None], np.minimum(np.maximum(value, -rated_v), rated_v),
                              np.minimum(np.maximum(value, -rated_t), rated_t))
        else:
            target = np.minimum(np.maximum(value, -rated_t), rated_t)
        self.torque_saturations[ix] += ~mode & (target != value).any(axis=1)
        # base forcing of the whole step at its midpoint; rigid-body terms once per step
        if base is not None:
            if base.moving[ix].any():
                sub = base if isinstance(ix, slice) else base.rows(rows)
                finite = sub.finite_rows()
                if not finite.all():
                    self._fail(rows[~finite], "base motion must be finite")
                    keep = finite
                    rows, value, mode, draws, noise, target = (rows[keep], value[keep], mode[keep], draws[keep],
                                                               noise[keep], target[keep])
                    ix = rows
                    sub = sub.rows(np.flatnonzero(keep))
                    if not rows.size:
                        return
                base = sub.extrapolate(0.5 * dt)
            else:
                base = None
        compliant = self.compliant[ix]
        q, v = self.link_q[ix], self.link_qd[ix]  # (a rigid run's link state is its motor's)
        bias, inertia, ok = self._rigid_body_terms(rows, q + (0.5 * dt) * v, v, base)
        if not ok.all():
            keep = ok
            rows, value, mode, draws, noise, target = (rows[keep], value[keep], mode[keep], draws[keep],
                                                       noise[keep], target[keep])
            bias, inertia, compliant = bias[keep], inertia[keep], compliant[keep]
            ix = rows
            if not rows.size:
                return
        if compliant.any():  # the link side: Q + Q_M - Q_M
            inertia[:, _DIAG, _DIAG] -= np.where(compliant[:, None], self._motor_inertia[ix], 0.0)
        status = integrate(rows, mode, target, noise, bias, inertia, dt, self._state, self.substeps,
                           self._constants, self._counters)
        singular = status == STATUS_SINGULAR
        if singular.any():
            self._fail(rows[singular], "singular inertia at the step's configuration")
            rows, draws = rows[~singular], draws[~singular]
            ix = rows
        self.steps[ix] += 1
        self.time[ix] += dt
        # the servo unit's report
        position = self.motor_q[ix]
        resolution = self._resolution[ix]
        quantised = resolution > 0.0
        if quantised.any():
            r = np.where(quantised, resolution, 1.0)[:, None]
            position = np.where(quantised[:, None], np.rint(position / r) * r, position)
        self._position[ix] = position
        self._velocity[ix] = self._velocity_noise[ix] * draws[:, 6:] + self.motor_qd[ix]
        self._effort[ix] = self.applied[ix]
        finite = np.isfinite(np.concatenate((self.motor_q[ix], self.motor_qd[ix], self.link_q[ix], self.link_qd[ix],
                                             self._velocity[ix], self._effort[ix]), axis=1)).all(axis=1)
        if not finite.all():
            self._fail(rows[~finite], "state not finite after the step")

    def _rigid_body_terms(self, rows: np.ndarray, midpoint: np.ndarray, v: np.ndarray,
                          base: BaseMotionBatch | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(bias (M, 6), inertia (M, 6, 6), ok (M,)) of the runs ``rows``: eq. 7.32's terms
        at the step-midpoint configuration and the step-start velocity on the midpoint base, as
        ``ArmPlant._rigid_body_terms`` (the inertia Q(q) + Q_M, the caller takes Q_M off for the
        compliant rows). A run whose terms are not finite or raise fails."""
        m = rows.size
        bias, inertia = np.empty((m, 6)), np.empty((m, 6, 6))
        ok = np.ones(m, dtype=bool)
        full = self._full[rows]
        if self._rigid_body is not None and full.any():
            local: np.ndarray | slice = np.flatnonzero(full)
            index: np.ndarray | None = self._full_index[rows[local]]
            if full.all() and self._full_rows.size == self.n:
                local, index = slice(None), None if rows.size == self.n else rows
            if base is None:
                b, a = self._rigid_body.terms(midpoint[local], v[local], rows=index)
            else:
                b, a = self._rigid_body.terms(midpoint[local], v[local], base.rotation[local], base.ff_velocity[local],
                                              base.ff_acceleration[local], rows=index, moving=base.moving[local])
            if isinstance(local, slice):
                bias, inertia = b, a
            else:
                bias[local], inertia[local] = b, a
        for j in np.flatnonzero(~full).tolist():  # ablated models: their own checked call
            motion = None if base is None else base.motion(j)
            try:
                bias[j], inertia[j] = self.plants[rows[j]].true_model.rigid_body_terms(midpoint[j], v[j], motion)
            except ValueError as error:
                self._fail(rows[j:j + 1], f"rigid-body terms: {error}")
                ok[j] = False
        finite = np.isfinite(np.concatenate((bias, inertia.reshape(m, 36)), axis=1)).all(axis=1)
        bad = ok & ~finite
        if bad.any():
            self._fail(rows[bad], "rigid-body terms not finite (state or base out of range)")
            ok &= finite
        return bias, inertia, ok
