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


def kernel_array(value: Any, dtype: Any = np.float64) -> np.ndarray:
    """``value`` as a C-contiguous, writable array of ``dtype``, copied only when it is not one
    already: numba compiles a kernel once per argument type, and a read-only array (a frozen
    ``BaseMotion``'s) or a strided view is another type (another ~5 s compilation, uncached)."""
    if (type(value) is np.ndarray and value.dtype == dtype and value.flags.c_contiguous
            and value.flags.writeable):
        return value
    return np.array(value, dtype=dtype, order="C")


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


@jit
def segment_of(breakpoints: np.ndarray, last: int, x: float) -> int:
    """The segment k of a piecewise-linear table holding x: [v_k, v_k+1] with v = ``breakpoints``
    (ascending), the two end segments extended beyond the ends (``bisect_right(v, x, 1, last) - 1``,
    as ``FrictionTable.evaluate``; a NaN x gives the last segment, and so a NaN value)."""
    lo, hi = 1, last
    while lo < hi:
        mid = (lo + hi) // 2
        if x < breakpoints[mid]:
            hi = mid
        else:
            lo = mid + 1
    return lo - 1


def arm_arrays(pin_model: Any, gravity: float) -> tuple[np.ndarray, ...]:
    """The rigid-body parameters of a 6-joint Pinocchio arm as one run's rows of the arguments of
    ``rigid_body_terms_rows`` (shapes with a leading 1): placement rotations (1, 6, 3, 3) and
    translations (1, 6, 3) m, link masses (1, 6) kg, centres of mass (1, 6, 3) m in the joint
    frames, rotational inertias about the centres of mass (1, 6, 3, 3) kg m^2, the armature Q_M
    (1, 6) kg m^2 and gravity (1,) m/s^2."""
    joints = range(1, pin_model.njoints)
    placements = [pin_model.jointPlacements[k] for k in joints]
    bodies = [pin_model.inertias[k] for k in joints]
    return (np.array([[p.rotation for p in placements]]), np.array([[p.translation for p in placements]]),
            np.array([[b.mass for b in bodies]]), np.array([[b.lever for b in bodies]]),
            np.array([[b.inertia for b in bodies]]), np.array([pin_model.armature]), np.array([float(gravity)]))


@jit
def _link_frames(q: np.ndarray, p: int, placement_r: np.ndarray, placement_p: np.ndarray, masses: np.ndarray,
                 levers: np.ndarray, inertias_com: np.ndarray, r: np.ndarray, o: np.ndarray, z: np.ndarray,
                 s_lin: np.ndarray, com: np.ndarray, hm: np.ndarray, ibar: np.ndarray, a: np.ndarray,
                 tmp: np.ndarray) -> None:
    """The forward kinematics of one state q (6,) rad of arm ``p``, in the arm base frame 0: the
    joint frames' rotations r (6, 3, 3) and origins o (6, 3) m, the joint axes z (6, 3) and the
    linear parts s_lin = o x z of their spatial axes; each link's centre of mass com (6, 3) m,
    first moment hm = m c (6, 3) kg m and rotational inertia about 0, ibar (6, 3, 3) kg m^2.
    a, tmp: (3, 3) work arrays."""
    for k in range(6):
        c, s = math.cos(q[k]), math.sin(q[k])
        for i in range(3):
            if k == 0:
                for j in range(3):
                    a[i, j] = placement_r[p, 0, i, j]
                o[0, i] = placement_p[p, 0, i]
            else:
                for j in range(3):
                    a[i, j] = (r[k - 1, i, 0] * placement_r[p, k, 0, j] + r[k - 1, i, 1] * placement_r[p, k, 1, j]
                               + r[k - 1, i, 2] * placement_r[p, k, 2, j])
                o[k, i] = o[k - 1, i] + (r[k - 1, i, 0] * placement_p[p, k, 0] + r[k - 1, i, 1]
                                         * placement_p[p, k, 1] + r[k - 1, i, 2] * placement_p[p, k, 2])
        for i in range(3):
            r[k, i, 0] = a[i, 0] * c + a[i, 1] * s
            r[k, i, 1] = a[i, 1] * c - a[i, 0] * s
            r[k, i, 2] = a[i, 2]
            z[k, i] = a[i, 2]
        s_lin[k, 0] = o[k, 1] * z[k, 2] - o[k, 2] * z[k, 1]
        s_lin[k, 1] = o[k, 2] * z[k, 0] - o[k, 0] * z[k, 2]
        s_lin[k, 2] = o[k, 0] * z[k, 1] - o[k, 1] * z[k, 0]
        # the link's inertia in frame 0: mass, first moment h = m c, rotational inertia at 0
        mass = masses[p, k]
        for i in range(3):
            com[k, i] = o[k, i] + (r[k, i, 0] * levers[p, k, 0] + r[k, i, 1] * levers[p, k, 1]
                                   + r[k, i, 2] * levers[p, k, 2])
            hm[k, i] = mass * com[k, i]
        for i in range(3):
            for j in range(3):
                tmp[i, j] = (r[k, i, 0] * inertias_com[p, k, 0, j] + r[k, i, 1] * inertias_com[p, k, 1, j]
                             + r[k, i, 2] * inertias_com[p, k, 2, j])
        square = mass * (com[k, 0] * com[k, 0] + com[k, 1] * com[k, 1] + com[k, 2] * com[k, 2])
        for i in range(3):
            for j in range(3):
                ibar[k, i, j] = (tmp[i, 0] * r[k, j, 0] + tmp[i, 1] * r[k, j, 1] + tmp[i, 2] * r[k, j, 2]
                                 - mass * (com[k, i] * com[k, j]))
            ibar[k, i, i] += square


