"""Compiled per-row kernels (numba) shared by the layers above, and the one switch for them.

``jit`` compiles a function with numba (``cache=True``: the machine code is kept in the module's
``__pycache__`` after the first use; IEEE arithmetic in the order written, no fastmath; a division
by zero gives inf/nan as numpy does). ``PA10_NO_JIT=1`` in the environment makes it the identity:
the same functions then run as plain Python (slow; for debugging and to test the compiled code
against its source).

``gravity_matrix_rows`` is G(q) of eq. 8.1 for a batch of joint states, a row per run: the
kinematics of the chain written out per row (what ``pa10_controllers.batch_model.ModelRows``
evaluates for the batched laws).
"""
from __future__ import annotations

import math
import os
from collections.abc import Callable
from typing import Any

import numpy as np

NO_JIT = os.environ.get("PA10_NO_JIT") == "1"

if NO_JIT:
    def jit(function: Callable[..., Any]) -> Callable[..., Any]:
        return function
else:
    import numba

    def jit(function: Callable[..., Any]) -> Callable[..., Any]:
        return numba.njit(cache=True, nogil=True, error_model="numpy")(function)


def chain_arrays(pin_model: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(placed (6, 3, 4), levers (6, 3), masses (6,), tail_mass (6,)) of a 6-joint Pinocchio arm,
    the arguments of ``gravity_matrix_rows``: each joint's placement (rotation | translation m),
    each link's centre of mass in its joint frame (m), mass (kg), and the mass of links j..6."""
    joints = range(1, pin_model.njoints)
    placed = np.array([np.column_stack([pin_model.jointPlacements[j].rotation, pin_model.jointPlacements[j].translation])
                       for j in joints])
    levers = np.array([np.array(pin_model.inertias[j].lever, dtype=float) for j in joints])
    masses = np.array([float(pin_model.inertias[j].mass) for j in joints])
    return placed, levers, masses, np.cumsum(masses[::-1])[::-1].copy()


@jit
def gravity_matrix_rows(q: np.ndarray, placed: np.ndarray, levers: np.ndarray, masses: np.ndarray,
                        tail_mass: np.ndarray, out: np.ndarray) -> None:
    """out[n] = G(q[n]) (6, 3), joint N m per m/s^2 of gravity in the arm base frame (eq. 8.1).

    q (N, 6) rad; placed (6, 3, 4): each joint's placement in its parent (rotation | translation
    m); levers (6, 3) m: each link's centre of mass in its joint frame; masses (6,) kg; tail_mass
    (6,) kg: the mass of links j..6. Row j of G: -z_j x (S_j - M_j p_j), with z_j and p_j the axis
    and origin of joint j, S_j the sum of m_i c_i over links j..6 and M_j their mass (base frame):
    dV/dq_j for V = -sum_i m_i g . c_i. The chain R_j = R_j-1 P_j Rz(q_j) composed per row."""
    rotation = np.empty((3, 3))
    frame = np.empty((3, 4))
    origins, centres, axes = np.empty((6, 3)), np.empty((6, 3)), np.empty((6, 3))
    x, y = np.empty(3), np.empty(3)
    for n in range(q.shape[0]):
        origin0, origin1, origin2 = 0.0, 0.0, 0.0
        for j in range(6):
            c, s = math.cos(q[n, j]), math.sin(q[n, j])
            if j == 0:
                for r in range(3):
                    for k in range(4):
                        frame[r, k] = placed[0, r, k]
            else:  # R_j-1 (rotation | translation) of joint j's placement
                for r in range(3):
                    for k in range(4):
                        frame[r, k] = (rotation[r, 0] * placed[j, 0, k] + rotation[r, 1] * placed[j, 1, k]
                                       + rotation[r, 2] * placed[j, 2, k])
            for r in range(3):
                x[r] = frame[r, 0] * c + frame[r, 1] * s
                y[r] = frame[r, 1] * c - frame[r, 0] * s
            origin0 += frame[0, 3]
            origin1 += frame[1, 3]
            origin2 += frame[2, 3]
            lx, ly, lz = levers[j, 0], levers[j, 1], levers[j, 2]
            for r in range(3):
                rotation[r, 0], rotation[r, 1], rotation[r, 2] = x[r], y[r], frame[r, 2]
                axes[j, r] = frame[r, 2]
            origins[j, 0], origins[j, 1], origins[j, 2] = origin0, origin1, origin2
            for r in range(3):
                centres[j, r] = origins[j, r] + lx * x[r] + ly * y[r] + lz * frame[r, 2]
        s0, s1, s2 = 0.0, 0.0, 0.0
        for j in range(5, -1, -1):  # S_j: the links' moments summed from the hand down
            s0 += centres[j, 0] * masses[j]
            s1 += centres[j, 1] * masses[j]
            s2 += centres[j, 2] * masses[j]
            a0 = s0 - tail_mass[j] * origins[j, 0]
            a1 = s1 - tail_mass[j] * origins[j, 1]
            a2 = s2 - tail_mass[j] * origins[j, 2]
            z0, z1, z2 = axes[j, 0], axes[j, 1], axes[j, 2]
            out[n, j, 0] = -(z1 * a2 - z2 * a1)
            out[n, j, 1] = -(z2 * a0 - z0 * a2)
            out[n, j, 2] = -(z0 * a1 - z1 * a0)


def compile_ahead() -> None:
    """Compile this module's kernels now (or load them from numba's cache): `make` calls it."""
    gravity_matrix_rows(np.zeros((1, 6)), np.zeros((6, 3, 4)), np.zeros((6, 3)), np.zeros(6), np.zeros(6),
                        np.empty((1, 6, 3)))
