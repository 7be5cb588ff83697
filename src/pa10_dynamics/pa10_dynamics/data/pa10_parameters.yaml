# Every number of the PA10-6CE model, with its source in Wronka (2010), "Modelling and control of a
# robotic manipulator subject to base disturbances" (the thesis), and ../shared/pa10-reference-data.md.
# SI units; joint-side torques unless a key says "motor". Loaded and checked by PA10Parameters.
format: pa10-parameters/1

joint_names: [S1, S2, E1, E2, W1, W2]          # Table 4.1

gravity: 9.81            # m/s^2, footnote to section 4.3.1 (the Matlab code of App. C.2 uses 9.81585)
gear_ratio: 50.0         # k, section 4.3.3.4: motor torque = joint torque / k

# Standard Denavit-Hartenberg, A_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i), theta_i = offset_i + q_i
# (Table 4.4, distances of Table 4.3).
dh:
  theta_offset_over_pi: [1.0, 0.5, 0.5, 1.0, 1.0, 0.0]
  d: [0.317, 0.0, 0.0, 0.48, 0.0, 0.07]          # m: d1, d4, d6
  a: [0.0, 0.45, 0.0, 0.0, 0.0, 0.0]             # m: a2
  alpha_over_pi: [0.5, 0.0, 0.5, 0.5, 0.5, 0.0]

links:
  mass: [9.29, 12.43, 4.86, 3.08, 2.07, 1.05]    # kg, Table 4.2
  # Centre of mass of link i in DH frame i (Table 4.2, manufacturer data): used for the model.
  com:
    - [0.0, -0.178526, 0.0]
    - [-0.321, -0.03, 0.0]
    - [0.0, 0.0, 0.0484568]
    - [0.0, -0.112231, 0.0]
    - [0.0, 0.0, -0.042]
    - [0.0, 0.0, -0.048]
  # Centres of the geometric link models (Table 4.7), with which eq. 4.4 was computed.
  com_geometric:
    - [0.0, -0.15705, 0.0]
    - [-0.321, -0.03, 0.0]
    - [0.0, 0.0, 0.0484568]
    - [0.0, -0.107195, 0.0]
    - [0.0, 0.0, -0.042]
    - [0.0, 0.0, -0.055]
  # Inertia tensors of eq. 4.4 (kg m^2), in frame i, about the frame-i ORIGIN, standard tensor
  # convention. The model uses I_com = I_origin - m (|c47|^2 E - c47 c47^T) with c47 = com_geometric,
  # placed at com (Table 4.2): one rigid body that honours both tables (reference sheet, Links).
  inertia_origin:
    - [[0.329, 0.0, 0.0], [0.0, 0.0476, 0.0], [0.0, 0.0, 0.313]]
    - [[0.0569, -0.115, 0.0], [-0.115, 1.734, 0.0], [0.0, 0.0, 1.738]]
    - [[0.0485, 0.0, 0.0], [0.0, 0.0471, 0.0], [0.0, 0.0, 0.00817]]
    - [[0.0692, 0.0, 0.0], [0.0, 0.0139, 0.0], [0.0, 0.0, 0.05882]]
    - [[0.0102, 0.0, 0.0], [0.0, 0.0102, 0.0], [0.0, 0.0, 0.00281]]
    - [[0.00459, 0.0, 0.0], [0.0, 0.00459, 0.0], [0.0, 0.0, 0.000719]]

# Reflected motor (rotor + wave generator) inertia k^2 I_m, joint side, kg m^2 (Table 4.9);
# on the diagonal of the inertia matrix only (eq. 3.12).
motor_inertia: [2.5, 2.5, 0.8, 0.06, 0.16, 0.16]

# Rated motor torques, N m MOTOR side: the numerators of Table 4.8. Commands saturate there (App. D).
rated_torque_motor: [4.64, 4.64, 2.0, 0.29, 0.29, 0.29]
# Joint velocity limits of the Matlab model (App. C.2, PA10_RatedVelocity), rad/s.
velocity_limit: [1.64, 1.705, 2.24, 9.63, 9.63, 9.63]
# Rated joint velocities quoted in Table 8.2, rad/s (S1 and S2 were seen to run at 1.8x rated).
rated_velocity: [1.0, 1.0, 2.0, 6.28, 6.28, 6.28]

# Distance rX of the arm base from the platform centre along the platform x axis (eq. 7.33), m.
# ASSUMPTION: the thesis never gives a value; 0.2 m is a plausible mounting-plate offset.
offset_x: 0.2

# Payload on the tool flange (frame 6): none by default. com in frame 6 (m), inertia about the com.
payload:
  mass: 0.0
  com: [0.0, 0.0, 0.0]
  inertia_com: [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]

# Friction look-up table (eq. 3.19), a file next to this one unless an absolute path is given.
friction_table: friction_default.yaml
