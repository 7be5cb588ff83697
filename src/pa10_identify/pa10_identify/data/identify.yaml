# pa10_identify: identification (issue 6, `pa10 identify`): every number of the friction,
# motor-inertia and open-loop-check experiments. Thesis: Wronka (2010) sections 4.3.2, 4.3.3.4,
# 4.3.4 and Table 4.8; reference sheet ../shared/pa10-reference-data.md ("Friction").
# Arm numbers (rated torques, gear ratio, rated velocities) are NOT here: they are read through
# pa10_dynamics.PA10Parameters. GUESS = not in the thesis, a documented assumption.

friction:
  # 4.3.2 footnote 3: +-[0.01:0.005:0.095, 0.10:0.01:0.19, 0.20:0.05:0.95] rad/s for every joint,
  # then a joint-specific high range. Each entry is [first, last, step] (inclusive).
  grid_common_rad_s: [[0.01, 0.095, 0.005], [0.10, 0.19, 0.01], [0.20, 0.95, 0.05]]
  grid_high_rad_s:
    S1: [1.00, 1.50, 0.10]
    S2: [1.00, 1.50, 0.10]
    E1: [1.00, 2.40, 0.10]
    E2: [1.00, 5.60, 0.20]
    W1: [1.00, 4.60, 0.20]
    W2: [1.00, 5.60, 0.20]
  # 4.3.2 step 1: a warm-up of 10 minutes along a sinusoid across the joint's range.
  warmup_s: 600.0
  warmup_period_s: 20.0            # GUESS: period of that sinusoid (the thesis gives none)
  # 4.3.2 step 4: discard a run whose mean velocity misses the command by more than this.
  velocity_tolerance_rad_s: 0.05
  # 4.3.2 step 5 (eq. 4.3): moving average of length 2n + 1 = N / 40.
  filter_length_fraction: 0.025
  # 4.3.2 step 6: discard the first and last 10 % of the smoothed samples.
  trim_fraction: 0.1
  # Footnote 4: "over the available range ... limited due to safety reasons". GUESS: the posture
  # is the upright arm (q = 0), where the gravity torque of every joint is (close to) an odd
  # function of that joint's angle, and the windows are centred on it, so a gravity modelling
  # error averages out over a centred constant-velocity run (step 8's stated intent).
  posture_rad: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
  safe_window_rad:
    S1: [-1.0, 1.0]
    S2: [-0.5, 0.5]
    E1: [-1.0, 1.0]
    E2: [-1.5, 1.5]
    W1: [-1.2, 1.2]
    W2: [-1.5, 1.5]
  # GUESS: the velocity command returns to 0 this long (times |v|) before the end of the window,
  # so the joint stops inside it (the servo loop stops W2 from 5.6 rad/s within ~60 ms).
  brake_time_s: 0.1
  # GUESS: moves between runs (not recorded): velocity-mode P control on the angle.
  positioning_speed_rad_s: 0.3
  positioning_gain_per_s: 5.0
  positioning_tolerance_rad: 0.002
  positioning_timeout_s: 30.0
  # GUESS: recorded at rest before the command and after it returns to 0.
  rest_before_s: 0.1
  rest_after_s: 0.3
  # 4.3.2 step 3, "only the part of motion where velocity was constant": the velocity smoothed
  # over smoothing_s lies within max(band_abs, band_rel |plateau|) of its plateau (the median
  # over the second half of the commanded phase), from the first entry to the last exit of that band; the part
  # must last min_duration_s and show no trend beyond the band over its length (a ramp is not
  # a constant velocity). GUESS: the 3.1e-3 rad/s velocity noise of the simulated encoder
  # averages to 4e-4 over 50 ms, far inside 5e-3.
  constant_velocity:
    smoothing_s: 0.05
    band_abs_rad_s: 0.005
    band_rel: 0.05
    min_duration_s: 0.2

motor_inertia:
  # Table 4.8: step torque tau_1 = rated motor torque / denominator (S1 S2 E1 E2 W1 W2).
  step_denominators: [10.0, 8.57, 8.33, 5.00, 2.31, 6.00]
  # 4.3.3.4 footnote 7: gravity compensation (eq. 4.6) for the joints affected by gravity
  # (4.3.1: S1 and W2 never are; E2 is free of it in the upright posture).
  gravity_compensated: [S2, E1, W1]
  # 4.3.3.4: "grouped into four classes (S1, S2), (E1), (E2) and (W1, W2)".
  classes: [[S1, S2], [E1], [E2], [W1, W2]]
  # GUESS (the figures' time axes are not in the text): the step is on over [t0, t1), the run
  # lasts duration_s (the joint coasts to rest under friction after t1).
  step_on_s: 0.2
  step_off_s: 1.2
  duration_s: 2.0
  posture_rad: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]   # GUESS: upright arm, as for the friction runs
  # Search interval of the fitted k^2 I_m [kg m^2] as multiples of the Table 4.9 value of the
  # class (pa10_dynamics data file), and the fit's relative tolerance.
  search_scale: [0.05, 5.0]
  relative_tolerance: 1.0e-3
  # Sub-steps of one 2 ms sample in the simulation of eq. 4.5 (the plant's own count, App. C.1).
  substeps: 4

check:
  # Table 4.8 / eq. 4.7: u_i = tau_s,i sin(omega_i t), tau_s in N m MOTOR scale (x gear ratio for
  # the joint), omega_i = 2 pi / period_i. tau_s = 0 for S2, E1, W1: those joints are held.
  sine_amplitude_motor_nm: [0.55, 0.0, 0.0, 0.08, 0.0, 0.08]
  sine_period_s: [5.0, 4.5, 4.0, 4.2, 3.0, 4.1]
  duration_s: 10.0                 # GUESS: about two periods of every sine (Fig. 4.16's span)
  posture_rad: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]

# Joints not under test are "stopped" (4.3.3.4 step 1) by PD + modelled gravity in torque mode
# with the Table 5.1 PD gains (pa10_controllers data, motor scale x gear ratio).
