# Base sensors of the PA10-6CE motion-platform rig: every number base_sensors uses.
# Source: Wronka (2010), sections 6.3 ("Sensors") and 6.4 ("Experimental remarks"),
# restated in ../shared/pa10-reference-data.md, "Sensors". Values marked GUESS are not in the
# thesis (it shows the noise only as a figure, Fig. 6.8) and are documented assumptions.

# Gravity used for experiments and simulations (footnote 2 of section 4.3.2).
gravity_m_s2: 9.81

adc:
  bits: 14                  # 6.3: 14-bit multiplexed ADC board (PC ADDA-14 ISA card, FPC-011)
  sample_rate_hz: 1000.0    # 6.3: sensor read-out fixed at 1000 Hz (ADC settling, control cycle)

# 6.3: each read request returns the moving average of the last n_avg samples; n_avg = 16 was
# found to reduce noise without increasing the angle tracking error.
moving_average_samples: 16

# 6.4 "Sensor zero reference": 1 s (1000 samples at 1 kHz) read with the platform level before
# each experiment, used as the zero level (the z accelerometer is referenced to 1 g instead).
zero_reference_duration_s: 1.0

# 6.3 / 6.4 "Angle sensor lag": AccuStar clinometer time constant.
clinometer_time_constant_s: 0.3

# One entry per ADC channel, in channel order. minimum/maximum: the physical values the ADC's
# lowest and highest codes stand for (the input range of the sensor as conditioned).
# level_value: what the channel must read with the platform level and still (zero reference).
# noise_std: white noise per ADC sample (GUESS, see below); bias: constant offset of the raw
# channel before the zero reference (GUESS: a few tenths of a percent of range, which the
# zero reference is there to remove).
#
# Sign convention: the accelerometer channels carry the SPECIFIC FORCE in the platform frame,
# f = R^T (a - g) (sensor_msgs/Imu convention): a level platform at rest reads (0, 0, +g).
# The thesis' controller uses the opposite sign (it reads the gravity vector, "-g for the z
# axis" in 6.4); the controller negates it.
#
# Range: the Crossbow CXL01LF3 spans +-1 g (6.3). x and y are centred on 0. A level z axis sits
# at +1 g, the very top of a centred +-1 g span, where every positive noise sample would clip;
# the z channel is therefore conditioned to the 2 g wide span [0, +2 g] around it, the span of the
# gravity-referenced servo accelerometer (A223-3001, 0 to +2 g) that 6.3 mounts on that axis.
#
# Noise (GUESS): Fig. 6.8 shows noise still visible after the 16-sample moving average; 0.1 m/s^2
# per sample (about 0.01 g; 0.025 m/s^2 after averaging 16) for the accelerometers and
# 0.05 deg = 8.7e-4 rad per sample for the clinometer reproduce that picture. Both are far above
# the quantisation step (2 g / 2^14 = 1.2e-3 m/s^2; 90 deg / 2^14 = 9.6e-5 rad).
channels:
  - name: accel_x
    unit: m/s^2
    minimum: -9.81
    maximum: 9.81
    level_value: 0.0
    noise_std: 0.1
    bias: 0.05
  - name: accel_y
    unit: m/s^2
    minimum: -9.81
    maximum: 9.81
    level_value: 0.0
    noise_std: 0.1
    bias: -0.03
  - name: accel_z
    unit: m/s^2
    minimum: 0.0
    maximum: 19.62
    level_value: 9.81
    noise_std: 0.1
    bias: 0.08
  - name: roll
    unit: rad
    minimum: -0.7853981633974483   # 6.3: clinometer linear range +-45 deg
    maximum: 0.7853981633974483
    level_value: 0.0
    noise_std: 8.7e-4
    bias: 3.5e-3                   # 0.2 deg
  - name: pitch
    unit: rad
    minimum: -0.7853981633974483
    maximum: 0.7853981633974483
    level_value: 0.0
    noise_std: 8.7e-4
    bias: -2.6e-3                  # -0.15 deg
