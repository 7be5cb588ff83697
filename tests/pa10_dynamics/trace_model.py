"""An independent implementation of the thesis' Lagrange-Euler trace formulation, for checking.

Eqs. 3.10 (inertia matrix), 3.12 (motor inertia), 3.13 (Coriolis and centrifugal), 3.14
(gravity), 7.23 (manipulator on a moving base: PF, the factor-2 PV term, rotated gravity) with
U_ij = d(0A_i)/dq_j and U_ijk = d^2(0A_i)/dq_j dq_k built from the DH matrices and the revolute
differentiating matrix Q_d (eqs. 7.4, 7.5), and the pseudo-inertias
J_i = integral r r^T dm (Appendix B's (-Ixx + Iyy + Izz)/2 form, not eq. 3.10's misprint).

The platform transform A_p and its time derivatives are computed here by the product rule over
the factors Trans(x) Trans(y) Trans(z) Rot(Z, yaw) Rot(Y, pitch) Rot(X, roll) Trans(rX) (eqs. 7.33-7.35),
independently of pa10_dynamics.BaseMotion. Nothing here calls Pinocchio; it is slow (numbers only).
"""
from __future__ import annotations

import numpy as np

Q_D = np.zeros((4, 4))
Q_D[0, 1], Q_D[1, 0] = -1.0, 1.0


def dh(theta, d, a, alpha):
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    return np.array([[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st], [0.0, sa, ca, d], [0.0, 0.0, 0.0, 1.0]])


def pseudo_inertia(mass, com, inertia_com):
    c = np.asarray(com)
    i_origin = inertia_com + mass * (c @ c * np.eye(3) - np.outer(c, c))
    j = np.zeros((4, 4))
    j[:3, :3] = 0.5 * np.trace(i_origin) * np.eye(3) - i_origin
    j[:3, 3] = j[3, :3] = mass * c
    j[3, 3] = mass
    return j


class TraceModel:
    def __init__(self, params):
        self.p = params
        self.links = params.links()
        self.J = [pseudo_inertia(l.mass, l.com, l.inertia_com) for l in self.links]
        self.R = [np.append(l.com, 1.0) for l in self.links]
        self.m = [l.mass for l in self.links]

    def chain(self, q):
        """A[i][j] = iA_j (i <= j), 0..6."""
        single = [dh(self.p.dh_theta_offset[i] + q[i], self.p.dh_d[i], self.p.dh_a[i], self.p.dh_alpha[i]) for i in range(6)]
        a = [[None] * 7 for _ in range(7)]
        for i in range(7):
            a[i][i] = np.eye(4)
            for j in range(i + 1, 7):
                a[i][j] = a[i][j - 1] @ single[j - 1]
        return a

    def derivatives(self, q):
        """U[i][j] (links i = 1..6, joints j = 1..6) and U3[i][j][k]."""
        a = self.chain(q)
        u = [[np.zeros((4, 4)) for _ in range(7)] for _ in range(7)]
        u3 = [[[np.zeros((4, 4)) for _ in range(7)] for _ in range(7)] for _ in range(7)]
        for i in range(1, 7):
            for j in range(1, i + 1):
                u[i][j] = a[0][j - 1] @ Q_D @ a[j - 1][i]
                for k in range(1, i + 1):
                    lo, hi = min(j, k), max(j, k)
                    u3[i][j][k] = a[0][lo - 1] @ Q_D @ a[lo - 1][hi - 1] @ Q_D @ a[hi - 1][i]
        return a, u, u3

    def torques(self, q, qd, qdd, a_p=np.eye(4), da_p=np.zeros((4, 4)), dda_p=np.zeros((4, 4)),
                g_world=(0.0, 0.0, -9.81), motor=True):
        """u of eq. 7.23 (+ Q_M qdd of eq. 7.32 when motor): dict of the separate terms and the total."""
        a, u, u3 = self.derivatives(q)
        g = np.append(np.asarray(g_world, dtype=float), 0.0)
        mass = np.zeros((6, 6))
        cor, grav, pf, pv = np.zeros(6), np.zeros(6), np.zeros(6), np.zeros(6)
        for i in range(1, 7):
            for j in range(i, 7):
                jj = self.J[j - 1]
                pf[i - 1] += np.trace(dda_p @ a[0][j] @ jj @ u[j][i].T @ a_p.T)
                grav[i - 1] -= self.m[j - 1] * g @ a_p @ u[j][i] @ self.R[j - 1]
                for r in range(1, j + 1):
                    mass[i - 1, r - 1] += np.trace(u[j][r] @ jj @ u[j][i].T)
                    pv[i - 1] += 2.0 * np.trace(da_p @ u[j][r] @ jj @ u[j][i].T @ a_p.T) * qd[r - 1]
                    for s in range(1, j + 1):
                        cor[i - 1] += np.trace(u3[j][r][s] @ jj @ u[j][i].T) * qd[r - 1] * qd[s - 1]
        if motor:
            mass += np.diag(self.p.motor_inertia)
        total = pf + pv + mass @ qdd + cor + grav
        return {"mass": mass, "coriolis": cor, "gravity": grav, "pf": pf, "pv": pv, "total": total}


def _rot(axis, angle):
    c, s = np.cos(angle), np.sin(angle)
    x, y, z = axis
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    m = np.eye(4)
    m[:3, :3] = np.eye(3) + s * k + (1.0 - c) * k @ k
    return m


def _factors(pose, offset_x):
    """The factors of A_p, each (matrix, first derivative, second derivative) in its own variable."""
    out = []
    for axis in range(3):
        t = np.eye(4)
        t[axis, 3] = pose[axis]
        d = np.zeros((4, 4))
        d[axis, 3] = 1.0
        out.append((t, d, np.zeros((4, 4))))
    for axis, angle in ((2, pose[5]), (1, pose[4]), (0, pose[3])):  # Rz(yaw) Ry(pitch) Rx(roll)
        e = np.zeros(3)
        e[axis] = 1.0
        k = np.zeros((4, 4))
        k[:3, :3] = np.array([[0.0, -e[2], e[1]], [e[2], 0.0, -e[0]], [-e[1], e[0], 0.0]])
        r = _rot(e, angle)
        out.append((r, r @ k, r @ k @ k))
    offset = np.eye(4)
    offset[0, 3] = offset_x
    return out, offset


def platform_transform(pose, rate, acc, offset_x):
    """A_p, dA_p/dt, d2A_p/dt2 for pose = (x, y, z, roll, pitch, yaw) and its derivatives (eq. 7.35)."""
    factors, offset = _factors(pose, offset_x)
    # variable of each factor, in factor order: x, y, z, yaw, pitch, roll
    order = [0, 1, 2, 5, 4, 3]
    s_dot = [rate[i] for i in order]
    s_ddot = [acc[i] for i in order]

    def product(replace):
        m = np.eye(4)
        for index, (value, first, second) in enumerate(factors):
            times = replace.count(index)
            m = m @ (value if times == 0 else first if times == 1 else second)
        return m @ offset

    a_p = product([])
    da_p = sum(product([i]) * s_dot[i] for i in range(6))
    dda_p = sum(product([i]) * s_ddot[i] for i in range(6))
    for i in range(6):
        for j in range(6):
            dda_p = dda_p + product([i, j]) * s_dot[i] * s_dot[j]
    return a_p, da_p, dda_p
