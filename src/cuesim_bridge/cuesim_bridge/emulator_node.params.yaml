# Parameters of cuesim_emulator (node /platform/cuesim_emulator); format: pa10_graph.schema.
# Read-only unless read_only: false. Ports: -1 = derived from ROS_DOMAIN_ID (cuesim_bridge.config.udp_ports).
cuesim_emulator:
  use_sim_time:
    type: bool
    default_value: false
    description: ROS time from /clock (the graph runs it true; the emulator itself runs on /clock messages)
  host:
    type: string
    default_value: 127.0.0.1
    not_empty: true
    description: local address the UDP server binds
  port:
    type: int
    default_value: -1
    range: [-1, 65535]
    description: "UDP port of the server (-1: 47800 + 2 ROS_DOMAIN_ID; 0: ephemeral)"
  peer_host:
    type: string
    default_value: 127.0.0.1
    not_empty: true
    description: the only host commands are accepted from
  peer_port:
    type: int
    default_value: -1
    range: [-1, 65535]
    description: "the only UDP port commands are accepted from; replies go there (-1: 47801 + 2
      ROS_DOMAIN_ID, the bridge's default; 0: any port of peer_host, replies to the last sender)"
  clock_topic:
    type: string
    default_value: /clock
    not_empty: true
    description: sim-time clock topic
  lead:
    type: double
    default_value: 0.0
    unit: s
    range: [0.0, 0.025]
    description: publish the motion this far ahead of /clock (lockstep pipelining; must stay below the bridge's send_ahead)
  tick:
    type: double
    default_value: 0.002
    unit: s
    range: [0.0001, 1.0]
    description: "the /clock step of the sim: grid of the motions published ahead"
  require_commands:
    type: bool
    default_value: true
    description: expect the 33 Hz command stream from t = 0 (wait for it)
  command_timeout:
    type: double
    default_value: 1.0
    unit: s (wall)
    range: [0.0, 60.0]
    read_only: false
    description: wall-clock wait for a needed command before counting it missed
  max_missed:
    type: int
    default_value: 3
    range: [1, 1000]
    read_only: false
    description: consecutive missed commands after which waiting stops
  max_ahead:
    type: double
    default_value: 10.0
    unit: s
    range: [0.1, 3600.0]
    description: "a command stamped more than this far ahead of the platform's time is dropped and
      counted (far_future): no peer can fill the pending table for good"
  transport_delay:
    type: double
    default_value: 0.3
    unit: s
    range: [0.03, 5.0]
    description: motion-queueing transport delay (>= one command period; = MotionQueueing.default())
    source: thesis Fig. 6.7 (~0.4 s lag)
  natural_frequency:
    type: double
    default_value: 20.0
    unit: rad/s
    range: [0.1, 1000.0]
    description: actuator filter natural frequency (= MotionQueueing.default())
  damping_ratio:
    type: double
    default_value: 1.0
    range: [1.0, 10.0]
    description: actuator filter damping ratio, >= 1 (= MotionQueueing.default())
  diagnostics_period:
    type: double
    default_value: 1.0
    unit: s
    range: [0.01, 3600.0]
    description: sim-time period of /platform/diagnostics
  startup_subscribers:
    type: string_array
    default_value: []
    description: "TOPIC=COUNT entries (absolute names of topics this node publishes): messages are held
      until each topic's publisher has MATCHED that many subscribers (pa10_ros.StartupGate), so that no
      reader misses the first messages; [] = no wait (the graph description fills it)"
    source: issue 13 (start-up race of the lockstep graph)
