# PRESET 'torque_fit' (pa10_sim.PLANT_PRESETS; `--plant torque_fit`): the plant fitted to the real
# arm's angle AND torque measurements (issue 12, session 7, 2026-12-17): `pa10 calibrate --params
# friction,static --tables E.1,E.2,E.3,E.4,E.5,E.6 --torque-tables auto` (Tables 7.1-7.4' full-model
# row in the loss beside the 288 angle cells, weighted alike), from the default plant, 30 min budget
# (58 campaigns, stopped by the budget). Evaluated once on the held-out tables (bench/results/
# fidelity_calibration.md): torque (Tables 7.5-7.12, full model) median factor 1.53 against 5.52 for
# the default; angles (E.7-E.14) 2.14 against 1.39. NOT the default: it misses issue 12's angle
# targets (the decision rule written before the held-out run). Use it where the torques matter
# (model evaluation, Tables 7.x); the default where the angle errors do. The true friction here is
# 1.07-1.16x the identified table on S1-E1 and the wrist and 1.41x on E2; the wrist's angle cells
# are then 5x better than the real arm's (what the plant lacks: fidelity_calibration.md).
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
  joint_friction_scale: [1.05127, 0.97531, 1.05127, 1.28402, 0.97531, 0.975308]
  joint_static_scale: [1.56831, 1.92871, 1.32558, 0.552585, 1.88109, 2.26209]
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
  date: '2026-12-17T10:42:08Z'
  started: '2026-12-17T10:12:08Z'
  data: {file: pa10_fidelity/data/real_arm.yaml, sha256: 4fedba7d77f6f72693647a9de3c44cacb91a842a7d13a5d43ae9e59ed7db666c}
  split: train
  tables: [E.1 (zero/sine), E.2 (zero/ssine), E.3 (sin_r2p0/sine), E.4 (sin_r2p0/ssine), E.5 (sin_r0p2/sine), E.6
      (sin_r0p2/ssine)]
  controllers: [PD, sat_sl, grv_frc_PD, grv_frc_sat_sl_s_acc, lin_FULL_s_rp, W-B_FULL_s_acc, W-B_noCC, S-L_FULL_adap]
  runs: {duration_s: 20.0, seed: 0, per_evaluation: 48}
  base_plant: default
  fitted:
    joint_friction_scale: [1.05127, 0.97531, 1.05127, 1.28402, 0.97531, 0.975308]
    joint_static_scale: [1.56831, 1.92871, 1.32558, 0.552585, 1.88109, 2.26209]
  optimiser: per-joint profile search (2K+1 = 7 common offsets per grid, from 0.2 ln halving to 0.025; a point kept
    only when it lowers the loss by more than 0.2 %)
  loss: {definition: '0.5 x mean soft_l1 of the angle cells'' log10(sim/real) + 0.5 x that of the torque cells,
      scale log10(2) decades', before: 0.160168, after: 0.102614, median_factor_before: 1.2855, median_factor_after: 1.8308,
    within_2x_before: 0.8542, within_2x_after: 0.5417, cells: 288, torque_median_factor_before: 3.5974, torque_median_factor_after: 1.56,
    torque_cells: 24}
  torque_tables: ['7.1 (sin_r2p0/sine), row ''full model''', '7.2 (sin_r2p0/ssine), row ''full model''', '7.3 (sin_r0p2/sine),
      row ''full model''', '7.4 (sin_r0p2/ssine), row ''full model''']
  budget_min: 30.0
  elapsed_min: 30.005
  evaluations: 58
  converged: false
  state_file: bench/results/fidelity_2026-12-17c/calibration_state.json