@jit
def _link_forces(qd: np.ndarray, qdd: np.ndarray, p: int, masses: np.ndarray, z: np.ndarray, s_lin: np.ndarray,
                 hm: np.ndarray, ibar: np.ndarray, v_lin: np.ndarray, v_ang: np.ndarray, ac_lin: np.ndarray,
                 ac_ang: np.ndarray, f_lin: np.ndarray, f_ang: np.ndarray) -> None:
    """RNEA's forward pass at one state (qd, qdd (6,) rad/s, rad/s^2) of the frames of
    ``_link_frames``: from the base's twist (v_lin, v_ang) and acceleration (ac_lin, ac_ang), both
    updated in place link by link (v_k = v_k-1 + S_k qd_k, a_k = a_k-1 + v_k x S_k qd_k + S_k
    qdd_k), each link's spatial force f_k = I_k a_k + v_k x* I_k v_k (f_lin, f_ang (6, 3))."""
    for k in range(6):
        w = qd[k]
        jl0, jl1, jl2 = s_lin[k, 0] * w, s_lin[k, 1] * w, s_lin[k, 2] * w
        ja0, ja1, ja2 = z[k, 0] * w, z[k, 1] * w, z[k, 2] * w
        v_lin[0] += jl0
        v_lin[1] += jl1
        v_lin[2] += jl2
        v_ang[0] += ja0
        v_ang[1] += ja1
        v_ang[2] += ja2
        # v_k x S_k qd_k = (w x l + v x a, w x a)
        ac_lin[0] += (v_ang[1] * jl2 - v_ang[2] * jl1) + (v_lin[1] * ja2 - v_lin[2] * ja1)
        ac_lin[1] += (v_ang[2] * jl0 - v_ang[0] * jl2) + (v_lin[2] * ja0 - v_lin[0] * ja2)
        ac_lin[2] += (v_ang[0] * jl1 - v_ang[1] * jl0) + (v_lin[0] * ja1 - v_lin[1] * ja0)
        ac_ang[0] += v_ang[1] * ja2 - v_ang[2] * ja1
        ac_ang[1] += v_ang[2] * ja0 - v_ang[0] * ja2
        ac_ang[2] += v_ang[0] * ja1 - v_ang[1] * ja0
        w = qdd[k]
        for i in range(3):
            ac_lin[i] += s_lin[k, i] * w
            ac_ang[i] += z[k, i] * w
        mass = masses[p, k]
        h0, h1, h2 = hm[k, 0], hm[k, 1], hm[k, 2]
        # I v = (m v - h x w, Ibar w + h x v); f = I a + v x* (I v)
        pl0 = mass * v_lin[0] - (h1 * v_ang[2] - h2 * v_ang[1])
        pl1 = mass * v_lin[1] - (h2 * v_ang[0] - h0 * v_ang[2])
        pl2 = mass * v_lin[2] - (h0 * v_ang[1] - h1 * v_ang[0])
        pa0 = (ibar[k, 0, 0] * v_ang[0] + ibar[k, 0, 1] * v_ang[1] + ibar[k, 0, 2] * v_ang[2]
               + (h1 * v_lin[2] - h2 * v_lin[1]))
        pa1 = (ibar[k, 1, 0] * v_ang[0] + ibar[k, 1, 1] * v_ang[1] + ibar[k, 1, 2] * v_ang[2]
               + (h2 * v_lin[0] - h0 * v_lin[2]))
        pa2 = (ibar[k, 2, 0] * v_ang[0] + ibar[k, 2, 1] * v_ang[1] + ibar[k, 2, 2] * v_ang[2]
               + (h0 * v_lin[1] - h1 * v_lin[0]))
        f_lin[k, 0] = mass * ac_lin[0] - (h1 * ac_ang[2] - h2 * ac_ang[1]) + (v_ang[1] * pl2 - v_ang[2] * pl1)
        f_lin[k, 1] = mass * ac_lin[1] - (h2 * ac_ang[0] - h0 * ac_ang[2]) + (v_ang[2] * pl0 - v_ang[0] * pl2)
        f_lin[k, 2] = mass * ac_lin[2] - (h0 * ac_ang[1] - h1 * ac_ang[0]) + (v_ang[0] * pl1 - v_ang[1] * pl0)
        f_ang[k, 0] = (ibar[k, 0, 0] * ac_ang[0] + ibar[k, 0, 1] * ac_ang[1] + ibar[k, 0, 2] * ac_ang[2]
                       + (h1 * ac_lin[2] - h2 * ac_lin[1]) + (v_ang[1] * pa2 - v_ang[2] * pa1)
                       + (v_lin[1] * pl2 - v_lin[2] * pl1))
        f_ang[k, 1] = (ibar[k, 1, 0] * ac_ang[0] + ibar[k, 1, 1] * ac_ang[1] + ibar[k, 1, 2] * ac_ang[2]
                       + (h2 * ac_lin[0] - h0 * ac_lin[2]) + (v_ang[2] * pa0 - v_ang[0] * pa2)
                       + (v_lin[2] * pl0 - v_lin[0] * pl2))
        f_ang[k, 2] = (ibar[k, 2, 0] * ac_ang[0] + ibar[k, 2, 1] * ac_ang[1] + ibar[k, 2, 2] * ac_ang[2]
                       + (h0 * ac_lin[1] - h1 * ac_lin[0]) + (v_ang[0] * pa1 - v_ang[1] * pa0)
                       + (v_lin[0] * pl1 - v_lin[1] * pl0))


