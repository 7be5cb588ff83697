# A calibrated PA10 plant, written by `pa10 calibrate` (pa10_fidelity.calibrate): the layout of
# pa10_sim/data/plant.yaml (see its comments for what every number means), the fitted per-joint
# friction of parameter_errors, and where they came from (provenance). Load it with --plant FILE
# (pa10 experiment, pa10 campaign) or the sim node's plant_file parameter.
integrator: {substeps_min: 2, substeps_max: 128, substep_tolerance: 0.1}
payload:
  mass: 0.5
  com: [0.0, 0.0, 0.05]
  inertia: 0.0001
parameter_errors:
  link_mass_scale: 1.05
  friction_scale: 1.1
  joint_friction_scale: [0.704688, 0.704688, 0.740818, 1.31653, 1.52959, 1.2214]
  joint_static_scale: [0.951229, 0.525636, 0.538942, 0.5, 0.512658, 2.5]
compliance:
  stiffness: [50000.0, 50000.0, 25000.0, 5000.0, 2500.0, 5000.0]
  damping_ratio: 0.1
measurement:
  encoder_resolution: 1.5339807878856413e-05
  velocity_noise_std: [0.0031, 0.0031, 0.0031, 0.0031, 0.0031, 0.0031]
  torque_noise_std: [2.32, 2.32, 1.0, 0.145, 0.145, 0.145]
velocity_loop:
  kp: [330.0, 1140.0, 246.0, 9.7, 21.6, 20.2]
  ki: [4150.0, 14300.0, 3090.0, 122.0, 271.0, 254.0]
provenance:
  written_by: pa10 calibrate (pa10_fidelity.calibrate)
  date: '2026-12-17T05:10:43Z'
  started: '2026-12-17T04:45:41Z'
  data: {file: pa10_fidelity/data/real_arm.yaml, sha256: 4fedba7d77f6f72693647a9de3c44cacb91a842a7d13a5d43ae9e59ed7db666c}
  split: train
  tables: [E.1 (zero/sine), E.2 (zero/ssine), E.3 (sin_r2p0/sine), E.4 (sin_r2p0/ssine), E.5 (sin_r0p2/sine), E.6
      (sin_r0p2/ssine)]
  controllers: [PD, sat_sl, grv_frc_PD, grv_frc_sat_sl_s_acc, lin_FULL_s_rp, W-B_FULL_s_acc, W-B_noCC, S-L_FULL_adap]
  runs: {duration_s: 20.0, seed: 0, per_evaluation: 48}
  base_plant: uncalibrated
  fitted:
    joint_friction_scale: [0.704688, 0.704688, 0.740818, 1.31653, 1.52959, 1.2214]
    joint_static_scale: [0.951229, 0.525636, 0.538942, 0.5, 0.512658, 2.5]
  optimiser: per-joint profile search (2K+1 = 7 common offsets per grid, from 0.2 ln halving to 0.025; a combination
    kept only when the loss falls)
  loss: {definition: 'mean soft_l1 of log10(sim/real), scale log10(2) decades', before: 0.223236, after: 0.040495,
    median_factor_before: 2.5551, median_factor_after: 1.2855, within_2x_before: 0.4271, within_2x_after: 0.8542,
    cells: 288}
  budget_min: 40.0
  elapsed_min: 24.537
  evaluations: 96
  converged: true
  state_file: /work/cal5/state.json
