# Parameters of pa10_sim_node (node /pa10/pa10_sim); format: pa10_graph.schema. Read-only unless
# read_only: false. The node IS the graph's clock: its timers run on the steady wall clock.
pa10_sim:
  use_sim_time:
    type: bool
    default_value: false
    description: ignored (forced false at start-up, then read-only) - pa10_sim publishes /clock itself
  mode:
    type: string
    default_value: lockstep
    one_of: [lockstep, realtime]
    description: "lockstep: advance only when the command for the last state has arrived (simulated time,
      deterministic); realtime: wall-clock 500 Hz with the latest command"
  platform:
    type: bool
    default_value: true
    description: "true: the base moves as /platform/motion says (lockstep waits for it every cycle);
      false: fixed level base"
  platform_motion_topic:
    type: string
    default_value: /platform/motion
    not_empty: true
    description: topic of the true platform-centre motion
  seed:
    type: int
    default_value: 0
    range: [0, 2147483647]
    description: seed of every plant noise (numpy default_rng); same seed, same bag (pa10_graph.seeds)
  period:
    type: double
    default_value: 0.002
    unit: s
    range: [1.0e-4, 0.1]
    description: control period
    source: thesis 5.2 (500 Hz)
  clock_every:
    type: int
    default_value: 1
    unit: steps
    range: [1, 1000]
    description: "publish /clock every this many steps (1: every step); nodes pair messages by stamp, so a
      coarser clock only spares every use_sim_time node a callback per step; the platform emulator
      then needs a lead of at least clock_every - 1 steps"
  duration:
    type: double
    default_value: 0.0
    unit: s
    range: [0.0, 1.0e+6]
    description: "simulated time to run: states t_0..t_N, N = pa10_graph.step_count(duration, period),
      then exit 0 (0: run until shut down)"
  initial_position:
    type: double_array
    default_value: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    length: 6
    unit: rad
    range: [-6.3, 6.3]
    description: joint position at t = 0 (S1 S2 E1 E2 W1 W2)
  command_timeout:
    type: double
    default_value: 3.0
    unit: s (wall)
    range: [0.001, 60.0]
    read_only: false
    description: lockstep - wall-clock wait for the command of a state before the safe command applies
      (simulated time stands still meanwhile; above the controller's lockstep IMU wait, 2 s)
  command_timeout_periods:
    type: int
    default_value: 3
    unit: periods
    range: [1, 500]
    read_only: false
    description: "realtime - SAFE STOP when no command answered the last this many states (3 = 6 ms at
      500 Hz): the arm goes on its safe hold until commands come back"
    source: issue 14 (a dead controller stops the arm within milliseconds)
  startup_subscribers:
    type: string_array
    default_value: [joint_states=1]
    description: "TOPIC=COUNT entries: subscribers each topic must have (discovered) before t = 0, so
      that no node and no recorder misses the first messages"
  startup_timeout:
    type: double
    default_value: 30.0
    unit: s (wall)
    range: [0.0, 600.0]
    description: wall-clock wait for the controller (and platform) to appear before t = 0
  start_after:
    type: string
    default_value: ""
    description: "a file (the recorder's ready file): no state and no /clock go out before it exists,
      and the start-up wait (startup_subscribers, startup_timeout) runs from then. The node is in the
      graph at once, so its discovery and the loading of its compiled kernels overlap the rest of the
      graph's start-up instead of following it. Empty: no hold"
  platform_timeout:
    type: double
    default_value: 10.0
    unit: s (wall)
    range: [0.001, 600.0]
    description: wall-clock wait for /platform/motion of a cycle before the run fails (exit 1)
  safe_command:
    type: string
    default_value: hold
    one_of: [hold, zero_torque]
    read_only: false
    description: "command applied when none (or a malformed one) arrives: hold = zero velocity through
      the servo velocity loop (the arm stops and stays put), also the real-time SAFE STOP; zero_torque"
  plant_file:
    type: string
    default_value: ""
    description: "the plant: empty = the default (pa10_sim/data/plant.yaml), a preset name
      (pa10_sim.PLANT_PRESETS) or a plant file of that layout (e.g. written by pa10 calibrate); the
      plant.* switches below turn its effects off; a bad file refuses the start (exit 2, one line)"
  plant.clean:
    type: bool
    default_value: false
    description: "true: every plant effect off (PlantConfig.clean())"
  plant.payload:
    type: bool
    default_value: true
    description: plant effect 'payload' on (numbers in pa10_sim/data/plant.yaml)
  plant.parameter_errors:
    type: bool
    default_value: true
    description: plant effect 'parameter_errors' on (numbers in pa10_sim/data/plant.yaml)
  plant.compliance:
    type: bool
    default_value: true
    description: plant effect 'compliance' on (numbers in pa10_sim/data/plant.yaml)
  plant.torque_noise:
    type: bool
    default_value: true
    description: plant effect 'torque_noise' on (numbers in pa10_sim/data/plant.yaml)
  plant.velocity_noise:
    type: bool
    default_value: true
    description: plant effect 'velocity_noise' on (numbers in pa10_sim/data/plant.yaml)
  plant.encoder_quantisation:
    type: bool
    default_value: true
    description: plant effect 'encoder_quantisation' on (numbers in pa10_sim/data/plant.yaml)