@jit
def _joint_torques(s_lin: np.ndarray, z: np.ndarray, f_lin: np.ndarray, f_ang: np.ndarray, out: np.ndarray) -> None:
    """RNEA's backward pass: out[k] (6,) N m = S_k . (sum of the links' forces f_i, i >= k), S_k the
    spatial axis (s_lin, z) of joint k and f the forces of ``_link_forces`` (frame 0)."""
    tl0 = tl1 = tl2 = ta0 = ta1 = ta2 = 0.0
    for k in range(5, -1, -1):
        tl0 += f_lin[k, 0]
        tl1 += f_lin[k, 1]
        tl2 += f_lin[k, 2]
        ta0 += f_ang[k, 0]
        ta1 += f_ang[k, 1]
        ta2 += f_ang[k, 2]
        out[k] = (s_lin[k, 0] * tl0 + s_lin[k, 1] * tl1 + s_lin[k, 2] * tl2) + (z[k, 0] * ta0 + z[k, 1] * ta1
                                                                              + z[k, 2] * ta2)


@jit
def rigid_body_terms_rows(q: np.ndarray, qd: np.ndarray, which: np.ndarray, moving: np.ndarray,
                          rotation: np.ndarray, ff_velocity: np.ndarray, ff_acceleration: np.ndarray,
                          arm: tuple[np.ndarray, ...], bias: np.ndarray, inertia: np.ndarray) -> None:
    """bias[m] (6,) N m = PF + PV qd + C qd + g_p and inertia[m] (6, 6) kg m^2 = Q(q) + Q_M of
    eq. 7.32 (every term on) for the rows m of q, qd (M, 6): one RNEA at qdd = 0 and one CRBA, per
    row, in the arm base frame 0 as spatial (Plucker) vectors at its origin (linear, angular):

        R_k = R_k-1 P_k Rz(q_k), o_k = o_k-1 + R_k-1 p_k, S_k = (o_k x z_k, z_k)
        v_k = v_0 + sum_{i<=k} S_i qd_i,   a_k = a_0 + sum_{i<=k} v_i x S_i qd_i
        f_k = I_k a_k + v_k x* I_k v_k,    bias_i = S_i . sum_{k>=i} f_k
        M_ij = S_i . (sum_{k>=max(i,j)} I_k) S_max(i,j) + Q_M,i delta_ij

    Row m uses arm parameters ``which[m]`` of ``arm`` (``arm_arrays``, stacked). Its base: when
    ``moving[m]``, v_0 = ff_velocity[m] (the body twist in frame 0) and a_0 = ff_acceleration[m]
    with gravity as the base accelerating upwards, a_0,lin += g R[m]^T e_z (rotation (M, 3, 3) of
    frame 0 in the world: ``BaseMotion``); else the fixed level base, v_0 = 0, a_0 = (0, 0, g, 0,
    0, 0). What ``PA10Model.rigid_body_terms`` gets from Pinocchio's rnea and crba, to rounding
    (tests/pa10_dynamics/test_compiled.py: 1e-12)."""
    placement_r, placement_p, masses, levers, inertias_com, armature, gravity = arm
    r = np.empty((6, 3, 3))
    o, z, s_lin, com, hm = np.empty((6, 3)), np.empty((6, 3)), np.empty((6, 3)), np.empty((6, 3)), np.empty((6, 3))
    ibar = np.empty((6, 3, 3))
    a = np.empty((3, 3))
    tmp, ic = np.empty((3, 3)), np.empty((3, 3))
    f_lin, f_ang = np.empty((6, 3)), np.empty((6, 3))
    g_lin, g_ang = np.empty((6, 3)), np.empty((6, 3))
    v_lin, v_ang, ac_lin, ac_ang = np.empty(3), np.empty(3), np.empty(3), np.empty(3)
    zero = np.zeros(6)
    for m in range(q.shape[0]):
        p = which[m]
        g = gravity[p]
        if moving[m]:
            for i in range(3):
                v_lin[i], v_ang[i] = ff_velocity[m, i], ff_velocity[m, 3 + i]
                ac_lin[i] = ff_acceleration[m, i] + g * rotation[m, 2, i]
                ac_ang[i] = ff_acceleration[m, 3 + i]
        else:
            for i in range(3):
                v_lin[i] = v_ang[i] = ac_lin[i] = ac_ang[i] = 0.0
            ac_lin[2] = g
        _link_frames(q[m], p, placement_r, placement_p, masses, levers, inertias_com, r, o, z, s_lin, com, hm, ibar,
                     a, tmp)
        # RNEA at qdd = 0, forward: velocities and accelerations; the links' forces
        _link_forces(qd[m], zero, p, masses, z, s_lin, hm, ibar, v_lin, v_ang, ac_lin, ac_ang, f_lin, f_ang)
        # backward: bias_i = S_i . (sum of the forces of links i..6); then the composite inertias
        _joint_torques(s_lin, z, f_lin, f_ang, bias[m])
        mc = hc0 = hc1 = hc2 = 0.0
        ic[:, :] = 0.0
        for k in range(5, -1, -1):
            mc += masses[p, k]
            hc0 += hm[k, 0]
            hc1 += hm[k, 1]
            hc2 += hm[k, 2]
            for i in range(3):
                for j in range(3):
                    ic[i, j] += ibar[k, i, j]
            # F_k = Ic_k S_k = (mc s_lin - hc x z, ic z + hc x s_lin)
            g_lin[k, 0] = mc * s_lin[k, 0] - (hc1 * z[k, 2] - hc2 * z[k, 1])
            g_lin[k, 1] = mc * s_lin[k, 1] - (hc2 * z[k, 0] - hc0 * z[k, 2])
            g_lin[k, 2] = mc * s_lin[k, 2] - (hc0 * z[k, 1] - hc1 * z[k, 0])
            for i in range(3):
                g_ang[k, i] = ic[i, 0] * z[k, 0] + ic[i, 1] * z[k, 1] + ic[i, 2] * z[k, 2]
            g_ang[k, 0] += hc1 * s_lin[k, 2] - hc2 * s_lin[k, 1]
            g_ang[k, 1] += hc2 * s_lin[k, 0] - hc0 * s_lin[k, 2]
            g_ang[k, 2] += hc0 * s_lin[k, 1] - hc1 * s_lin[k, 0]
        for i in range(6):
            for j in range(i, 6):  # M_ij = S_i . F_j for i <= j, symmetric
                value = (s_lin[i, 0] * g_lin[j, 0] + s_lin[i, 1] * g_lin[j, 1] + s_lin[i, 2] * g_lin[j, 2]
                         + z[i, 0] * g_ang[j, 0] + z[i, 1] * g_ang[j, 1] + z[i, 2] * g_ang[j, 2])
                inertia[m, i, j] = value
                inertia[m, j, i] = value
            inertia[m, i, i] += armature[p, i]


