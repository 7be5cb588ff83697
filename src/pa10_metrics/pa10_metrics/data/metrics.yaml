# pa10_metrics: every number of the metrics of section 5.2 (WMISE eq. 5.22, WMCNR eq. 5.23).
# Each entry names its source (thesis section/equation).

# Section 5.2: results are stored at the 500 Hz control rate, delta_t = 2 ms (rectangle rule).
sample_rate_hz: 500.0
# Section 5.2 / Fig. 5.3: torque low-pass for WMCNR (eq. 5.23): 9th-order Butterworth IIR,
# pass band [0, 15] Hz within 3 dB, stop band from 30 Hz with 50 dB attenuation, applied
# forward and backward (zero phase, Matlab filtfilt). scipy.signal.buttord(15, 30, 3, 50, fs=500)
# returns order 9 for this spec; the design is checked against `expected_order` at import.
butterworth:
  passband_edge_hz: 15.0
  stopband_edge_hz: 30.0
  passband_ripple_db: 3.0
  stopband_attenuation_db: 50.0
  expected_order: 9
  # The design of the spec above at sample_rate_hz (scipy.signal.buttord + butter(output="sos")),
  # written out so that the analysis need not import scipy.signal (~1 s); each float is exact
  # (tests/pa10_metrics/test_zero_phase.py checks it equals the design bit for bit).
  sos_at_sample_rate:
  - [3.50619170063149e-10, 7.01238340126298e-10, 3.50619170063149e-10, 1.0, -0.8272303062374576, 0.0]
  - [1.0, 2.0, 1.0, 1.0, -1.6703611458449905, 0.7004973863980933]
  - [1.0, 2.0, 1.0, 1.0, -1.7179004733483472, 0.7488944066303175]
  - [1.0, 2.0, 1.0, 1.0, -1.796223034060261, 0.8286300435121484]
  - [1.0, 1.0, 0.0, 1.0, -1.902631299928502, 0.9369581008608252]
# Stamp matching of /pa10/reference to /pa10/joint_states: two stamps are the same sample when
# they differ by less than this (a quarter of the 2 ms cycle; stamps are integer ns of sim time).
stamp_match_tolerance_s: 0.0005
