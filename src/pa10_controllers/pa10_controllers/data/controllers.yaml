# Every number the pa10_controllers package uses, with its source in Wronka (2010).
# Arm numbers (rated torques, rated velocities, velocity limits, gear ratio, g) are NOT here:
# they are read from pa10_dynamics.PA10Parameters (one source of truth).
# Joint order: S1, S2, E1, E2, W1, W2.

control_period_s: 0.002          # 500 Hz control loop (section 5.2); dt of the first cycle after reset

# Table 5.1, PID gains, MOTOR torque scale (N m at the motor = joint N m / gear ratio 50).
# The library multiplies them by the gear ratio of pa10_dynamics (x50) to work at the joint.
pid:
  kp_motor: [61.30, 92.00, 33.00, 7.780, 17.50, 7.875]   # N m / rad (motor)
  ki_motor: [9.00, 11.0, 6.00, 3.00, 7.00, 4.00]         # N m / (rad s) (motor)
  kd_motor: [7.67, 9.20, 2.00, 0.36, 0.35, 0.35]         # N m s / rad (motor)
  anti_windup: true               # eqs. 5.5-5.6: integrate only while the joint is not saturated
  # eq. 5.6 / Appendix D: the integrator stops when |qd_i| > zone * rated velocity_i
  # (PA10_RatedVelocityZone * PA10_RatedVelocity). The zone factor's value is not printed in
  # the thesis; 1.0 (the rated velocity itself, as eq. 5.6 words it) is the default.
  antiwindup_velocity_zone: 1.0

# Table 5.2, sliding controllers, MOTOR torque scale.
sliding:
  lambda_per_s: [8.00, 10.0, 10.0, 50.0, 50.0, 22.5]     # Lambda, 1/s (eqs. 5.7, 5.19)
  phi_radps: [0.6, 0.5, 0.6, 1.8, 0.8, 0.8]              # boundary layer phi, rad/s (eq. 5.8)
  k_motor: [4.60, 4.60, 1.98, 0.28, 0.28, 0.28]          # K, N m (motor) (eq. 5.8)

# Table 5.4, feedback-linearisation outer loop (acceleration units, not scaled by the gear).
linearisation:
  kp_per_s2: [500.0, 1600.0, 1500.0, 2000.0, 3000.0, 3000.0]   # 1/s^2 (eq. 5.12)
  kd_per_s: [40.0, 40.0, 35.0, 45.0, 75.0, 75.0]               # 1/s (eq. 5.12)

# Sections 8.2.2-8.2.4, 8.3.1, Appendix D: adaptive gravity estimate (arm base frame).
adaptive_gravity:
  gain_motor: [6400.0, 6400.0, 6400.0]   # Gamma per axis, motor scale (8.3.1); applied to G(q)/50
  start_mps2: null                       # null = (0, 0, -g), g from pa10_dynamics (8.3.1)
  # the deliberately wrong start of length |g| used to show convergence (Figs. 8.10-8.13)
  wrong_start_example_mps2: [5.66, -5.66, -5.66]
  skip_when_saturated: true              # section 8.2.4: no update in a cycle that saturated

# Appendix D: filter of the measured velocity used for the MODEL terms only; the error
# feedback always uses the raw velocity. type: none | mean | median | mean_median
# (case 0/1/2 of the C code; anything else = raw). The thesis does not print the length or the
# type it ran with: the default is the C code's `default:` branch (raw velocity).
velocity_filter:
  type: none
  length: 1                      # samples, 1..20 (the C code's temp_buf[20])

# Appendix D "angle limit control": at or beyond a position limit the joint gets the full
# rated torque pushing it back. The limit values are not printed in the thesis; the defaults
# are the PA10-6CE manufacturer's joint ranges (assumption): S1 +-177, S2 +-94, E1 +-174,
# E2 +-255, W1 +-165, W2 +-255 deg.
pushback:
  enabled: true
  upper_rad: [3.0892, 1.6406, 3.0369, 4.4506, 2.8798, 4.4506]
  lower_rad: [-3.0892, -1.6406, -3.0369, -4.4506, -2.8798, -4.4506]

# PA10_vel (section 5.2.2 footnote 3, Appendix D): the command is the desired velocity, clipped
# at velocity_limit_scale x the rated velocities of pa10_dynamics (the servo's "tighter internal
# velocity limits", section 5.3); the torque is zero (pT = 0). The servo's own velocity loop is
# emulated by the plant (pa10_sim), not here.
pa10_vel:
  velocity_limit_scale: 1.0

# Reference trajectories, eqs. 5.24-5.28, Table 5.3.
trajectories:
  range_rad: [-1.0, -0.7, 0.7, -1.2, -1.0, 1.2]          # R_i
  period_s: [5.0, 4.5, 4.0, 4.2, 3.0, 4.1]               # omega_i = 2 pi / period_i
  delay_s: [2.0, 2.1, 2.2, 2.3, 2.4, 2.5]                # Delta_i
  asinestep_joint: E1            # section 5.2.2 analyses joint E1 (footnote 5)
  # Gentle start (project choice, not thesis): the equations run on a warped clock tau(t),
  # tau' = b(t/T) the quintic 10 s^3 - 15 s^4 + 6 s^5 over T = ramp_time_s, so q_d, its velocity
  # and acceleration start at rest (no torque step at t = 0), |qd_d| never exceeds the
  # equations' peaks (Table 8.2) and qdd_d stays within ~5 % of R omega^2; from T on the
  # reference is eqs. 5.24-5.28 delayed by T/2 (steps at Delta_i + T/2). 0 disables it (tau = t,
  # the pure equations). See pa10_controllers/trajectories.py.
  ramp_time_s: 1.0

# Law switching: the outgoing and incoming laws both run for blend_time_s and their torques are
# blended linearly, so a switch never steps the command (project choice; the C code switches
# instantly). 0 = instant switch.
switching:
  blend_time_s: 0.05
