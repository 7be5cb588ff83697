# cuesim_bridge: every number the package uses, with its source in Wronka (2010).
# Units as written in the thesis (metres, degrees, seconds, radians); the loader converts degrees
# to radians. Pose order everywhere: (x, y, z, roll, pitch, yaw) of the platform centre.

axes: [x, y, z, roll, pitch, yaw]

# Table 6.1 (MotionBase CueSim 6-DOF). Position "ranges" are total travel, centred on the
# neutral pose: the limit is +-range/2. Angles are given as +-limits.
envelope:
  surge_range_m: 0.570          # Table 6.1
  sway_range_m: 0.520           # Table 6.1
  heave_range_m: 0.350          # Table 6.1
  roll_limit_deg: 21.0          # Table 6.1, +-
  pitch_limit_deg: 21.0         # Table 6.1, +-
  yaw_limit_deg: 30.0           # Table 6.1, +-
  surge_sway_velocity_m_s: 0.7  # Table 6.1, peak
  heave_velocity_m_s: 0.6       # Table 6.1, peak
  roll_pitch_rate_deg_s: 40.0   # Table 6.1, peak
  yaw_rate_deg_s: 60.0          # Table 6.1, peak

# Section 6.1: commands at 33 Hz (T = 0.03 s), one platform cycle = 15 PA10 cycles of 2 ms.
link:
  command_period_s: 0.03
  arm_cycle_s: 0.002

# Section 6.4 / Fig. 6.7: the platform's motion queueing makes the controller read-out lag the
# desired trajectory by about 0.4 s. Model (an assumption, the thesis gives only the lag):
# the commanded waypoints are linearly interpolated, delayed by transport_delay_s and passed
# through a critically damped second-order filter (group delay 2*zeta/omega = 0.1 s). With the
# 1/2-period sampling lag this is 0.4 s at the thesis' sine frequencies (test_platform measures it).
# zeta >= 1 keeps the impulse response non-negative, so the true motion never leaves the envelope
# and never exceeds its rate limits (the interpolated input respects both).
motion_queueing:
  transport_delay_s: 0.30
  natural_frequency_rad_s: 20.0
  damping_ratio: 1.0

# Section 6.2: a linear ramp multiplies the first 1.35 s (and the last 1.35 s) of every trajectory.
ramp_s: 1.35

