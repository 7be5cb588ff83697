"""The rigid-body terms of eq. 7.32 for a batch of N arms at once: a vectorised RNEA and CRBA.

    u = PF + PV qd + (Q(q) + Q_M) qdd + C(q, qd) qd + g_p(q, base)                    (7.32)

``BatchRigidBody(models).terms(q, qd, base)`` gives, for every run n, what
``models[n].rigid_body_terms(q[n], qd[n], base_n)`` gives with every term on: the bias
(PF + PV qd + C qd + g_p, N m) and the inertia Q(q) + Q_M (kg m^2), for (N, 6) states. The arm
parameters are read from each model's own Pinocchio model (joint placements, link inertias, the
armature Q_M, gravity), so runs with different payloads, link masses or motor inertias share a
batch. Equal to Pinocchio's rnea / crba to rounding (tests/pa10_dynamics/test_batch.py: 1e-12).

The chain is serial and short (6 revolute joints), so both algorithms are written in the frame of
the arm base (frame 0, the free-flyer body of ``PA10Model.pin_floating``), as spatial (Plucker)
vectors at its origin, with numpy over the runs and the joints instead of a loop over joints:

    forward kinematics  R_k = R_k-1 P_k Rz(q_k), o_k = o_k-1 + R_k-1 p_k   (P_k, p_k: placement)
    joint axis          S_k = (o_k x z_k, z_k)                      (linear, angular: pinocchio's order)
    velocity            v_k = v_0 + sum_{i<=k} S_i qd_i
    acceleration        a_k = a_0 + sum_{i<=k} v_i x S_i qd_i        (qdd = 0: the bias)
    link force          f_k = I_k a_k + v_k x* I_k v_k,   I_k = (m_k, h_k = m_k c_k, Ibar_k at 0)
    bias                tau_i = S_i . sum_{k>=i} f_k
    inertia             M_ij = S_i . (sum_{k>=max(i,j)} I_k) S_max(i,j) + Q_M,i delta_ij

v_0, a_0: the base's body twist and spatial acceleration in frame 0 (``BaseMotion``'s free-flyer
form) with gravity as the base accelerating upwards, a_0 -= (R^T g, 0), exactly what
``PA10Model`` loads into Pinocchio; the fixed level base is v_0 = 0, a_0 = (0, 0, g, 0, 0, 0).

Every reduction over the 3 or 6 components is written out as a sum of slices (no matmul, einsum
or np.sum), so a run's numbers are bit for bit the same whatever the batch and its position in it.
"""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from . import compiled
from .errors import DynamicsError
from .model import PA10Model

_LOWER_MASK = np.tril(np.ones((6, 6), dtype=bool), -1)


# Arrays here are components first, runs last: (3, ...), (3, 3, ...) with trailing (6, M) or (M,),
# so every numpy loop runs over the long, contiguous run axis.
def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b over the first axis (3)."""
    return np.stack((a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]))


def _dot3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a . b over the first axis (3), the sum written out (position independent, see the module doc)."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _matvec(m: np.ndarray, v: np.ndarray) -> np.ndarray:
    """m @ v for m (3, 3, ...) and v (3, ...)."""
    return m[:, 0] * v[0] + m[:, 1] * v[1] + m[:, 2] * v[2]


def _matmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a @ b for (3, 3, ...) arrays."""
    return a[:, 0, None] * b[None, 0] + a[:, 1, None] * b[None, 1] + a[:, 2, None] * b[None, 2]


