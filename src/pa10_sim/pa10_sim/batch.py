"""N simulated PA10 arms stepped together: ``BatchPlant``, with states as (N, 6) arrays.

``BatchPlant(plants)`` takes N ``ArmPlant`` objects (each run's nominal model, ``PlantConfig``,
true model, rng and current state) and steps them at once. It integrates exactly what
``ArmPlant.step`` integrates (plant.py's module doc has the scheme; the equations are repeated
on the functions below), in numpy over the runs instead of Python floats over the joints:

- per step, per run: the torque noise drawn from the run's own rng, then saturation (torque
  mode) or the rated-velocity clip (velocity mode); the base at the step midpoint
  (``BaseMotionBatch.extrapolate(dt / 2)``); the slow rigid-body terms once, at the
  step-midpoint configuration q + dt/2 q' with the step-start velocity q': bias = PF + PV q' +
  C q' + g_p (eq. 7.32) and inertia Q(q) + Q_M (rigid) or Q(q) (compliant: Q_M sits on the
  motor), by ``pa10_dynamics.batch`` (``rigid_body="pinocchio"``, the default: one
  ``rneaInParallel`` per group of equal arms and one crba per run, Pinocchio's own numbers;
  ``"numpy"``: a vectorised RNEA + CRBA, equal to rounding); a run whose model has ablated terms
  takes its own ``PA10Model.rigid_body_terms``;
- Appendix C.1 per run: 2^n sub-steps, n doubled while a sub-step changes a state by more than
  the run's tolerance, the next step trying half. Runs are grouped by their own n (and by
  rigid / compliant): a run's retry re-integrates that run only;
- per sub-step: the servo's PI velocity loop (velocity rows), the implicit friction on each run's
  own table segments (``plant._FrictionSegments``, the same segments ``ArmPlant`` uses), C.2's
  stiction with the break-away loop, velocity limits, the rigid sub-step or the compliant
  two-mass sub-step with each run's spring-damper constants (``ArmPlant._compliant_constants``);
  the implicit systems solved with each run's cached 6x6 inverse (LAPACK dgesv, as ArmPlant);
- the servo's report (encoder quantisation, velocity noise drawn after the torque noise).

Contract (tests/pa10_sim/test_batch_plant.py): row i equals ``ArmPlant`` i stepped alone on the
same inputs, whatever the other rows: bit for bit with the default backend and stacked bases
(the sub-steps are the same IEEE operations in the same order), to 1e-12 of each quantity's
scale with the numpy backend or bases built from arrays (their extrapolation and rigid-body
terms agree with Pinocchio's to rounding). Every run draws its noise from its own generator in
ArmPlant's order (blocks of draws, see ``_NoiseBlocks``) and every sum over joints or
components is written out, so a run's numbers are bit for bit the same alone or at any position
of any batch. A run whose command, base or state is not finite, or whose step raises (a
singular inertia), is marked failed (``failed[i]``: the reason) and is not stepped again; the
others go on. ``ArmPlant`` stays the scalar path (the node's, N = 1): on Python floats it is
about 4x cheaper than a batch of one (bench/results/batch_plant.md).

Units as plant.py: joint side rad, rad/s, N m; time s.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from pa10_dynamics import BaseMotion
from pa10_dynamics.batch import BatchRigidBody, PinocchioBatchRigidBody
from pa10_sim.plant import ArmMeasurement, ArmPlant, PlantError, PlantStats, _FrictionSegments

_DIAG = np.arange(6)
_EYE = np.eye(6)
RIGID_BODY: dict[str, type[PinocchioBatchRigidBody] | type[BatchRigidBody]] = {"pinocchio": PinocchioBatchRigidBody, "numpy": BatchRigidBody}  # bench/bench_batch_plant.py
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


# -- friction --------------------------------------------------------------------------------
class _BatchFriction:
    """Every run's ``_FrictionSegments`` (the friction table F of eq. 3.19 as line segments with
    (0, 0) inserted, both end segments extended): value and implicit slope (the slope's positive
    part) at (M, 6) velocities. The segment is found as ``bisect_right`` finds it (the number of
    inner breakpoints <= v, by ``searchsorted`` per joint over the runs sharing those breakpoints:
    scaled tables share them); the segments' numbers are gathered from (N, 6, W) tables."""

    def __init__(self, segments: Sequence[_FrictionSegments]):
        curves = [s._curves for s in segments]
        width = max(last for joints in curves for (_, _, _, _, last) in joints)
        n = len(curves)
        self._width = width
        start, value, slope, implicit = (np.zeros((n, 6, width)) for _ in range(4))
        self._breakpoints: list[list[np.ndarray]] = [[] for _ in range(6)]  # per joint: distinct inner sets
        self._set = np.zeros((6, n), dtype=int)  # the set each run's joint uses
        for j in range(6):
            seen: dict[bytes, int] = {}
            for i, joints in enumerate(curves):
                v, f, sl, imp, last = joints[j]
                start[i, j, :last], value[i, j, :last] = v[:last], f[:last]
                slope[i, j, :last], implicit[i, j, :last] = sl, imp
                inner = np.array(v[1:last])
                k = seen.setdefault(inner.tobytes(), len(seen))
                if k == len(self._breakpoints[j]):
                    self._breakpoints[j].append(inner)
                self._set[j, i] = k
        self._start, self._value = start.ravel(), value.ravel()
        self._slope, self._implicit = slope.ravel(), implicit.ravel()
        self._flat = (np.arange(n)[:, None] * 6 + np.arange(6)) * width  # each run's joints' first segment

    def evaluate(self, rows: np.ndarray | slice, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(F (M, 6) N m, implicit slope (M, 6) N m s/rad) of the runs ``rows`` at qd (M, 6) rad/s."""
        segment = np.empty(qd.shape, dtype=int)
        for j, sets in enumerate(self._breakpoints):
            if len(sets) == 1:
                segment[:, j] = np.searchsorted(sets[0], qd[:, j], side="right")
                continue
            which = self._set[j, rows]
            for k in np.unique(which).tolist():
                picked = which == k
                segment[picked, j] = np.searchsorted(sets[k], qd[picked, j], side="right")
        flat = self._flat[rows] + segment
        return (self._value.take(flat) + self._slope.take(flat) * (qd - self._start.take(flat)),
                self._implicit.take(flat))


def _dot_rows(matrix: np.ndarray, x: np.ndarray) -> np.ndarray:
    """matrix @ x for (M, 6, 6) and (M, 6), each row's sum written out left to right as
    ``ArmPlant._solve`` sums it (c0 r0 + c1 r1 + ... + c5 r5)."""
    return (matrix[:, :, 0] * x[:, 0, None] + matrix[:, :, 1] * x[:, 1, None] + matrix[:, :, 2] * x[:, 2, None]
            + matrix[:, :, 3] * x[:, 3, None] + matrix[:, :, 4] * x[:, 4, None]
            + matrix[:, :, 5] * x[:, 5, None])


def _any_per_row(flags: np.ndarray) -> np.ndarray:
    """flags.any(axis=1) of (M, 6) bools; one contiguous reduction when none is set (the usual case)."""
    return np.asarray(flags.any(axis=1)) if flags.any() else np.zeros(flags.shape[0], dtype=bool)


def _ix(rows: np.ndarray, n: int) -> np.ndarray | slice:
    """The index of the (sorted, distinct) rows of an n-row array: a slice (views, no gather) when
    they are all of them, the common case of a batch where every run is stepped."""
    return slice(None) if rows.size == n else rows


class _Singular(Exception):
    def __init__(self, rows: np.ndarray):
        super().__init__("singular")
        self.rows = rows


# -- the batch -------------------------------------------------------------------------------
class BatchPlant:
    """N ``ArmPlant`` runs stepped together; row i is run i.

    ``step(command, velocity_mode, base, dt, active)`` per 2 ms, ``measure()`` reads the servo
    reports, ``write_back()`` puts every run's state, counters and generator back into its
    ``ArmPlant`` (which then goes on exactly as if it had been stepped alone). The plants are
    read at construction: their models, configurations, rngs (one generator per run, not shared)
    and current states (after ``reset`` or any number of steps).
    """

    def __init__(self, plants: Sequence[ArmPlant], rigid_body: str = "pinocchio"):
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
        self._velocity_limit = np.array([p._velocity_limit for p in plants])
        self._kp = np.array([p._kp_list for p in plants])
        self._ki = np.array([p._ki_list for p in plants])
        self._torque_noise = np.array([p._torque_noise for p in plants])
        self._velocity_noise = np.array([p._velocity_noise for p in plants])
        self._resolution = np.array([c.encoder_resolution for c in configs])
        self._stick_velocity = np.array([p._stick_velocity for p in plants])
        self._static_pos = np.array([p._static_pos_list for p in plants])
        self._static_neg = np.array([p._static_neg_list for p in plants])
        self._substeps_min = np.array([c.substeps_min for c in configs])
        self._substeps_max = np.array([c.substeps_max for c in configs])
        self._tolerance = np.array([c.substep_tolerance for c in configs])
        zeros = np.zeros((n, 6))
        self._stiffness, self._damping, self._motor_inertia = zeros.copy(), zeros.copy(), zeros.copy()
        for i, p in enumerate(plants):
            if p.config.compliance:
                self._stiffness[i], self._damping[i] = p._stiffness, p._damping
                self._motor_inertia[i] = p._motor_inertia
        self._compliant_cache: dict[float, tuple[np.ndarray, np.ndarray]] = {}
        self._friction = _BatchFriction([p._friction for p in plants])
        # rigid-body terms: the vectorised RNEA/CRBA for full models, the run's own call otherwise
        self._full = np.array([p.true_model.terms.is_full for p in plants])
        self._full_rows = np.flatnonzero(self._full)
        self._rigid_body = (RIGID_BODY[rigid_body]([plants[i].true_model for i in self._full_rows.tolist()])
                            if self._full_rows.size else None)
        self._full_index = np.full(n, -1)
        self._full_index[self._full_rows] = np.arange(self._full_rows.size)
        self._noise = _NoiseBlocks([p._rng for p in plants])
        # the state, from each plant
        self.motor_q = np.array([p._motor_q for p in plants])
        self.motor_qd = np.array([p._motor_qd for p in plants])
        self.link_q = np.array([p._link_q if p.config.compliance else p._motor_q for p in plants])
        self.link_qd = np.array([p._link_qd if p.config.compliance else p._motor_qd for p in plants])
        self.integral = np.array([p._integral for p in plants])
        self.applied = np.array([p._applied for p in plants])
        self.stuck = np.array([p._stuck for p in plants], dtype=bool)
        self.substeps = np.array([p._substeps for p in plants])
        self.time = np.array([p.time for p in plants])
        self._position = np.array([p._measurement.position for p in plants])
        self._velocity = np.array([p._measurement.velocity for p in plants])
        self._effort = np.array([p._measurement.effort for p in plants])
        # PlantStats per run, as arrays
        stats = [p.stats for p in plants]
        self.steps = np.array([s.steps for s in stats])
        self.last_substeps = np.array([s.last_substeps for s in stats])
        self.substep_limit_hits = np.array([s.substep_limit_hits for s in stats])
        self.stuck_substeps = np.array([s.stuck_substeps for s in stats])
        self.torque_saturations = np.array([s.torque_saturations for s in stats])
        self.velocity_clamps = np.array([s.velocity_clamps for s in stats])
        self.failed: list[str | None] = [None] * n
        self._failed_mask = np.zeros(n, dtype=bool)
        # _solve's cache per run: the inverse of (inertia + diag(added)), stuck rows -> identity
        self._inverse = np.zeros((n, 6, 6))
        self._key_added = np.full((n, 6), np.nan)  # NaN: no inverse (never equal)
        self._key_stuck = np.zeros((n, 6), dtype=bool)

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
            p._motor_q, p._motor_qd = self.motor_q[i].tolist(), self.motor_qd[i].tolist()
            if p.config.compliance:
                p._link_q, p._link_qd = self.link_q[i].tolist(), self.link_qd[i].tolist()
            p._integral = self.integral[i].tolist()
            p._applied = self.applied[i].tolist()
            p._stuck = self.stuck[i].tolist()
            p._substeps = int(self.substeps[i])
            p.time = float(self.time[i])
            p._measurement = ArmMeasurement(self._position[i].copy(), self._velocity[i].copy(),
                                            self._effort[i].copy())
            p.stats = self.stats(i)
            p._solve_key = None  # its cached inverse belongs to an older state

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
        if compliant.all():
            q, v = self.link_q[ix], self.link_qd[ix]
        elif not compliant.any():
            q, v = self.motor_q[ix], self.motor_qd[ix]
        else:
            q = np.where(compliant[:, None], self.link_q[ix], self.motor_q[ix])
            v = np.where(compliant[:, None], self.link_qd[ix], self.motor_qd[ix])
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
        self._key_added[ix] = np.nan  # a new inertia: the cached inverses are stale
        # C.1 per run: n sub-steps, doubled while a sub-step exceeds the tolerance
        substeps = np.maximum(self.substeps[ix], self._substeps_min[ix])
        done = np.zeros(rows.size, dtype=bool)
        exceeded = np.zeros(rows.size, dtype=bool)
        alive = np.ones(rows.size, dtype=bool)
        while True:
            pending = ~done & alive
            if not pending.any():
                break
            keys = substeps * 2 + compliant  # one group per (n, rigid | compliant)
            for key in np.unique(keys[pending]).tolist():
                group = np.flatnonzero(pending & (keys == key))
                g = _ix(group, rows.size)
                n_group, compliant_group = key // 2, bool(key % 2)
                try:
                    finished, over = self._integrate(rows[g], mode[g], target[g], noise[g], bias[g], inertia[g],
                                                     dt, n_group, compliant_group)
                except _Singular as singular:
                    lost = group[singular.rows]
                    self._fail(rows[lost], "singular inertia at the step's configuration")
                    alive[lost] = False
                    continue
                done[group[finished]] = True
                exceeded[group[finished]] = over[finished]
                substeps[group[~finished]] *= 2
        if not alive.all():
            rows, substeps, exceeded, draws = rows[alive], substeps[alive], exceeded[alive], draws[alive]
            ix = rows
        self.substep_limit_hits[ix] += exceeded
        self.last_substeps[ix] = substeps
        self.steps[ix] += 1
        self.substeps[ix] = np.maximum(substeps // 2, self._substeps_min[ix])  # C.1: next step tries half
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

    def _solve(self, rows: np.ndarray | slice, inertia: np.ndarray, added: np.ndarray, rhs: np.ndarray,
               stuck: np.ndarray) -> np.ndarray:
        """x with (inertia + diag(added)) x = rhs per row, the rows and columns of ``stuck``
        joints replaced by the identity (``ArmPlant._solve``): each run's inverse kept while its
        diagonal and stuck set stay the same, the product summed as ArmPlant sums it."""
        stale = ((self._key_added[rows] != added) | (self._key_stuck[rows] != stuck)).any(axis=1)  # NaN: stale
        if stale.any():
            local = np.flatnonzero(stale)
            matrix = inertia[local].copy()
            matrix[:, _DIAG, _DIAG] += added[local]
            held = stuck[local]
            if held.any():
                matrix[held[:, :, None] & np.ones((1, 1, 6), dtype=bool)] = 0.0  # rows
                matrix[held[:, None, :] & np.ones((1, 6, 1), dtype=bool)] = 0.0  # columns
                matrix[:, _DIAG, _DIAG] = np.where(held, 1.0, matrix[:, _DIAG, _DIAG])
            try:
                inverse = np.linalg.inv(matrix)  # LAPACK dgesv per matrix, as ArmPlant's
            except np.linalg.LinAlgError:
                singular = np.array([np.linalg.matrix_rank(x) < 6 for x in matrix])
                raise _Singular(local[singular]) from None
            target = local if isinstance(rows, slice) else rows[local]
            self._inverse[target] = inverse
            self._key_added[target] = added[local]
            self._key_stuck[target] = held
        return _dot_rows(self._inverse[rows], rhs)

    def _constants(self, h: float) -> tuple[np.ndarray, np.ndarray]:
        """(s = h K + D, B / h) (N, 6) for sub-step length h: each compliant run's own
        ``ArmPlant._compliant_constants(h)`` (zeros for the rigid runs)."""
        constants = self._compliant_cache.get(h)
        if constants is None:
            s, b_over_h = np.zeros((self.n, 6)), np.zeros((self.n, 6))
            for i, p in enumerate(self.plants):
                if p.config.compliance:
                    s[i], b_over_h[i] = p._compliant_constants(h)
            constants = self._compliant_cache[h] = (s, b_over_h)
        return constants

    def _integrate(self, rows: np.ndarray, mode: np.ndarray, target: np.ndarray, noise: np.ndarray,
                   bias: np.ndarray, inertia: np.ndarray, dt: float, n: int, compliant: bool
                   ) -> tuple[np.ndarray, np.ndarray]:
        """n sub-steps of dt / n for the runs ``rows`` (all of one n, all rigid or all compliant),
        as ``ArmPlant._integrate``: (finished (M,), exceeded (M,)). A run whose sub-step changes a
        state by more than its tolerance is not finished (C.1: the caller doubles its n; its
        state here is discarded) unless it is at its substeps_max, where every sub-step runs and
        ``exceeded`` records it. Finished runs' states are written; counters count every
        sub-step ArmPlant runs (up to and including the one that exceeds)."""
        h = dt / n
        ix = _ix(rows, self.n)
        tolerance = self._tolerance[ix]
        at_limit = n >= self._substeps_max[ix]
        velocity_rows = mode
        any_velocity = bool(velocity_rows.any())
        held = target + noise  # the torque rows' torque, held over the step
        friction_on = self.friction_on[ix]
        state = {
            "q": self.motor_q[ix], "qd": self.motor_qd[ix], "integral": self.integral[ix],
            "applied": self.applied[ix], "stuck": self.stuck[ix],
        }
        if compliant:
            state["lq"], state["lqd"] = self.link_q[ix], self.link_qd[ix]
            s, b_over_h = self._constants(h)
            s, b_over_h = s[ix], b_over_h[ix]
        # the rows' constants, gathered once for the n sub-steps
        c = {"low": self._static_neg[ix], "high": self._static_pos[ix], "lim": self._velocity_limit[ix],
             "at_rest": self._stick_velocity[ix][:, None], "friction_on": friction_on, "ix": ix,
             "all_friction": bool(friction_on.all()), "any_friction": bool(friction_on.any())}
        if compliant:
            c["stiffness"], c["damping"] = self._stiffness[ix], self._damping[ix]
        live = np.ones(rows.size, dtype=bool)
        exceeded = np.zeros(rows.size, dtype=bool)
        stuck_count, clamp_count = np.zeros(rows.size, dtype=int), np.zeros(rows.size, dtype=int)
        rated = self._rated_torque[ix]
        kp, ki = self._kp[ix], self._ki[ix]
        for _ in range(n):
            if any_velocity:
                # the servo's PI velocity loop on the motor velocity (anti-windup: no
                # integration while saturated), ArmPlant._actuator
                error = target - state["qd"]
                increment = ki * error * h
                raw = kp * error + state["integral"] + increment
                saturated = (raw >= rated) | (raw <= -rated)
                pi = np.where(saturated, np.where(raw > 0.0, rated, -rated) + noise, raw + noise)
                state["integral"] = np.where(velocity_rows[:, None] & ~saturated, state["integral"] + increment,
                                             state["integral"])
                u = np.where(velocity_rows[:, None], pi, held)
            else:
                u = held
            if compliant:
                change, any_stuck, clamped = self._substep_compliant(rows, state, u, bias, inertia, h, s, b_over_h, c)
            else:
                change, any_stuck, clamped = self._substep_rigid(rows, state, u, bias, inertia, h, c)
            state["applied"] = u
            stuck_count += live & any_stuck
            clamp_count += live & clamped
            over = change > tolerance
            exceeded |= live & over & at_limit
            live &= ~(over & ~at_limit)
            if not live.any():
                break
        self.stuck_substeps[ix] += stuck_count
        self.velocity_clamps[ix] += clamp_count
        done: np.ndarray | slice
        pick: np.ndarray | slice
        done, pick = (ix, slice(None)) if live.all() else (rows[live], live)
        self.motor_q[done], self.motor_qd[done] = state["q"][pick], state["qd"][pick]
        if compliant:
            self.link_q[done], self.link_qd[done] = state["lq"][pick], state["lqd"][pick]
        else:
            self.link_q[done], self.link_qd[done] = state["q"][pick], state["qd"][pick]
        self.integral[done] = state["integral"][pick]
        self.applied[done] = state["applied"][pick]
        self.stuck[done] = state["stuck"][pick]
        return live, exceeded

    def _substep_rigid(self, rows: np.ndarray, state: dict[str, np.ndarray], u: np.ndarray, bias: np.ndarray,
                       inertia: np.ndarray, h: float, c: dict[str, Any]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """One rigid sub-step, friction implicit (linearised about the current velocity):
            (Q + Q_M + h F'(v)) (v' - v) / h = u - bias - F(v),   q' = q + h (v + v') / 2
        with C.2's stiction: joints at rest whose driving torque u - bias lies in the static band
        are held (v' = 0) as long as the torque holding them, given the free joints'
        accelerations, stays in the band (``ArmPlant._substep_rigid``). Returns (largest change
        of a state (M,), any joint stuck (M,), a velocity clamped (M,))."""
        q, v = state["q"], state["qd"]
        driving = u - bias  # the "internal part" of C.2: all but friction
        low, high, friction_on = c["low"], c["high"], c["friction_on"]
        if c["any_friction"]:
            friction, slope = self._friction.evaluate(c["ix"], v)
            at_rest = c["at_rest"]
            stuck = (-at_rest < v) & (v < at_rest) & (low < driving) & (driving < high)
            if c["all_friction"]:
                rhs, added = driving - friction, h * slope
            else:
                on = friction_on[:, None]
                stuck &= on
                rhs = np.where(on, driving - friction, driving)
                added = np.where(on, h * slope, 0.0)
        else:
            stuck = np.zeros(v.shape, dtype=bool)
            rhs, added = driving, np.zeros(v.shape)
        acceleration = self._solve(c["ix"], inertia, added, np.where(stuck, 0.0, rhs), stuck)
        resolving = np.flatnonzero(stuck.any(axis=1))
        while resolving.size:  # terminates: every pass either stops or releases a joint of each row
            # torque friction must supply to keep the stuck joints still, given the free joints'
            # accelerations; a joint whose holding torque leaves the static band breaks away
            holding = driving[resolving] - _dot_rows(inertia[resolving], acceleration[resolving])
            held = stuck[resolving]
            release = held & ((holding <= low[resolving]) | (holding >= high[resolving]))
            breaking = release.any(axis=1)
            resolving = resolving[breaking]
            if not resolving.size:
                break
            stuck[resolving] &= ~release[breaking]
            acceleration[resolving] = self._solve(rows[resolving], inertia[resolving], added[resolving],
                                                  np.where(stuck[resolving], 0.0, rhs[resolving]), stuck[resolving])
            resolving = resolving[stuck[resolving].any(axis=1)]
        any_stuck = _any_per_row(stuck)
        lim = c["lim"]
        new_v = np.where(stuck, 0.0, v + h * acceleration)
        if c["any_friction"]:
            new_v = np.where(friction_on[:, None] & (v * new_v < 0.0), 0.0, new_v)  # C.1: a sign change stops it
        over = (new_v > lim) | (new_v < -lim)  # C.2 velocity limit
        new_v = np.where(over, np.where(new_v > 0.0, lim, -lim), new_v)
        new_q = q + (0.5 * h) * (v + new_v)  # trapezoid: exact for the velocity's linear ramp
        change = np.maximum(np.abs(new_v - v), np.abs(new_q - q)).max(axis=1)
        state["q"], state["qd"], state["stuck"] = new_q, new_v, stuck
        return change, any_stuck, _any_per_row(over)

    def _substep_compliant(self, rows: np.ndarray, state: dict[str, np.ndarray], u: np.ndarray,
                           bias: np.ndarray, inertia: np.ndarray, h: float, s: np.ndarray,
                           b_over_h: np.ndarray, c: dict[str, Any]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Two-mass joint (``ArmPlant._substep_compliant``): B th'' = u - F(th') - tau_s;
        Q(q) q'' + bias(q, q') = tau_s, tau_s = K (th - q) + D (th' - q'); the spring-damper at
        the end of the sub-step (backward Euler), friction linearised about the motor velocity.
        Implicit in the new velocities (w = th', v = q', d = th - q, s = h K + D, f = F'(w)):
            B (w' - w) / h = u - F(w) - f (w' - w) - K d - s (w' - v')
            Q (v' - v) / h + bias = K d + s (w' - v')
        The motor row gives w' = (r_m + s v') / a_m with r_m = B w / h + u - F + f w - K d,
        a_m = B / h + s + f (a stuck motor: w' = 0); in the link row it leaves
            (Q + h S) (v' - v) / h = K d - bias + free s r_m / a_m - S v,   S = s - free s^2 / a_m.
        Positions by the trapezoid rule. Returns (largest change (M,), stuck (M,), clamped (M,))."""
        theta, vm, q, vl = state["q"], state["qd"], state["lq"], state["lqd"]
        on = c["friction_on"][:, None]
        if c["any_friction"]:
            friction, slope = self._friction.evaluate(c["ix"], vm)
            if not c["all_friction"]:
                friction, slope = np.where(on, friction, 0.0), np.where(on, slope, 0.0)
        else:
            friction = slope = np.zeros(vm.shape)
        low, high, at_rest = c["low"], c["high"], c["at_rest"]
        k_deflection = c["stiffness"] * (theta - q)
        net = u - (k_deflection + c["damping"] * (vm - vl))
        held = (-at_rest < vm) & (vm < at_rest) & (low < net) & (net < high)  # C.2 on the motor
        if not c["all_friction"]:
            held &= on
        a = b_over_h + s + slope
        r = b_over_h * vm + (u - friction) + slope * vm - k_deflection
        s_free = s - s * s / a
        any_held = bool(held.any())
        if any_held:
            r_m = np.where(held, 0.0, r)
            a_m = np.where(held, 1.0, a)
            r_l = np.where(held, k_deflection - bias - s * vl, k_deflection - bias + s * r / a - s_free * vl)
            added = np.where(held, h * s, h * s_free)
        else:
            r_m, a_m = r, a
            r_l = k_deflection - bias + s * r / a - s_free * vl
            added = h * s_free
        acceleration = self._solve(c["ix"], inertia, added, r_l, np.zeros(vm.shape, dtype=bool))
        v_new = vl + h * acceleration
        w_new = (r_m + s * v_new) / a_m
        if any_held:
            w_new = np.where(held, 0.0, w_new)
        if c["any_friction"]:
            w_new = np.where(on & (vm * w_new < 0.0), 0.0, w_new)  # C.1: a sign change stops the motor
        lim = c["lim"]
        over = (w_new > lim) | (w_new < -lim)  # C.2 velocity limit
        w_new = np.where(over, np.where(w_new > 0.0, lim, -lim), w_new)
        half = 0.5 * h
        th_new, x_new = theta + half * (vm + w_new), q + half * (vl + v_new)
        change = np.maximum(np.maximum(np.abs(th_new - theta), np.abs(w_new - vm)),
                            np.maximum(np.abs(x_new - q), np.abs(v_new - vl))).max(axis=1)
        state["q"], state["qd"], state["lq"], state["lqd"], state["stuck"] = th_new, w_new, x_new, v_new, held
        return change, (held.any(axis=1) if any_held else np.zeros(rows.size, dtype=bool)), _any_per_row(over)