trajectories:
  zero: {kind: zero}
  # eq. 6.1: roll sin, T = 2.25 s, A = 0.291 rad, phase 0
  sin_r2p0:
    kind: sines
    roll: {period_s: [2.25], amplitude: [0.291], phase_rad: [0.0]}
  # eq. 6.1: pitch sin, T = 2.25 s, A = 0.274 rad, phase 0
  sin_r0p2:
    kind: sines
    pitch: {period_s: [2.25], amplitude: [0.274], phase_rad: [0.0]}
  # eq. 6.2: roll + pitch sin equal periods, T = 4.5 s, A = 0.274 rad both, phase_roll = pi/2
  sin_r2p2:
    kind: sines
    roll: {period_s: [4.5], amplitude: [0.274], phase_rad: [1.5707963267948966]}
    pitch: {period_s: [4.5], amplitude: [0.274], phase_rad: [0.0]}
  # eq. 6.3: roll + pitch sin different periods, T_roll = 4.5 s, T_pitch = 2.25 s, A = 0.219 rad,
  # phase_roll = pi/2, phase_pitch = 0
  sin_r1p2_pi2:
    kind: sines
    roll: {period_s: [4.5], amplitude: [0.219], phase_rad: [1.5707963267948966]}
    pitch: {period_s: [2.25], amplitude: [0.219], phase_rad: [0.0]}
  # eq. 6.4, M = 20: sin sum (1), Table 6.4 (roll) and Table 6.5 (pitch). Amplitudes are relative:
  # the sum is rescaled (one factor for both axes) so that its peak |angle| over the rescale window
  # equals peak_rad; this reproduces every bound of Table 6.2 to 0.5 mrad.
  sin2_s20:
    kind: sines
    rescale: {peak_rad: 0.29088, window_s: 18.0, table: "6.2",
              range_roll: [-0.28831, 0.29088], range_pitch: [-0.19258, 0.24271]}
    roll:   # Table 6.4
      period_s: [5.10960, 12.2966, 2.48570, 1.46829, 4.27670, 1.19266, 2.42551, 2.29850, 1.54599, 1.23211,
                 2.03151, 2.51779, 1.48456, 1.62695, 1.86862, 9.19682, 2.87840, 1.66364, 1.39600, 11.7693]
      amplitude: [0.14992, 0.43909, 0.85825, 0.20574, 0.64040, 0.81493, 0.02528, 0.82052, 0.99542, 0.34967,
                  0.71707, 0.66863, 0.73346, 0.45230, 0.86812, 0.51038, 0.92072, 0.38214, 0.38479, 0.50200]
      phase_rad: [0.04750, 0.11265, 2.23936, 0.29782, 2.01292, 1.92990, 2.62159, 1.73207, 2.97713, 2.57449,
                  2.75603, 2.07108, 1.62976, 1.24746, 2.30703, 2.87362, 2.77878, 0.42488, 0.85540, 0.51906]
    pitch:  # Table 6.5
      period_s: [4.06324, 31.9297, 2.47580, 2.11221, 4.23019, 10.9562, 2.04871, 1.20223, 7.83144, 2.08393,
                 5.48586, 1.95369, 4.44325, 1.73124, 168.0892, 101.9356, 1.53199, 11.1925, 1.45150, 1.50850]
      amplitude: [0.05143, 0.83521, 0.59460, 0.22074, 0.24897, 0.51418, 0.15186, 0.98722, 0.17220, 0.76602,
                  0.89256, 0.06998, 0.89580, 0.60024, 0.37096, 0.13585, 0.76568, 0.84744, 0.72274, 0.68556]
      phase_rad: [1.20501, 2.45745, 2.35738, 0.50270, 0.39753, 0.02032, 2.82389, 1.76859, 1.17212, 2.00820,
                  2.86282, 1.87358, 2.81447, 3.03547, 2.62288, 1.32684, 0.31636, 0.17649, 1.61947, 1.85122]
  # eq. 6.4, M = 20: sin sum (2), Table 6.6 (roll) and Table 6.7 (pitch), rescaled as above to Table 6.3.
  sin2_s20_2:
    kind: sines
    rescale: {peak_rad: 0.29088, window_s: 18.0, table: "6.3",
              range_roll: [-0.16596, 0.26146], range_pitch: [-0.24968, 0.29088]}
    roll:   # Table 6.6
      period_s: [2.46405, 3.61870, 1.20887, 2.31423, 4.98739, 2.09296, 10.4126, 9.48570, 7.67286, 7.89435,
                 2.09514, 4.12560, 1.26907, 6.03252, 78.6510, 10.2546, 1.22322, 1.56233, 1.94079, 1.23465]
      amplitude: [0.15861, 0.65991, 0.18404, 0.40777, 0.84419, 0.98519, 0.33450, 0.88544, 0.08412, 0.61968,
                  0.80266, 0.39535, 0.57505, 0.94817, 0.77227, 0.76961, 0.09608, 0.22103, 0.88070, 0.78193]
      phase_rad: [5.36716, 4.11499, 5.01785, 6.15066, 5.29788, 6.01578, 5.01947, 4.89229, 0.96777, 5.78139,
                  3.06933, 6.00942, 5.93053, 1.11766, 1.07431, 4.91236, 4.16012, 3.30442, 2.04050, 1.14348]
    pitch:  # Table 6.7
      period_s: [13.2285, 4.27251, 8.99840, 1.52019, 1.16714, 2.17026, 6.15938, 1.25600, 2.60176, 1.24069,
                 11.7316, 4.10167, 4.20518, 3.94561, 11.5416, 1.20726, 1.36003, 102.2762, 1.45198, 1.14841]
      amplitude: [0.00503, 0.99661, 0.00814, 0.17345, 0.16741, 0.40802, 0.42564, 0.87621, 0.61433, 0.17995,
                  0.81523, 0.48060, 0.98952, 0.52832, 0.93542, 0.67569, 0.34298, 0.99253, 0.17403, 0.48256]
      phase_rad: [1.41904, 2.98648, 0.32582, 0.74921, 0.55601, 0.78636, 2.85366, 1.57081, 0.52856, 1.50542,
                  0.17741, 1.16573, 1.86828, 1.40296, 0.98221, 0.94910, 2.87449, 2.66406, 1.94557, 1.85039]
  # Vessel at sea, 6-DOF: the thesis gives only the ranges (Table 6.8). Generator (an assumption):
  # per axis, a sum of `components` sinusoids drawn from a Pierson-Moskowitz spectrum with modal
  # period modal_period_s (sea state 2, most probable modal period of the NATO sea-state table),
  # frequencies jittered within equal bins over [0.5, 3] x the modal frequency, amplitudes
  # sqrt(2 S(w) dw), phases uniform; seeded. Each axis is then mapped affinely so that its extremes
  # over [ramp_s, window_s] equal Table 6.8, hence its range over [0, window_s] is exactly Table 6.8.
  sea_all_2:
    kind: sea
    modal_period_s: 7.5
    components: 40
    frequency_band: [0.5, 3.0]
    window_s: 18.0
    range:   # Table 6.8, in axis order x [m], y [m], z [m], roll, pitch, yaw [rad]
      - [-0.0856, 0.0844]
      - [-0.0710, 0.0618]
      - [-0.1274, 0.1360]
      - [-0.0607, 0.0646]
      - [-0.0511, 0.0466]
      - [-0.0236, 0.0244]
