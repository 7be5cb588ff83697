# Parameter schema of the node /pa10/pa10_controller (pa10_controllers.node), read by
# pa10_graph.ParameterSchema: the node declares its parameters from it (pa10_ros.declare_from_schema),
# the launcher and the in-process lab validate with it. read_only: settable at start-up only.
# The law defaults are the thesis values of controllers.yaml and pa10_dynamics (rated torques, g);
# tests/pa10_controllers/test_schema.py checks that they agree. Ranges refuse absurd finite values; the library checks the rest
# (gains > 0, push-back lower < upper, torque limit <= rated torque).
# Joint arrays in the order S1, S2, E1, E2, W1, W2; base-frame vectors x, y, z.
pa10_controller:
  controller:
    type: string
    default_value: grv_PD
    not_empty: true
    read_only: false
    description: control law (Table 8.1 names, grv_PD, PA10_vel; thesis spellings accepted)
    source: Table 8.1, chapter 5
  trajectory:
    type: string
    default_value: hold
    one_of: [ssine, sine, sstep, dstep, asinestep, hold]
    description: reference trajectory
    source: eqs. 5.24-5.28, Table 5.3
  trajectory_joint:
    type: string
    default_value: E1
    one_of: [S1, S2, E1, E2, W1, W2]
    description: stepping joint of asinestep
    source: eq. 5.28, section 5.2.2 footnote 5
  trajectory_origin:
    type: string
    default_value: start
    one_of: [start, zero]
    description: trajectory offset, 'start' = first measured position, 'zero' = the thesis' absolute angles
  ramp_time_s:
    type: double
    default_value: 1.0
    unit: s
    range: [0.0, 60.0]
    description: gentle start of the trajectory (0 = none)
    source: project choice (controllers.yaml trajectories.ramp_time_s)
  imu_topic:
    type: string
    default_value: /base/imu
    not_empty: true
    description: sensor_msgs/Imu topic of the base sensors
  use_sim_time:
    type: bool
    default_value: false
    description: stamps and timers in simulated time (/clock); fixed at start-up
  imu_pairing:
    type: string
    default_value: auto
    one_of: [auto, stamp, latest]
    read_only: false
    description: IMU sample used for a state, 'stamp' = the sample with the state's stamp (lockstep), 'latest' = the newest stamped at or before the state and at most sensor_timeout_s older (real time), 'auto' = stamp under use_sim_time, latest otherwise
  safe_command:
    type: string
    default_value: gravity_hold
    one_of: [gravity_hold, zero]
    read_only: false
    description: command on a fault, gravity torque at the last plausible position or zero torque
  state_timeout_s:
    type: double
    default_value: 0.1
    unit: s
    range: [0.001, 10.0]
    read_only: false
    description: wall time only, no joint state for this long gives the safe command
  sensor_timeout_s:
    type: double
    default_value: 0.5
    unit: s
    range: [0.001, 10.0]
    read_only: false
    description: IMU limit (stamp pairing, wall time to wait for the matching stamp; latest pairing, largest age of the sample against the state's stamp)
  switch_blend_time_s:
    type: double
    default_value: 0.05
    unit: s
    range: [0.0, 10.0]
    read_only: false
    description: law switch, old and new torques blended over this time (0 = instant)
    source: project choice (controllers.yaml switching.blend_time_s)
  kp_motor:
    type: double_array
    default_value: [61.30, 92.00, 33.00, 7.780, 17.50, 7.875]
    length: 6
    unit: N m/rad (motor; x50 at the joint)
    range: [0.0, 10000.0]
    read_only: false
    description: PD/PID Kp per joint, MOTOR scale, > 0
    source: Table 5.1
  ki_motor:
    type: double_array
    default_value: [9.00, 11.0, 6.00, 3.00, 7.00, 4.00]
    length: 6
    unit: N m/(rad s) (motor)
    range: [0.0, 10000.0]
    read_only: false
    description: PID Ki per joint, MOTOR scale, >= 0
    source: Table 5.1
  kd_motor:
    type: double_array
    default_value: [7.67, 9.20, 2.00, 0.36, 0.35, 0.35]
    length: 6
    unit: N m s/rad (motor)
    range: [0.0, 1000.0]
    read_only: false
    description: PD/PID/Slotine-Li Kd per joint, MOTOR scale, > 0
    source: Table 5.1
  sliding_lambda:
    type: double_array
    default_value: [8.00, 10.0, 10.0, 50.0, 50.0, 22.5]
    length: 6
    unit: 1/s
    range: [0.0, 1000.0]
    read_only: false
    description: sliding surface Lambda per joint, > 0
    source: Table 5.2
  sliding_phi:
    type: double_array
    default_value: [0.6, 0.5, 0.6, 1.8, 0.8, 0.8]
    length: 6
    unit: rad/s
    range: [0.001, 100.0]
    read_only: false
    description: boundary layer phi per joint
    source: Table 5.2
  sliding_k_motor:
    type: double_array
    default_value: [4.60, 4.60, 1.98, 0.28, 0.28, 0.28]
    length: 6
    unit: N m (motor)
    range: [0.0, 1000.0]
    read_only: false
    description: saturated sliding gain K per joint, MOTOR scale, > 0
    source: Table 5.2
  lin_kp:
    type: double_array
    default_value: [500.0, 1600.0, 1500.0, 2000.0, 3000.0, 3000.0]
    length: 6
    unit: 1/s^2
    range: [0.0, 1000000.0]
    read_only: false
    description: feedback linearisation Kp per joint, > 0
    source: Table 5.4
  lin_kd:
    type: double_array
    default_value: [40.0, 40.0, 35.0, 45.0, 75.0, 75.0]
    length: 6
    unit: 1/s
    range: [0.0, 10000.0]
    read_only: false
    description: feedback linearisation Kd per joint, > 0
    source: Table 5.4
  adaptation_gain_motor:
    type: double_array
    default_value: [6400.0, 6400.0, 6400.0]
    length: 3
    unit: '-'
    range: [0.0, 1000000.0]
    read_only: false
    description: adaptive gravity gain per base axis x y z, MOTOR scale (applied to G(q)/50)
    source: section 8.3.1
  adaptation_start_mps2:
    type: double_array
    default_value: [0.0, 0.0, -9.81]
    length: 3
    unit: m/s^2
    range: [-100.0, 100.0]
    read_only: false
    description: start of the adaptive gravity estimate, arm base frame x y z, (0, 0, -g) with g of pa10_dynamics
    source: section 8.3.1
  torque_limit_nm:
    type: double_array
    default_value: [232.0, 232.0, 100.0, 14.5, 14.5, 14.5]
    length: 6
    unit: N m (joint)
    range: [0.0, 10000.0]
    read_only: false
    description: command saturation per joint, (0, rated torque] (default the rated torques of pa10_dynamics; within 1e-9 of them means them)
    source: Appendix D
  pushback_upper_rad:
    type: double_array
    default_value: [3.0892, 1.6406, 3.0369, 4.4506, 2.8798, 4.4506]
    length: 6
    unit: rad
    range: [-6.2832, 6.2832]
    read_only: false
    description: upper joint limit of the push-back
    source: Appendix D (limits the manufacturer's joint ranges, an assumption)
  pushback_lower_rad:
    type: double_array
    default_value: [-3.0892, -1.6406, -3.0369, -4.4506, -2.8798, -4.4506]
    length: 6
    unit: rad
    range: [-6.2832, 6.2832]
    read_only: false
    description: lower joint limit of the push-back
    source: Appendix D (limits the manufacturer's joint ranges, an assumption)
  anti_windup:
    type: bool
    default_value: true
    read_only: false
    description: PID anti-windup on/off
    source: eqs. 5.5-5.6
  antiwindup_velocity_zone:
    type: double
    default_value: 1.0
    unit: x rated velocity
    range: [0.0, 5.0]
    read_only: false
    description: PID integration stops above zone x rated velocity
    source: eq. 5.6 (value not printed in the thesis, an assumption)
  skip_adaptation_when_saturated:
    type: bool
    default_value: true
    read_only: false
    description: no gravity adaptation in a saturated cycle
    source: section 8.2.4
  velocity_filter:
    type: string
    default_value: none
    one_of: [none, mean, median, mean_median]
    read_only: false
    description: filter of the velocity used by the model terms
    source: Appendix D
  velocity_filter_length:
    type: int
    default_value: 1
    unit: samples
    range: [1, 20]
    read_only: false
    description: samples of the velocity filter
    source: Appendix D (temp_buf[20])
  pushback:
    type: bool
    default_value: true
    read_only: false
    description: joint-limit push-back on/off
    source: Appendix D
  velocity_limit_scale:
    type: double
    default_value: 1.0
    unit: x rated velocity
    range: [0.0, 2.0]
    read_only: false
    description: PA10_vel command limit
    source: section 5.3
  startup_subscribers:
    type: string_array
    default_value: []
    description: "TOPIC=COUNT entries (absolute names of topics this node publishes): messages are held
      until each topic's publisher has MATCHED that many subscribers (pa10_ros.StartupGate), so that no
      reader misses the first messages; [] = no wait (the graph description fills it)"
    source: issue 13 (start-up race of the lockstep graph)
