"""The terms a control law is composed of (chapters 5 and 8, Appendix D), with their equations,
and the array types of the package. `law_kernel.law_rows` evaluates them, row by row, in the
order `laws` gives (the one implementation, for the node's `Controller` and for the batch).

Conventions of every term:

- joint order S1..W2; positions rad, velocities rad/s, accelerations rad/s^2, torques joint-side
  N m (the motor-scale gains of Tables 5.1 and 5.2 are multiplied by the gear ratio, 50);
- e = q - q_d, e' = qd - qd_d (eq. 5.13): measured minus desired, so the feedback has a minus sign;
- gravity vectors g are (3,) m/s^2 in the arm base frame (axes of the platform frame, eq. 7.33),
  G(q) the (6, 3) gravity matrix of eq. 8.1 (joint N m per m/s^2), so the gravity torque is G g.

Error feedback (chapter 5), c:
- PD, eq. 5.3 (and the feedback of 5.9, 5.10, 5.17, 8.13): c = -Kp e - Kd e' [N m];
- PID, eq. 5.5: c = -Kp e - Kd e' - Ki int(e) dt, the integral with the anti-windup of eq. 5.6
  (held on a joint whose torque saturated or whose speed |qd| exceeds the zone x rated velocity);
- saturated sliding, eqs. 5.7, 5.8 (and 8.15): c = -K sat(s / phi), s = e' + Lambda e, sat
  clipping at +-1 (Lambda 1/s, phi the boundary layer rad/s, K N m);
- sliding, eq. 5.20 (the feedback of 5.21, 8.14): c = -Kd s;
- linearised PD, eq. 5.12 (Table 5.4): v = qdd_d - Kd e' - Kp e [rad/s^2] (acceleration gains,
  not scaled by the gear), the outer loop of the feedback linearisation (eq. 5.11).

Model feedforward, u = G(q_m) g [+ F(v_m)] [+ inertia] [+ c] (eqs. 5.9, 5.10, 5.14, 5.17, 5.21),
(q_m, v_m) the measurement (q, the filtered qd) or, for Wen-Bayard, the reference (q_d, qd_d):
- F(v_m): the friction table (eq. 3.19);
- linearisation, eqs. 5.11, 5.14: Q(q) v + C(q, qd_m) qd_m (no C+C: without C);
- Wen-Bayard, eq. 5.17: Q(q_d) qdd_d + C(q_d, qd_d) qd_d;
- Slotine-Li, eqs. 5.19-5.21: Q(q) qdd_r + C(q, qd_m) qd_r, qd_r = qd_d - Lambda e,
  qdd_r = qdd_d - Lambda e' (C in its Christoffel form);
each inertia term is the inverse dynamics (eq. 3.9) minus its level-base gravity torque
G(q) (0, 0, -g).

Limits (Appendix D): u clipped at +-the torque limits (rated by default); a joint at or beyond
its angle limit gets the full limit torque back towards its range; PA10_vel's command is qd_d
clipped at the servo's velocity limits (section 5.2.2 footnote 3).

Adaptation errors of the adaptive gravity (chapter 8): PD e' + K_A e with K_A = Kp / Kd (eqs.
8.9, 8.13); saturated sliding sat(s / phi) (eq. 8.15; leaving the boundary layer stops the update
when the law skips saturated cycles, section 8.2.4); sliding s (eqs. 8.11, 8.14).
"""
from __future__ import annotations

import numpy as np
import numpy.typing as npt

Vec = npt.NDArray[np.float64]
Flags = npt.NDArray[np.bool_]
