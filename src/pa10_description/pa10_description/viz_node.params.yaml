# Parameters of pa10_viz_node (node /pa10/pa10_viz); format: pa10_graph.schema. All read-only.
# What RViz and Foxglove draw without a robot_state_publisher: /robot_description (the URDF,
# latched) and visualization_msgs/MarkerArray of the links in the world frame.
pa10_viz:
  use_sim_time:
    type: bool
    default_value: false
    description: ROS time from /clock (not needed - markers carry the stamp of the state they draw)
  platform:
    type: bool
    default_value: true
    description: "true: draw the arm on the platform pose of /platform/motion (paired by stamp);
      false: on the fixed level platform at the world origin"
  platform_motion_topic:
    type: string
    default_value: /platform/motion
    not_empty: true
    description: topic of the TRUE platform-centre motion (pa10_graph.motion layout)
  rate:
    type: double
    default_value: 25.0
    unit: Hz (simulated time)
    range: [0.1, 500.0]
    description: "marker rate: a MarkerArray of every state whose stamp is a multiple of 1 / rate
      (25 Hz = every 20th state at 500 Hz), stamped with that state's stamp"
  period:
    type: double
    default_value: 0.002
    unit: s
    range: [1.0e-4, 0.1]
    description: control period of the states (the sim's period)
    source: thesis 5.2 (500 Hz)
  startup_subscribers:
    type: string_array
    default_value: []
    description: "TOPIC=COUNT entries (absolute names of topics this node publishes): messages are held
      until each topic's publisher has MATCHED that many subscribers (pa10_ros.StartupGate), so that no
      reader misses the first messages; [] = no wait (the graph description fills it)"
    source: issue 13 (start-up race of the lockstep graph)