class BatchRigidBody:
    """The rigid-body parameters of N arms (one ``PA10Model`` per run), stacked for ``terms``.

    Parameters shared by every run are kept once (leading axis 1, broadcast); runs differing in
    any of them get their own rows. Only models with every rigid-body term on (``terms.is_full``)
    are accepted: the ablated models take ``PA10Model.rigid_body_terms`` itself.
    """

    def __init__(self, models: Sequence[PA10Model]):
        if len(models) == 0:
            raise DynamicsError("BatchRigidBody needs at least one model")
        rotations, translations, masses, levers, inertias, armatures, gravities = [], [], [], [], [], [], []
        for model in models:
            if not isinstance(model, PA10Model):
                raise DynamicsError(f"BatchRigidBody takes PA10Model objects, got {type(model).__name__}")
            if not model.terms.is_full:
                raise DynamicsError("BatchRigidBody needs every rigid-body term on (ModelTerms.is_full)")
            pin_model = model.pin_model
            if pin_model.njoints != 7:
                raise DynamicsError(f"BatchRigidBody: expected the 6-joint arm, got {pin_model.njoints - 1} joints")
            placements = [pin_model.jointPlacements[k] for k in range(1, 7)]
            bodies = [pin_model.inertias[k] for k in range(1, 7)]
            rotations.append(np.array([p.rotation for p in placements]))
            translations.append(np.array([p.translation for p in placements]))
            masses.append(np.array([b.mass for b in bodies]))
            levers.append(np.array([b.lever for b in bodies]))
            inertias.append(np.array([b.inertia for b in bodies]))
            armatures.append(np.array(pin_model.armature))
            gravities.append(model.params.gravity)
        self.n = len(models)
        # components first, runs last (see _cross): (3, 3, 6, N|1), (3, 6, N|1), (6, N|1), ...
        def runs_last(arrays: list[np.ndarray], axes: tuple[int, ...]) -> np.ndarray:
            return np.ascontiguousarray(_shared(arrays).transpose(axes))

        self._placement_rotation = runs_last(rotations, (2, 3, 1, 0))  # P_k
        self._placement_translation = runs_last(translations, (2, 1, 0))  # p_k
        self._mass = runs_last(masses, (1, 0))                          # kg
        self._lever = runs_last(levers, (2, 1, 0))                      # m, COM in joint frame k
        self._inertia_com = runs_last(inertias, (2, 3, 1, 0))           # kg m^2 about the COM
        self._armature = runs_last(armatures, (1, 0))                   # Q_M kg m^2
        self._gravity = _shared([np.array([g]) for g in gravities])[:, 0]  # (N|1,) m/s^2

    def _rows(self, array: np.ndarray, rows: np.ndarray | None) -> np.ndarray:
        return array if rows is None or array.shape[-1] == 1 else array[..., rows]

    def terms(self, q: np.ndarray, qd: np.ndarray, rotation: np.ndarray | None = None,
              ff_velocity: np.ndarray | None = None, ff_acceleration: np.ndarray | None = None,
              rows: np.ndarray | None = None, moving: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(bias (M, 6) N m, inertia (M, 6, 6) kg m^2) at joint positions q (M, 6) rad and
        velocities qd (M, 6) rad/s, for the runs ``rows`` (index array of length M; None: all N).

        The base, per row: rotation (M, 3, 3) of frame 0 in the world, ff_velocity (M, 6) its
        body twist and ff_acceleration (M, 6) its spatial acceleration, both in frame 0
        (``BaseMotion.ff_velocity`` / ``ff_acceleration``: linear, angular); None for all three:
        the fixed level base; ``moving`` (M,) bool: the rows on the moving base (default all when
        a base is given), the others on the fixed level base whatever their base arrays hold.
        """
        if rotation is not None and moving is not None and not moving.all():
            rotation = np.where(moving[:, None, None], rotation, np.eye(3))
            ff_velocity = None if ff_velocity is None else np.where(moving[:, None], ff_velocity, 0.0)
            ff_acceleration = None if ff_acceleration is None else np.where(moving[:, None], ff_acceleration, 0.0)
        m = q.shape[0]
        mass = self._rows(self._mass, rows)                      # (6, M|1)
        gravity = self._rows(self._gravity, rows)
        v0 = np.zeros((6, m))
        a0 = np.zeros((6, m))
        if rotation is None:
            a0[2] = gravity  # gravity as the base accelerating upwards: a_0 = -g_level
        else:
            if ff_velocity is None or ff_acceleration is None:
                raise DynamicsError("terms: a moving base needs rotation, ff_velocity and ff_acceleration")
            v0[:] = ff_velocity.T
            a0[:] = ff_acceleration.T
            a0[:3] += gravity * rotation[:, 2, :].T  # - R^T (0, 0, -g)
        # forward kinematics of the joint frames in frame 0
        placement_r = self._rows(self._placement_rotation, rows)  # (3, 3, 6, M|1)
        placement_p = self._rows(self._placement_translation, rows)
        qt = q.T
        cos, sin = np.cos(qt), np.sin(qt)
        joint_r = np.empty((3, 3, 6, m))
        origin = np.empty((3, 6, m))
        parent_r: np.ndarray = np.broadcast_to(np.eye(3)[:, :, None], (3, 3, m))
        parent_o = np.zeros((3, m))
        for k in range(6):
            a = _matmul(parent_r, placement_r[:, :, k])           # R_k-1 P_k
            o = parent_o + _matvec(parent_r, placement_p[:, k])
            c, s = cos[k], sin[k]
            r = joint_r[:, :, k]
            r[:, 0] = a[:, 0] * c + a[:, 1] * s                     # (R_k-1 P_k) Rz(q_k)
            r[:, 1] = a[:, 1] * c - a[:, 0] * s
            r[:, 2] = a[:, 2]
            origin[:, k] = o
            parent_r, parent_o = r, o
        axis = joint_r[:, 2]                                        # z_k (3, 6, M)
        s_lin = _cross(origin, axis)                                # S_k = (o_k x z_k, z_k)
        # the links' inertia in frame 0: mass, first moment h = m c, rotational inertia at 0
        com = origin + _matvec(joint_r, self._rows(self._lever, rows))
        h = mass * com
        rotated = _matmul(_matmul(joint_r, self._rows(self._inertia_com, rows)), joint_r.swapaxes(0, 1))
        ibar = rotated - mass * (com[:, None] * com[None, :])       # + m (|c|^2 I - c c^T)
        square = mass * _dot3(com, com)
        for i in range(3):
            ibar[i, i] += square
        # RNEA at qdd = 0
        jl, ja = s_lin * qd.T, axis * qd.T                          # S_k qd_k
        v_lin = v0[:3, None] + np.cumsum(jl, axis=1)               # add.accumulate: sequential
        v_ang = v0[3:, None] + np.cumsum(ja, axis=1)
        # v_k x S_k qd_k = (w x l + v x a, w x a)
        a_lin = a0[:3, None] + np.cumsum(_cross(v_ang, jl) + _cross(v_lin, ja), axis=1)
        a_ang = a0[3:, None] + np.cumsum(_cross(v_ang, ja), axis=1)
        # I (v, w) = (m v - h x w, Ibar w + h x v); f = I a + v x* (I v)
        p_lin = mass * v_lin - _cross(h, v_ang)
        p_ang = _matvec(ibar, v_ang) + _cross(h, v_lin)
        f_lin = mass * a_lin - _cross(h, a_ang) + _cross(v_ang, p_lin)
        f_ang = _matvec(ibar, a_ang) + _cross(h, a_lin) + _cross(v_ang, p_ang) + _cross(v_lin, p_lin)
        total_lin = np.cumsum(f_lin[:, ::-1], axis=1)[:, ::-1]    # sum over k >= i
        total_ang = np.cumsum(f_ang[:, ::-1], axis=1)[:, ::-1]
        bias = _dot3(s_lin, total_lin) + _dot3(axis, total_ang)    # (6, M)
        # CRBA: composite inertias (sums over k >= j), F_j = Ic_j S_j, M_ij = S_i . F_max(i,j)
        mc = np.cumsum(np.broadcast_to(mass, (6, m))[::-1], axis=0)[::-1]
        hc = np.cumsum(h[:, ::-1], axis=1)[:, ::-1]
        ic = np.cumsum(ibar[:, :, ::-1], axis=2)[:, :, ::-1]
        g_lin = mc * s_lin - _cross(hc, axis)
        g_ang = _matvec(ic, axis) + _cross(hc, s_lin)
        product = (_dot3(s_lin[:, :, None], g_lin[:, None, :]) + _dot3(axis[:, :, None], g_ang[:, None, :]))
        inertia = np.where(_LOWER_MASK[..., None], product.swapaxes(0, 1), product)  # (6, 6, M)
        inertia[_DIAG, _DIAG] += self._rows(self._armature, rows)
        return bias.T.copy(), np.ascontiguousarray(inertia.transpose(2, 0, 1))


_DIAG = np.arange(6)


def _arm_key(model: PA10Model) -> bytes:
    """The rigid-body parameters of a model's arm as bytes: equal keys, equal rnea and crba."""
    pin_model = model.pin_model
    parts = [np.array(pin_model.armature), np.array([model.params.gravity])]
    for k in range(1, pin_model.njoints):
        placement, body = pin_model.jointPlacements[k], pin_model.inertias[k]
        parts += [placement.rotation, placement.translation, np.array([body.mass]), body.lever, body.inertia]
    return b"".join(np.ascontiguousarray(x, dtype=float).tobytes() for x in parts)


class PinocchioBatchRigidBody:
    """``BatchRigidBody``'s ``terms`` on Pinocchio itself: the bias by ``pinocchio.rneaInParallel``
    (one call per group of runs with the same arm parameters, on a ``ModelPool``), the inertia by
    one ``pinocchio.crba`` per run (crba has no batched form). The very calls of
    ``PA10Model.rigid_body_terms``, so bit for bit its numbers: the floating model with the base
    loaded as ``PA10Model`` loads it (the joint torques do not depend on the free-flyer's
    configuration, so the identity is passed), the level-gravity model on the fixed base."""

    def __init__(self, models: Sequence[PA10Model]):
        if len(models) == 0:
            raise DynamicsError("PinocchioBatchRigidBody needs at least one model")
        groups: dict[bytes, list[int]] = {}
        for i, model in enumerate(models):
            if not isinstance(model, PA10Model) or not model.terms.is_full:
                raise DynamicsError("PinocchioBatchRigidBody needs PA10Model objects with every term on")
            groups.setdefault(_arm_key(model), []).append(i)
        self.n = len(models)
        self._models = list(models)
        self._group = np.empty(self.n, dtype=int)
        self._pools = []
        for g, members in enumerate(groups.values()):
            self._group[members] = g
            first = models[members[0]]
            self._pools.append((pin.ModelPool(first.pin_floating, 1), pin.ModelPool(first._gravity_model, 1),
                                first.params.gravity, first.pin_model, first.pin_model.createData()))
        self._groups = len(self._pools)

    def terms(self, q: np.ndarray, qd: np.ndarray, rotation: np.ndarray | None = None,
              ff_velocity: np.ndarray | None = None, ff_acceleration: np.ndarray | None = None,
              rows: np.ndarray | None = None, moving: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """As ``BatchRigidBody.terms``; the fixed-base rows on the level-gravity model, as
        ``PA10Model`` computes them."""
        m = q.shape[0]
        index = np.arange(m) if rows is None else np.asarray(rows)
        if rotation is not None and (ff_velocity is None or ff_acceleration is None):
            raise DynamicsError("terms: a moving base needs rotation, ff_velocity and ff_acceleration")
        on_base = np.zeros(m, dtype=bool) if rotation is None else (
            np.ones(m, dtype=bool) if moving is None else np.asarray(moving, dtype=bool))
        bias, inertia = np.empty((m, 6)), np.empty((m, 6, 6))
        group = self._group[index]
        crba = pin.crba
        for g in (range(1) if self._groups == 1 else np.unique(group).tolist()):
            members = np.ones(m, dtype=bool) if self._groups == 1 else group == g
            floating, fixed, gravity, model, data = self._pools[g]
            for base_rows, pool in ((members & ~on_base, fixed), (members & on_base, floating)):
                count = int(np.count_nonzero(base_rows))
                if not count:
                    continue
                local = slice(None) if count == m else np.flatnonzero(base_rows)
                q_g, qd_g = q[local], qd[local]
                if pool is fixed:
                    tau = np.zeros((6, count), order="F")
                    pin.rneaInParallel(1, fixed, np.asfortranarray(q_g.T), np.asfortranarray(qd_g.T),
                                       np.zeros((6, count), order="F"), tau)
                    bias[local] = tau.T
                else:
                    assert rotation is not None and ff_velocity is not None and ff_acceleration is not None
                    config = np.zeros((13, count), order="F")
                    config[6] = 1.0  # the joint torques do not depend on the free-flyer's pose
                    config[7:] = q_g.T
                    velocity = np.empty((12, count), order="F")
                    velocity[:6] = ff_velocity[local].T
                    velocity[6:] = qd_g.T
                    acceleration = np.zeros((12, count), order="F")
                    acceleration[:6] = ff_acceleration[local].T
                    acceleration[:3] += gravity * rotation[local, 2, :].T  # - R^T (0, 0, -g), exactly
                    tau = np.zeros((12, count), order="F")
                    pin.rneaInParallel(1, floating, config, velocity, acceleration, tau)
                    bias[local] = tau[6:].T
                block = np.empty((count, 6, 6))
                for j, row in enumerate(q_g):  # one crba per run (no batched form); one model per group
                    block[j] = crba(model, data, row)
                inertia[local] = block
        inertia[:, _LOWER_MASK] = np.swapaxes(inertia, 1, 2)[:, _LOWER_MASK]  # crba fills the upper triangle
        return bias, inertia


class CompiledBatchRigidBody:
    """``BatchRigidBody``'s ``terms`` by the compiled per-row RNEA + CRBA of
    ``pa10_dynamics.compiled.rigid_body_terms_rows`` (the same algorithm, written per row; ~1 us a
    row): each run's arm parameters read from its model's own Pinocchio model, equal to
    Pinocchio's rnea / crba to rounding (1e-12). The plant's default: ``ArmPlant`` takes its
    terms from it with one row, so a run's numbers are the same alone or in a batch."""

    def __init__(self, models: Sequence[PA10Model]):
        if len(models) == 0:
            raise DynamicsError("CompiledBatchRigidBody needs at least one model")
        parts = []
        for model in models:
            if not isinstance(model, PA10Model) or not model.terms.is_full:
                raise DynamicsError("CompiledBatchRigidBody needs PA10Model objects with every term on")
            if model.pin_model.njoints != 7:
                raise DynamicsError(f"CompiledBatchRigidBody: expected the 6-joint arm, got "
                                    f"{model.pin_model.njoints - 1} joints")
            parts.append(compiled.arm_arrays(model.pin_model, model.params.gravity))
        self.n = len(models)
        self._arm = tuple(np.ascontiguousarray(np.concatenate(column)) for column in zip(*parts))
        self._all = np.arange(self.n)
        self._fixed: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}  # M -> a fixed base's inputs

    @property
    def arrays(self) -> tuple[np.ndarray, ...]:
        """The models' parameters as ``compiled.rigid_body_terms_rows`` reads them (its ``arm``),
        stacked by model: for a compiled caller of that kernel (``pa10_sim.substeps.step_row``)."""
        return self._arm

    def terms(self, q: np.ndarray, qd: np.ndarray, rotation: np.ndarray | None = None,
              ff_velocity: np.ndarray | None = None, ff_acceleration: np.ndarray | None = None,
              rows: np.ndarray | None = None, moving: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """As ``BatchRigidBody.terms``: (bias (M, 6) N m, inertia (M, 6, 6) kg m^2)."""
        m = q.shape[0]
        k = compiled.kernel_array
        which = self._all[:m] if rows is None else k(rows, np.int64)
        if rotation is None:  # (never written: the kernel reads a moving row's base only)
            fixed = self._fixed.get(m)
            if fixed is None:
                fixed = self._fixed[m] = (np.zeros(m, dtype=bool), np.zeros((m, 3, 3)), np.zeros((m, 6)))
            on_base, rotation, ff_velocity = fixed
            ff_acceleration = ff_velocity
        else:
            if ff_velocity is None or ff_acceleration is None:
                raise DynamicsError("terms: a moving base needs rotation, ff_velocity and ff_acceleration")
            on_base = np.ones(m, dtype=bool) if moving is None else k(moving, np.bool_)
        bias, inertia = np.empty((m, 6)), np.empty((m, 6, 6))
        compiled.rigid_body_terms_rows(k(q), k(qd), which, on_base, k(rotation), k(ff_velocity), k(ff_acceleration),
                                       self._arm, bias, inertia)
        return bias, inertia


def _shared(arrays: list[np.ndarray]) -> np.ndarray:
    """The per-run arrays stacked (N, ...), or (1, ...) when every run has the same values."""
    first = arrays[0]
    if all(np.array_equal(first, a) for a in arrays[1:]):
        return first[None].copy()
    return np.stack(arrays)
