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
# Stamp matching of /pa10/reference to /pa10/joint_states: two stamps are the same sample when
# they differ by less than this (a quarter of the 2 ms cycle; stamps are integer ns of sim time).
stamp_match_tolerance_s: 0.0005
