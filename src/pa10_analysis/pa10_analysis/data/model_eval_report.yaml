# pa10_analysis: model evaluation (`pa10 model-eval`, sections 5.2.1 and 7.4) and the
# reproduction report (`pa10 report`, sections 5.3, 7.5, 8.4, 8.5). Every number with its source.

model_eval:
  # Sections 5.2.1 and 7.4: the "experiment" is the PID-controlled arm (Table 5.1 gains), the
  # models are simulated under the same PID along the same reference and platform motion (the
  # controller's name: pa10_fidelity.torque.EXPERIMENT_CONTROLLER, with Tables 7.x).
  # Platform "zero" evaluates the fixed-base set (Fig. 5.4), any other platform the moving-base set.
  fixed_base_platform: zero
  variant_sets:
    # Fig. 5.4 / section 5.2.1 bullet list: "full model, full model without friction component,
    # ... without gravity ..., without motor inertia ..., without joint inertia ..., without motor
    # and joint inertia components (unity inertia), without Coriolis and Centrifugal components".
    # Each variant: the pa10_dynamics.ModelTerms switches that differ from the full model.
    fixed:
      full: {}
      no friction: {friction: false}
      no gravity: {gravity: false}
      no motor inertia: {motor_inertia: false}
      no joint inertia: {link_inertia: false}
      unity inertia: {unity_inertia: true}
      no C+C: {coriolis: false}
    # Section 7.4 list / Tables 7.1-7.12 rows: full model, no mPF, no mPV, no mPV no mPF
    # ("effectively leaves only the platform rotated gravity term"), no platform (fixed
    # horizontal base, eq. 3.9).
    moving:
      full model: {}
      no mPF: {platform_force: false}
      no mPV: {platform_velocity: false}
      no mPV no mPF: {platform_force: false, platform_velocity: false}
      no platform: {platform_force: false, platform_velocity: false, platform_gravity: false}
  # Table 7.1 (PA10 sine, platform roll sin = sin_r2p0), thesis' torque WMISE, joints S1..W2:
  # printed next to the measured table for the default `pa10 model-eval` case.
  thesis_tables:
    sine/sin_r2p0:
      source: Table 7.1
      full model: [0.01181, 0.00545, 0.00913, 0.04601, 0.00893, 0.00510]
      no mPF: [0.02834, 0.02290, 0.03400, 0.04498, 0.00904, 0.00510]
      no mPV: [0.01240, 0.00618, 0.01157, 0.04629, 0.00906, 0.00510]
      no mPV no mPF: [0.02927, 0.02397, 0.03699, 0.04523, 0.00919, 0.00510]
      no platform: [0.12358, 0.07982, 0.11483, 0.04498, 0.00948, 0.00510]
    ssine/sin_r2p2:
      source: Table 7.6
      full model: [0.00461, 0.00400, 0.01321, 0.04741, 0.00757, 0.00510]
      no mPF: [0.00794, 0.00565, 0.01789, 0.04720, 0.00771, 0.00511]
      no mPV: [0.00472, 0.00400, 0.01526, 0.04728, 0.00759, 0.00511]
      no mPV no mPF: [0.00784, 0.00595, 0.02119, 0.04707, 0.00774, 0.00511]
      no platform: [0.15405, 0.07155, 0.24631, 0.04656, 0.00906, 0.00511]