@jit
def rnea_work() -> tuple[np.ndarray, ...]:
    """The work arrays of ``inverse_dynamics_row``, allocated once per kernel call."""
    return (np.empty((6, 3, 3)), np.empty((6, 3)), np.empty((6, 3)), np.empty((6, 3)), np.empty((6, 3)),
            np.empty((6, 3)), np.empty((6, 3, 3)), np.empty((3, 3)), np.empty((3, 3)), np.empty((6, 3)),
            np.empty((6, 3)), np.empty(3), np.empty(3), np.empty(3), np.empty(3))


@jit
def inverse_dynamics_row(q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, arm: tuple[np.ndarray, ...], p: int,
                         gravity_z: float, work: tuple[np.ndarray, ...], out: np.ndarray) -> None:
    """out (6,) N m = Q(q) qdd + C(q, qd) qd + G(q) (0, 0, -gravity_z) + Q_M qdd on the fixed
    level base (eq. 3.9 without friction): RNEA with the base accelerating upwards at gravity_z
    m/s^2 (0: no gravity), what Pinocchio's rnea gives for arm ``p`` of ``arm``
    (``arm_arrays``) with that gravity, to rounding. q, qd, qdd (6,) rad, rad/s, rad/s^2;
    ``work`` from ``rnea_work``."""
    placement_r, placement_p, masses, levers, inertias_com, armature, _ = arm
    r, o, z, s_lin, com, hm, ibar, a, tmp, f_lin, f_ang, v_lin, v_ang, ac_lin, ac_ang = work
    _link_frames(q, p, placement_r, placement_p, masses, levers, inertias_com, r, o, z, s_lin, com, hm, ibar, a, tmp)
    for i in range(3):
        v_lin[i] = v_ang[i] = ac_lin[i] = ac_ang[i] = 0.0
    ac_lin[2] = gravity_z
    _link_forces(qd, qdd, p, masses, z, s_lin, hm, ibar, v_lin, v_ang, ac_lin, ac_ang, f_lin, f_ang)
    _joint_torques(s_lin, z, f_lin, f_ang, out)
    for k in range(6):
        out[k] = out[k] + armature[p, k] * qdd[k]


