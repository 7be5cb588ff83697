demo_node:
  use_sim_time:
    type: bool
    default_value: false
    description: ROS time from /clock (fixed at start-up)
  gain:
    type: double
    default_value: 1.0
    unit: N m/rad
    range: [0.0, 100.0]
    read_only: false
    description: a settable gain
  mode:
    type: string
    default_value: a
    one_of: [a, b]
    read_only: false
    description: a settable choice
  count:
    type: int
    default_value: 3
    range: [1, 10]
    description: a read-only count
  q0:
    type: double_array
    default_value: [0.0, 0.0]
    length: 2
    unit: rad
    description: two angles
  ticks:
    type: int
    default_value: 0
    range: [0, 100000]
    description: finish after this many 10 ms ticks (0 = never)
  exit_code:
    type: int
    default_value: 0
    range: [0, 3]
    description: exit status when finished
  start_delay_s:
    type: double
    default_value: 0.0
    unit: s
    range: [0.0, 30.0]
    description: wall time the constructor takes after 'starting' (a slow start, e.g. loading compiled code)
