# The simulated PA10-6CE plant: every number pa10_sim adds to the rigid-body model of pa10_dynamics.
# Arm numbers (masses, rated torques, velocity limits, motor inertias, friction table) are NOT here:
# they are read through pa10_dynamics.PA10Parameters / FrictionTable (one source of truth).
# Thesis: Wronka (2010); reference sheet ../shared/pa10-reference-data.md. GUESS = not in the
# thesis, a documented assumption.

# --- integrator (Appendix C.1, "ode_cw") ----------------------------------------------------------
integrator:
  # C.1 starts each 2 ms step with MIN_SUB_STEPS = 2 and doubles while any state changes by more
  # than MAX_ABS_TOL = 0.1 in one sub-step, up to MAX_SUB_STEPS = 128; so does this plant. Inner
  # stepper (plant.py): the rigid-body terms (bias = Coriolis + gravity + platform terms, link
  # inertia) once per step at the step-midpoint configuration; in the sub-steps the transmission
  # spring-damper implicit (backward Euler) and the friction implicit, linearised about the current
  # velocity on its table segment, so 2 sub-steps (h = 1 ms) are stable although the explicit
  # friction slope near rest needed h < 1 ms (E2: 1.6 N m over 0.01 rad/s on 0.077 kg m^2);
  # positions by the trapezoid rule. Measured on a moving base (tests/pa10_sim/test_accuracy.py)
  # against DOP853 (rtol 1e-10) after 0.3 s of an open-loop motion of up to 0.7 rad: 8.4e-5 rad
  # worst joint rigid, 1.7e-4 rad compliant (the previous semi-implicit scheme at its 4 sub-steps:
  # 1.0e-3 and 9.3e-4); in closed loop (PD + gravity, sine, pitching platform, 1 s) against 16
  # plant steps per period: rms tracking error within 0.1 %, ISE (what WMISE weights) within
  # 0.2 %, error trajectories within 2 % of the rms, every joint (previous: 0.75 %, 1.5 %, 1.6 %).
  # Velocity mode (PA10_vel, its PI loop explicit per sub-step): rms within 4.8 %, as before.
  substeps_min: 2
  substeps_max: 128
  substep_tolerance: 0.1       # rad and rad/s per sub-step, C.1 MAX_ABS_TOL

# --- differences between the true plant and the controllers' model (all switchable) -------------
payload:
  # GUESS: an unmodelled tool on the flange (the thesis gives none), so that the plant's gravity
  # differs from the model's, the error the adaptive-gravity controllers of 8.2 absorb (8.4.3).
  # CONTRADICTED by the torque tables (issue 12, session 7; bench/results/fidelity_calibration.md):
  # on the torque-aware fit (preset torque_fit), taking this payload out brings the model's torque
  # WMISE in Table 7.1's case from 0.025 to 0.0081 on W1 (real arm 0.0089) and 0.0086 to 0.0031 on
  # S2 (0.0055): the real arm's model matched its torques, so it carried no unmodelled tool of this
  # size. Kept in the default plant: it is part of the angle fit that the decision rule keeps, and
  # taking it out moves the wrist's angle cells further from the real arm (it is not the wrist's
  # angle-error floor either).
  mass: 0.5                    # kg
  com: [0.0, 0.0, 0.05]        # m, DH frame 6 (50 mm out along the tool axis)
  inertia: 1.0e-4              # kg m^2, isotropic, about its centre of mass
parameter_errors:
  # GUESS: 4.3.3 builds link inertias from uniform-density geometric shapes and 4.3.3.4 lists
  # "link inertia errors, due to assumed simplification of uniform mass distribution" among the
  # model's deficiencies: the true links are 5 % heavier (masses and inertias scaled together).
  link_mass_scale: 1.05
  # 4.3.3.4: "the identified friction coefficients depend on ambient temperature": the true
  # friction (table and static levels) is 10 % above the identified one (GUESS: a cold arm).
  friction_scale: 1.1
  # Per joint, on top of friction_scale (true / model, each joint's whole table and its static
  # levels): the identified table of Fig. 4.4 was measured once, on one arm at one temperature
  # (4.3.2); the real joints' friction also differs by lubrication state, seal preload and wear of
  # each harmonic drive, and 4.3.3.4 names friction among the model's main errors. 1 = as identified
  # x friction_scale. Fitted by `pa10 calibrate` (a calibrated plant file), bounds below.
  # CALIBRATED (issue 12, second fit): `pa10 calibrate --base-plant uncalibrated --params
  # friction,static --tables E.1,E.2,E.3,E.4,E.5,E.6` (all six training tables x 8 controllers, 20 s,
  # seed 0; the profile search, 96 campaigns of 48 runs in 24.5 min, converged): training loss
  # 0.223 -> 0.040, median factor 2.56 -> 1.29, 85 % of the 288 cells within 2x. Evaluated once on
  # the held-out tables E.7-E.14: median factor 1.39, 77 % within 2x (bench/results/
  # fidelity_calibration.md; the run's plant file with its provenance: bench/results/
  # calibrated_plant_2026-12-17b.yaml). The true friction is then 0.78-0.81x the identified table
  # on S1-E1 (a warm, run-in arm) and 1.34-1.68x on the wrist (with friction_scale 1.1).
  joint_friction_scale: [0.704688, 0.704688, 0.740818, 1.31653, 1.52959, 1.2214]
  # Per joint, on the static (breakaway) levels only, on top of the two factors above: the ratio of
  # stiction to running friction depends on the lubricant film and dwell time at rest (a joint that
  # stops at each sine reversal breaks away from a thinner film than the identification's steady
  # runs saw). 1 = the table's ratio. Bounds below. Fitted with the friction above, but NOT
  # IDENTIFIED by the Appendix E cells: across the whole range 0.5-2.5 they move the training loss
  # by at most 8 % (the friction by 80 %), so S2-W1 at the lower bound and W2 at the upper one say
  # little about the real stiction.
  joint_static_scale: [0.951229, 0.525636, 0.538942, 0.5, 0.512658, 2.5]

