# Parameters of base_sensors_node (node /base/base_sensors); format: pa10_graph.schema. All read-only.
base_sensors:
  use_sim_time:
    type: bool
    default_value: false
    description: ROS time from /clock (the graph runs it true); fixed at start-up
  seed:
    type: int
    default_value: 0
    range: [0, 2147483647]
    description: "seed of the sensor noise generator (numpy default_rng); same seed, same readings; an
      experiment gives its seed + 1 (pa10_graph.seeds)"
  moving_average_samples:
    type: int
    default_value: 16
    unit: samples
    range: [1, 1000]
    description: moving average length n_avg over the 1 kHz ADC samples (= base_sensors/data/sensors.yaml)
    source: thesis 6.3
  platform_motion_topic:
    type: string
    default_value: /platform/motion
    not_empty: true
    description: topic of the TRUE platform-centre motion (trajectory_msgs/MultiDOFJointTrajectory, world frame)
  frame_id:
    type: string
    default_value: platform
    not_empty: true
    description: "frame_id of the published Imu: the platform-centre frame"
  startup_subscribers:
    type: string_array
    default_value: []
    description: "TOPIC=COUNT entries (absolute names of topics this node publishes): messages are held
      until each topic's publisher has MATCHED that many subscribers (pa10_ros.StartupGate), so that no
      reader misses the first messages; [] = no wait (the graph description fills it)"
    source: issue 13 (start-up race of the lockstep graph)