@jit
def inverse_dynamics_rows(q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, arm: tuple[np.ndarray, ...],
                          gravity_z: float, out: np.ndarray) -> None:
    """``inverse_dynamics_row`` of arm 0 for each row of q, qd, qdd (N, 6) into out (N, 6)."""
    work = rnea_work()
    for m in range(q.shape[0]):
        inverse_dynamics_row(q[m], qd[m], qdd[m], arm, 0, gravity_z, work, out[m])


def compile_ahead() -> None:
    """Compile this module's kernels now (or load them from numba's cache) for the argument types
    the plant and the laws pass (``kernel_array``'s): `make` calls it, so that no node or test
    compiles (~5 s per kernel) inside a start-up timeout."""
    gravity_matrix_rows(np.zeros((1, 6)), np.zeros((6, 3, 4)), np.zeros((6, 3)), np.zeros(6), np.zeros(6),
                        np.empty((1, 6, 3)))
    eye = np.tile(np.eye(3), (1, 6, 1, 1))
    arm = (eye, np.zeros((1, 6, 3)), np.ones((1, 6)), np.zeros((1, 6, 3)), eye.copy(), np.zeros((1, 6)), np.ones(1))
    rigid_body_terms_rows(np.zeros((1, 6)), np.zeros((1, 6)), np.zeros(1, dtype=np.int64), np.ones(1, dtype=np.bool_),
                          np.eye(3)[None].copy(), np.zeros((1, 6)), np.zeros((1, 6)), arm, np.empty((1, 6)),
                          np.empty((1, 6, 6)))
    inverse_dynamics_rows(np.zeros((1, 6)), np.zeros((1, 6)), np.zeros((1, 6)), arm, 9.81, np.empty((1, 6)))
