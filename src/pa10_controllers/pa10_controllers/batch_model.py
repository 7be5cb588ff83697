"""The model terms of the control laws on a batch of states, a row per run: `ModelRows`.

The same names as the pa10_dynamics.PA10Model calls the law terms make (`terms.RigidBodyModel`),
on (N, 6) joint states (rad, rad/s, rad/s^2) instead of (6,): row i equals PA10Model's value for
row i to rounding (1e-12; the contract test of tests/pa10_controllers/test_batch.py).

How each term is evaluated for the whole batch in a few calls (Pinocchio 4.1; crba is not needed):
- G(q) (N, 6, 3) of eq. 8.1: the kinematics of the same Pinocchio model, compiled per row
  (`pa10_dynamics.compiled.gravity_matrix_rows`; ~1 us a row);
- inverse dynamics (eq. 3.9, level base): one rneaInParallel on the arm with level gravity (the
  model PA10Model.inverse_dynamics uses when every term is on);
- C(q, v) w, the Christoffel form of PA10Model.coriolis_matrix: C(q, v) w = C(q, w) v (the
  Christoffel symbols are symmetric), so with h(x) = C(q, x) x = rnea(q, x, 0) without gravity,
  C(q, v) w = (h(v + w) - h(v - w)) / 4 (two calls);
- F(qd): FrictionTable.evaluate_rows (the same segments and operations as the table per run).
A model with some ModelTerms switched off runs PA10Model's own per-state calls row by row (exact by
construction, slower): only the full model is the hot path.
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from pa10_dynamics.compiled import chain_arrays, gravity_matrix_rows, kernel_array

from .errors import ControllerError
from .terms import Vec

if TYPE_CHECKING:
    from pa10_dynamics import PA10Model

THREADS = 1   # rneaInParallel threads: one, the batch runs in one process per core (--jobs)


class _Rnea:
    """rneaInParallel of one Pinocchio model on (N, 6) rows: a pool per model, output buffers
    per batch size."""

    def __init__(self, model: Any):
        self._pool = pin.ModelPool(model, 1)
        self._out: dict[int, Vec] = {}

    def __call__(self, q: Vec, v: Vec, a: Vec) -> Vec:
        n = q.shape[0]
        out = self._out.get(n)
        if out is None:
            out = self._out[n] = np.empty((6, n))
        pin.rneaInParallel(THREADS, self._pool, q.T, v.T, a.T, out)
        return out.T.copy()


class ModelRows:
    """PA10Model's law-side terms on (N, 6) rows (module docstring); `model` the per-run model
    whose values the rows reproduce."""

    def __init__(self, model: PA10Model):
        self.model = model
        self.terms = model.terms
        # the hot path needs the arm with every term on (PA10Model._full: one rnea is the whole
        # eq. 3.9); otherwise the per-state calls row by row
        self._full = bool(model.terms.is_full)
        arm = model.pin_model
        level = pin.Model(arm)
        level.gravity = pin.Motion(np.concatenate([[0.0, 0.0, -float(model.params.gravity)], np.zeros(3)]))
        self._level = _Rnea(level)
        self._no_gravity = _Rnea(pin.Model(arm))   # build_pinocchio_model: gravity zero
        # G(q) by the kinematics of the chain (gravity_matrix): joint placements, link masses and
        # centres of mass of the same Pinocchio model
        if arm.njoints != 7 or arm.nq != 6:
            raise ControllerError(f"ModelRows: expected the 6-joint arm, got {arm.njoints - 1} joints")
        self._chain = chain_arrays(arm)

    def gravity_matrix(self, q: Vec) -> Vec:
        """G(q) (N, 6, 3) joint N m per m/s^2 (eq. 8.1; independent of ModelTerms, as PA10Model).

        G(q) = -M J_c(q)^T (PA10Model.gravity_matrix), row j: dV/dq_j = -g . (z_j x (S_j - M_j p_j))
        for V = -sum_i m_i g . c_i, with z_j, p_j the axis and origin of joint j, S_j the sum of
        m_i c_i and M_j the mass of links j..6 (base frame); the chain's placements composed per
        row by the compiled kernel ``pa10_dynamics.compiled.gravity_matrix_rows``."""
        q = _rows("q", q)
        n = q.shape[0]
        out: Vec = np.empty((n, 6, 3))
        gravity_matrix_rows(kernel_array(q), *self._chain, out)
        return out

    def friction(self, qd: Vec) -> Vec:
        """F(qd) (N, 6) N m (eq. 3.19); zero when the model's friction term is off."""
        qd = _rows("qd", qd)
        if not self.terms.friction:
            return np.zeros(qd.shape)
        result: Vec = self.model.friction_table.evaluate_rows(qd)
        return result

    def inverse_dynamics(self, q: Vec, qd: Vec, qdd: Vec) -> Vec:
        """Eq. 3.9 on the level base, friction excluded, (N, 6) N m (qd may be a (6,) zero)."""
        q = _rows("q", q)
        if qd.shape != q.shape:
            qd = np.zeros(q.shape) + qd
        if qdd.shape != q.shape:
            qdd = np.zeros(q.shape) + qdd
        if self._full:
            return self._level(q, qd, qdd)
        return np.array([self.model.inverse_dynamics(*row) for row in zip(q, qd, qdd)])

    def coriolis_times(self, q: Vec, v: Vec, w: Vec) -> Vec:
        """C(q, v) w (N, 6) N m with C PA10Model.coriolis_matrix (Christoffel form, ModelTerms
        aside as there): the polarisation of h(x) = C(q, x) x (module docstring)."""
        q = _rows("q", q)
        zero = np.zeros_like(q)
        result: Vec = (self._no_gravity(q, v + w, zero) - self._no_gravity(q, v - w, zero)) * 0.25
        return result

    @staticmethod
    def matvec(G: Vec, g: Vec) -> Vec:
        """G g row by row: G (N, 6, 3) with g (N, 3) or (3,) -> (N, 6)."""
        if g.ndim == 1:   # one vector for all rows: a single matrix-vector product
            result: Vec = (G.reshape(-1, 3) @ g).reshape(G.shape[:-1])
            return result
        rows: Vec = (G @ g[:, :, None])[..., 0]
        return rows


def _rows(name: str, value: Any) -> Vec:
    if type(value) is np.ndarray and value.ndim == 2 and value.shape[1] == 6:
        return value     # the per-cycle case
    array: Vec = np.asarray(value, dtype=float)
    if array.ndim != 2 or array.shape[1] != 6:
        raise ControllerError(f"{name}: expected (N, 6) joint rows, got shape {array.shape}")
    return array
