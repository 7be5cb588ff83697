# Parameters of cuesim_bridge_node (node /platform/cuesim_bridge); format: pa10_graph.schema. All
# read-only. Ports: -1 = derived from ROS_DOMAIN_ID (cuesim_bridge.config.udp_ports: emulator
# 47800 + 2 d, bridge 47801 + 2 d), so two graphs in different domains never collide.
cuesim_bridge:
  use_sim_time:
    type: bool
    default_value: false
    description: ROS time from /clock (the graph runs it true; the bridge itself runs on /clock messages)
  trajectory:
    type: string
    default_value: zero
    one_of: [zero, sin_r2p0, sin_r0p2, sin_r2p2, sin_r1p2_pi2, sin2_s20, sin2_s20_2, sea_all_2]
    description: platform trajectory (the names of the cuesim_bridge.trajectories registry; tested equal)
    source: thesis 6.2
  seed:
    type: int
    default_value: 0
    range: [0, 2147483647]
    description: seed of the sea-state generator (sea_all_2); pa10_graph.seeds
  duration:
    type: double
    default_value: 20.0
    unit: s
    range: [0.01, 1.0e+6]
    description: "trajectory length D: end ramp over [D - 1.35 s, D], zero after"
  replay_bag:
    type: string
    default_value: ""
    description: rosbag2 bag to replay instead of the trajectory ('' = none)
  replay_topic:
    type: string
    default_value: ""
    one_of: ["", /platform/motion, /platform/state]
    description: "topic replayed: /platform/motion, /platform/state, '' = motion if present"
  host:
    type: string
    default_value: 127.0.0.1
    not_empty: true
    description: local address of the bridge's UDP socket
  port:
    type: int
    default_value: -1
    range: [-1, 65535]
    description: "local UDP port (-1: 47801 + 2 ROS_DOMAIN_ID; 0: ephemeral)"
  emulator_host:
    type: string
    default_value: 127.0.0.1
    not_empty: true
    description: platform (emulator) host
  emulator_port:
    type: int
    default_value: -1
    range: [-1, 65535]
    description: "platform (emulator) UDP port (-1: 47800 + 2 ROS_DOMAIN_ID)"
  send_ahead:
    type: double
    default_value: 0.03
    unit: s
    range: [0.0, 1.0]
    description: how long before its stamp each command is sent (sim time; one platform cycle)
  clock_topic:
    type: string
    default_value: /clock
    not_empty: true
    description: sim-time clock topic
  diagnostics_period:
    type: double
    default_value: 1.0
    unit: s
    range: [0.01, 3600.0]
    description: sim-time period of /platform/diagnostics
  limit_log_period:
    type: double
    default_value: 10.0
    unit: s (wall)
    range: [0.0, 3600.0]
    description: "at most one 'command limited' warning per this period (rclpy throttle_duration_sec);
      every limiting episode is counted in the diagnostics (limit_episodes) and the stop summary"
  startup_subscribers:
    type: string_array
    default_value: []
    description: "TOPIC=COUNT entries (absolute names of topics this node publishes): messages are held
      until each topic's publisher has MATCHED that many subscribers (pa10_ros.StartupGate), so that no
      reader misses the first messages; [] = no wait (the graph description fills it)"
    source: issue 13 (start-up race of the lockstep graph)