report:
  # Default run length [s] of every run of the report (section 8.3 experiments last 20 s).
  duration_s: 20.0
  # --quick (tests, smoke): every run this long [s]; enough samples for the 9th-order
  # zero-phase filter (needs > 57) and for the adaptive laws to move.
  quick_duration_s: 0.6
  # Model evaluations the report runs: (arm, platform). sin_r2p0 = roll sin (Table 7.1, fast,
  # T = 2.25 s), sin_r2p2 = roll+pitch equal periods (Tables 7.5/7.6, slow, T = 4.5 s).
  model_evals:
    - {arm: sine, platform: zero}
    - {arm: sine, platform: sin_r2p0}
    - {arm: ssine, platform: sin_r2p2}
  # Campaign groups: the runs each claim needs (platform, arm, controllers).
  groups:
    # Fig. 8.1 / section 5.3: fixed base, the model-based set, the robust laws and PA10_vel.
    - platform: zero
      arms: [sine]
      controllers: [PD, grv_PD, grv_frc_PD, grv_frc_PD_adap, grv_frc_sat_sl, grv_frc_sat_sl_adap,
                    grv_frc_slid, lin_FULL, lin_FULL_s_rp, lin_FULL_s_acc, lin_noCC, W-B_FULL,
                    W-B_FULL_adap, W-B_noCC, W-B_noCC_adap, S-L_FULL, S-L_FULL_adap, S-L_noCC,
                    PA10_vel]
    # Fig. 8.2 / 8.7: pitch sine, constant-from-sensor against adaptive gravity.
    - platform: sin_r0p2
      arms: [sine, ssine]
      controllers: [grv_frc_PD_s_rp, grv_frc_PD_s_acc, grv_frc_PD_adap, W-B_FULL_s_rp,
                    W-B_FULL_s_acc, W-B_FULL_adap, S-L_FULL_s_acc, S-L_FULL_adap]
    # Fig. 8.5: roll+pitch different periods, PA10 ssine.
    - platform: sin_r1p2_pi2
      arms: [ssine]
      controllers: [PD, grv_frc_PD, grv_frc_PD_s_rp, grv_frc_PD_s_acc, grv_frc_PD_adap]
    # Fig. 8.4 / 8.9: vessel at sea (6-DOF).
    - platform: sea_all_2
      arms: [sine]
      controllers: [PD, grv_frc_PD_s_acc, grv_frc_PD_adap, W-B_FULL_s_acc, W-B_FULL_adap,
                    S-L_FULL_adap]
  # The verdict rule (issue 12): a figure is reproduced when it is within this factor of the
  # thesis' figure, 1/f <= measured / thesis <= f, the figure as the thesis states it: a multiple
  # as the ratio (ten-fold: 6.7x to 15x), a percentage as the change (-30 %: -20 % to -45 %);
  # "partly" when only the direction agrees (ln measured / ln thesis > 0). An ordering claim is
  # reproduced when the ordering holds. (Before issue 12 the factor applied to ln(ratio) and was
  # 2.0: 'four-fold' against 7.1x passed.)
  figure_tolerance_factor: 1.5
  # The thesis figures (keys of `thesis` below) it states as a percentage change.
  stated_as_change: [grv_frc_pd_over_s_rp, s_rp_over_s_acc]
  # "significantly affected" / "important term" (section 5.2.1) read as: the variant's torque
  # WMISE at least this many times the full model's.
  significant_ratio: 2.0
  # "minimal effect" / "negligible" / "without significant sacrifice" (sections 5.2.1, 5.3,
  # 7.4.1) read as: within this relative change of the reference.
  negligible_relative_change: 0.25
  # Thesis numbers quoted by the claims (section and figure in each claim's text in report.py).
  # 8.4.3, Figs. 8.10-8.13: the adaptive estimate from a deliberately wrong start of length g.
  convergence:
    controller: W-B_FULL_adap
    wrong_start_mps2: [5.66, -5.66, -5.66]   # section 8.4.3
    gravity_mps2: 9.81
    tolerance_mps2: 1.0                      # "reach the actual values": within 1 m/s^2 (ours)
    duration_s: 4.0
    thesis_s: {sine: 1.5, ssine: 1.8}        # "within 1.5 s for the sine ... within 1.8 s for the ssine"
  thesis:
    pd_over_grv_frc_pd: 10.0          # 8.4.1 beside Fig. 8.5: "the error reduces ten-fold"
    grv_frc_pd_over_s_rp: 1.4286      # "further reduces by approximately 30%": 1 / (1 - 0.3)
    s_rp_over_s_acc: 1.4286           # "reduce the figure by another 30%"
    s_acc_over_adap: 4.0              # "a further four-fold tracking error reduction"
    pd_over_adap: 100.0               # Fig. 8.5: "two orders of magnitude higher"
    wb_const_over_adap: 2.0           # 8.4.1: "twice as small for the adaptive ... Wen-Bayard"
    sl_const_over_adap: 1.5           # 8.4.1: "The ratio for the Slotine-Li controllers is 1.5"
    sine_velocity_fraction: [1.26, 0.98, 0.55]   # Table 8.2: max |qd_d| / rated, S1 S2 E1