# --- physical bounds of the fitted per-joint parameters (PlantConfig refuses values outside them;
# `pa10 calibrate` searches inside them) ----------------------------------------------------------
bounds:
  # Friction of a harmonic drive rises about 2-3x from warm (40 C) to cold (0-10 C) grease and
  # falls by up to half when warm and run in (Harmonic Drive catalogue no-load running torque
  # against temperature); a table off by more than that would be a different gearbox. [low, high]
  joint_friction_scale: [0.5, 3.0]
  # Breakaway over running friction: between a fresh film (ratio down to ~0.5 of the identified
  # one) and a long dwell (up to ~2.5x, the usual stiction/Coulomb range of greased gear trains).
  joint_static_scale: [0.5, 2.5]
compliance:
  # Harmonic-drive flexibility, the main unmodelled effect of the thesis (4.3.3.4, 4.3.4, 7.2.1,
  # 8.5, 9.3): a joint-side spring-damper between motor (rotor + wave generator, inertia k^2 I_m of
  # Table 4.9) and link. The encoder is on the motor (section 2.2.2.2: "the joint angle cannot be
  # measured (only the motor angle can)"), so the controller sees the motor side.
  # GUESS stiffness, N m/rad joint side: the order of the Harmonic Drive catalogue torsional
  # stiffness (low-load region) of the gear size carrying each joint's rated torque: about 5e4 for
  # the 232 N m shoulder, 2.5e4 for the 100 N m elbow, 5e3 for the 14.5 N m wrist; W1 halved for the
  # tooth belt in its transmission (4.3.2). S2 then deflects ~1 mrad under its gravity load and its
  # locked-motor resonance sits near 26 Hz, above the 15 Hz band of the thesis' torque filter (5.2).
  stiffness: [5.0e4, 5.0e4, 2.5e4, 5.0e3, 2.5e3, 5.0e3]
  # GUESS: flexspline structural damping ratio; damping D_i = 2 zeta sqrt(K_i mu_i), mu_i the
  # reduced inertia of motor and link (link inertia: diagonal of Q(q) at q = 0).
  damping_ratio: 0.1

# --- what the servo unit reports (sensor effects) -------------------------------------------------
measurement:
  # GUESS: a 2048-line incremental motor encoder read in quadrature (8192 counts per motor turn)
  # through the k = 50 gear: 2 pi / (8192 * 50) rad at the joint.
  encoder_resolution: 1.5339807878856412e-05   # rad
  # GUESS: velocity from differencing that encoder over one 2 ms cycle has an error of
  # q_e / (T sqrt(6)) = 3.1e-3 rad/s rms (two independent uniform quantisation errors); modelled
  # as white Gaussian noise of that size on the reported velocity.
  velocity_noise_std: [3.1e-3, 3.1e-3, 3.1e-3, 3.1e-3, 3.1e-3, 3.1e-3]   # rad/s
  # GUESS: 4.3.3.4 notes "a certain level of noise" on the servo unit's torque reading (motor
  # current: power-supply noise and friction ripple on the harmonic drive's high-speed port): 1 %
  # of the rated joint torque, white, held over each 2 ms cycle, felt by the arm and reported.
  torque_noise_std: [2.32, 2.32, 1.0, 0.145, 0.145, 0.145]   # N m joint side

# --- the servo unit's own velocity loop (PA10_vel, the arm's native velocity mode, 5.2.2) -----------
velocity_loop:
  # GUESS: motor-side PI velocity loop run inside the sub-steps. kp = J w_v with w_v = 2 pi 20 Hz and
  # J the diagonal of Q + Q_M at q = 0 (2.63, 9.08, 1.96, 0.077, 0.172, 0.161 kg m^2);
  # ki = kp w_i, w_i = 2 pi 2 Hz. The command is clipped at the rated velocity (Table 8.2): the
  # thesis (5.2.2) finds PA10_vel "unable to track the trajectory for S1 due to internal velocity
  # limits" (the sine trajectory asks 1.26 rad/s of S1, rated 1.0). Output saturates at rated torque.
  kp: [330.0, 1140.0, 246.0, 9.7, 21.6, 20.2]         # N m s/rad joint side
  ki: [4150.0, 14300.0, 3090.0, 122.0, 271.0, 254.0]   # N m/rad joint side
