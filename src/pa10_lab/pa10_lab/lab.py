"""The lab in one process: the very objects the graph's nodes wrap, stepped in the lockstep order.

One ``ExperimentConfig`` (pa10_lab.config, re-exported here; that module alone loads none of the
compiled laws, the plant or the model) describes an experiment; ``run_in_process(config)`` runs it without DDS
(campaigns, model evaluation, tests) and ``graph_nodes(config)`` gives the node processes and
parameters of the same experiment for ``pa10 experiment`` (in pa10_bringup.graph). Both use the same seeds and the same
library calls in the order of docs/ARCHITECTURE.md, so a campaign run and a graph run of one
configuration give the same numbers (tests/pa10_bringup/test_graph.py).

One cycle k, t_k = k * 2 ms, written once: ``PlatformSide.step`` (steps 1-3) and ``ArmSide.cycle``
(steps 4-6), on the objects of the nodes, built from the parameters the graph gives the nodes:
  1. the bridge's commands stamped <= t_k + send-ahead go to the platform emulator (33 Hz);
  2. the emulator gives the true platform-centre motion at t_k;
  3. the base sensors sample it (1 kHz ADC, moving average) and serve the IMU reading of t_k;
  4. the sim's ``SimLoop`` has published the arm's measurement at t_k (encoder, velocity, torque noise);
  5. the controller's ``ControlLoop`` answers state t_k with the IMU reading of t_k: the law's
     command, or the node's safe command (a law error, a non-finite or absurd input or command);
  6. the ``SimLoop`` integrates t_k -> t_k+1 under that command, on the base motion of t_k.

Steps 1-3 (and the arm-base motion built from step 2) are open loop: they depend on (platform,
duration_s, seed) and the arm base's offset on the platform, never on the controller or the arm.
``platform_side(config)`` runs them alone into a read-only ``PlatformTape``; ``run_in_process``
then steps 4-6 on it. A campaign worker runs every configuration of one platform motion on one
tape (campaign.worker_tape); the numbers are the same bit for bit as the interleaved cycle
(``run_interleaved``; tests/pa10_lab/test_lab_tape.py).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from base_sensors import BaseSensorFilter, BaseSensorReading, SensorConfig, SimulatedAdcSource
from cuesim_bridge import PlatformEmulator, PlatformMotion, make_platform_trajectory
from cuesim_bridge.commander import PlatformCommander
from cuesim_bridge.config import LinkTiming
from pa10_controllers import controller_names
from pa10_controllers import spec as law_spec
from pa10_controllers.loop import Command, ControlLoop, LoopSettings
from pa10_controllers.parameters import settings as controller_settings
from pa10_dynamics import JOINT_NAMES, BaseMotion, PA10Model, PA10Parameters
from pa10_graph import period_ns
from pa10_metrics.run import RunData
from pa10_sim import ArmCommand, ArmMeasurement, ArmPlant
from pa10_sim.scheduler import SimLoop, SimLoopConfig

from .config import (  # ExperimentConfig re-exported: the lab's users import it with the lab
    NS_PER_S,
    PERIOD_NS,
    SEND_AHEAD_S,
    SENSOR_SEED_OFFSET,
    ExperimentConfig,
    controller_parameters,
    sim_node_parameters,
)
from .errors import ExperimentError


# -- the platform side: steps 1-3 of a cycle and the arm-base motion (open loop) -------------
class PlatformSide:
    """Steps 1-3 of every cycle with the objects of the bridge, emulator and base-sensor nodes,
    built as those nodes build them, and the arm-base motion of the cycle (``offset_x``: the arm
    base's offset rX on the platform [m]). ``step()`` is one cycle; ``platform_side`` runs it
    into a tape, ``run_interleaved`` next to the arm side."""

    def __init__(self, config: ExperimentConfig, offset_x: float) -> None:
        trajectory = make_platform_trajectory(config.platform, duration=config.duration_s, seed=config.seed)
        self.commander = PlatformCommander(trajectory, timing=LinkTiming.default())
        self.emulator = PlatformEmulator()
        sensor_config = SensorConfig.load()
        self.source = SimulatedAdcSource(np.random.default_rng(config.seed + SENSOR_SEED_OFFSET), sensor_config)
        self.sensors = BaseSensorFilter(self.source)
        self.sensors.calibrate(-sensor_config.sample_period_s)  # zero reference before t = 0, as the node does
        self.send_ahead_ns = round(SEND_AHEAD_S * NS_PER_S)
        self.offset_x = float(offset_x)
        self.index = 0

    def motion(self, t_ns: int) -> PlatformMotion:
        """Steps 1-2: the bridge's commands due by t_k + send-ahead to the emulator; the true
        platform-centre motion at t_k."""
        for command in self.commander.due(t_ns + self.send_ahead_ns):
            self.emulator.command(command.stamp_ns / NS_PER_S, command.result.pose)
        return self.emulator.motion(t_ns / NS_PER_S)

    def reading(self, t_ns: int, motion: PlatformMotion) -> BaseSensorReading:
        """Step 3: the base sensors sample the motion and serve the IMU reading of t_k."""
        self.source.observe(t_ns / NS_PER_S, motion.rotation_platform_in_world, motion.linear_acceleration_in_world)
        return self.sensors.read(t_ns / NS_PER_S)

    def base(self, motion: PlatformMotion) -> BaseMotion:
        """The arm base's motion (frame 0 in the world) of a platform-centre motion."""
        return BaseMotion.from_platform(
            motion.rotation_platform_in_world, motion.position_platform_in_world,
            motion.linear_velocity_in_world, motion.angular_velocity_in_world,
            motion.linear_acceleration_in_world, motion.angular_acceleration_in_world, offset_x=self.offset_x)

    def step(self) -> tuple[BaseMotion, np.ndarray, np.ndarray]:
        """The platform side of the next cycle k (t_k = k * 2 ms): (arm-base motion, specific
        force (3,) m/s^2 platform frame, (roll, pitch) rad)."""
        t_ns = self.index * PERIOD_NS
        self.index += 1
        motion = self.motion(t_ns)
        reading = self.reading(t_ns, motion)
        return (self.base(motion), reading.specific_force_platform,
                np.array([reading.roll_rad, reading.pitch_rad]))


# -- the platform side: open loop, computed once per platform motion --------------------------
@dataclass(frozen=True)
class PlatformTape:
    """The platform side of an experiment, cycle by cycle (k = 0 .. steps, t_k = k * 2 ms).

    The bridge's commands, the emulator's true motion, the base sensors' readings (noise seed
    seed + SENSOR_SEED_OFFSET) and the arm-base motion built from it depend only on (platform,
    duration_s, seed) and the arm base's offset rX on the platform, never on the controller or the
    arm: a campaign runs one tape under every configuration of the same platform motion.

    base: tuple of frozen ``BaseMotion`` (arm base frame 0 in the world) per cycle, what the plant
    integrates on; specific_force_platform (n, 3) m/s^2 and roll_pitch_rad (n, 2) rad: the IMU
    reading the controller answers with (accelerometer, clinometer). Every array is read-only:
    the tape is shared between runs and no consumer may change it.
    """

    platform: str
    duration_s: float
    seed: int
    offset_x: float
    base: tuple[BaseMotion, ...]
    specific_force_platform: np.ndarray
    roll_pitch_rad: np.ndarray

    @property
    def key(self) -> tuple[str, float, int, float]:
        return (self.platform, self.duration_s, self.seed, self.offset_x)

    @property
    def steps(self) -> int:
        return len(self.base) - 1


def tape_key(config: ExperimentConfig, offset_x: float) -> tuple[str, float, int, float]:
    """What a platform tape depends on: (platform, duration_s, seed, offset_x)."""
    return (config.platform, float(config.duration_s), config.seed, float(offset_x))


def platform_side(config: ExperimentConfig, offset_x: float | None = None) -> PlatformTape:
    """Run the platform side of ``config`` alone: ``PlatformSide.step`` of every cycle, into a
    read-only tape. ``offset_x``: the arm base's offset rX on the platform [m] (default: the
    data file's, what ``PA10Model()`` uses)."""
    if offset_x is None:
        offset_x = PA10Parameters.default().offset_x
    side = PlatformSide(config, float(offset_x))
    n = config.steps + 1
    bases = []
    specific_force, roll_pitch = np.empty((n, 3)), np.empty((n, 2))
    for k in range(n):
        base, specific_force[k], roll_pitch[k] = side.step()
        bases.append(base.freeze())
    specific_force.setflags(write=False)
    roll_pitch.setflags(write=False)
    return PlatformTape(config.platform, float(config.duration_s), config.seed, side.offset_x, tuple(bases),
                        specific_force, roll_pitch)


# -- the arm side: steps 4-6, the sim's and the controller's loops ------------------------------
def sim_loop_config(config: ExperimentConfig) -> SimLoopConfig:
    """The sim node's SimLoopConfig for ``config``: its parameters checked against the node's
    schema (defaults filled in) and mapped as the node maps them."""
    p = sim_node_parameters(config)
    return SimLoopConfig(
        mode=p["mode"], period_ns=period_ns(p["period"]), duration_s=p["duration"], clock_every=p["clock_every"],
        platform=p["platform"], command_timeout_s=p["command_timeout"],
        command_timeout_periods=p["command_timeout_periods"], startup_timeout_s=p["startup_timeout"],
        platform_timeout_s=p["platform_timeout"], safe_command=p["safe_command"])


def loop_settings(config: ExperimentConfig, model: PA10Model) -> LoopSettings:
    """The controller node's LoopSettings for ``config`` (its parameters through the node's schema)."""
    try:
        return controller_settings(controller_parameters(config), model)
    except ValueError as error:
        raise ExperimentError(f"controller parameters: {error}") from error


def arm_plant(config: ExperimentConfig, model: PA10Model) -> ArmPlant:
    """The sim node's plant for ``config``: its PlantConfig, noise seeded by ``config.seed``, at
    rest at q = 0 (reset as the node resets it: the start measurement's noise drawn again)."""
    plant = ArmPlant(model, config.plant_config(), np.random.default_rng(config.seed))
    plant.reset(np.zeros(6))
    return plant


def velocity_mode(config: ExperimentConfig) -> bool:
    """True when the law commands joint velocities (PA10_vel), not torques."""
    return law_spec(config.controller).command == "velocity"


class ArmSide:
    """Steps 4-6 of every cycle: the sim node's ``SimLoop`` on the plant and the controller node's
    ``ControlLoop``, built from the parameters the graph gives those nodes, driven one lockstep
    cycle per ``cycle()`` call; keeps what a bag of the run holds (``run_data``).

    The sim publishes the state t_k (``publish_state``: this object is its ``SimOutputs``), the
    controller answers it with the IMU reading of t_k (a safe command when the law fails or its
    input or output is not plausible, as the node does), the sim integrates t_k -> t_k+1 on the
    base motion of t_k and publishes t_k+1. Time is simulated: no timeout can fire."""

    def __init__(self, config: ExperimentConfig, model: PA10Model) -> None:
        self.config = config
        self.logs: list[tuple[str, str]] = []
        self.control = ControlLoop(loop_settings(config, model), model, self.log)
        self.sim = SimLoop(arm_plant(config, model), sim_loop_config(config), self)
        self.velocity_mode = velocity_mode(config)
        n = config.steps + 1
        self.position, self.velocity, self.effort = np.empty((n, 6)), np.empty((n, 6)), np.empty((n, 6))
        self.q_ref, self.qd_ref, self.torque = np.empty((n, 6)), np.empty((n, 6)), np.empty((n, 6))
        self.gravity = np.empty((n, 3))
        # PA10_vel: the velocity commands (NaN at a safe command, which is a torque)
        self.velocity_command = np.full((n, 6), np.nan) if self.velocity_mode else None
        self.answered = np.ones(n, dtype=bool)   # False: a safe command (no reference published)
        self.safe_reasons: dict[int, str] = {}   # cycle -> why the controller gave the safe command
        self._state: ArmMeasurement | None = None
        self.sim.start(0.0)

    # SimOutputs: where the sim's messages go
    def publish_state(self, t_ns: int, measurement: ArmMeasurement) -> None:
        self._state = measurement

    def publish_clock(self, t_ns: int) -> None:
        return None

    def log(self, level: str, text: str) -> None:
        self.logs.append((level, text))

    @property
    def finished(self) -> bool:
        return self.sim.finished

    def cycle(self, base: BaseMotion, specific_force: np.ndarray, roll_pitch: np.ndarray) -> None:
        """Steps 4-6 of the current cycle k on the platform side's (base motion, IMU reading) of t_k."""
        k, state = self.sim.index, self._state
        if state is None or self.sim.finished:
            raise ExperimentError(f"cycle {k}: the run is over ({self.sim.finish_reason})")
        command = self.answer(k, state, specific_force, roll_pitch)
        self.record(k, state, command)
        self.advance(k, base, command)

    def answer(self, k: int, state: ArmMeasurement, specific_force: np.ndarray, roll_pitch: np.ndarray) -> Command:
        """Step 5: the controller's answer to the state t_k (its node's ControlLoop.step)."""
        command = self.control.step(k * PERIOD_NS, state.position, state.velocity, state.effort,
                                    specific_force, roll_pitch)
        if command is None:
            raise ExperimentError(f"cycle {k}: the controller did not answer the state")
        return command

    def record(self, k: int, state: ArmMeasurement, command: Command) -> None:
        """What the recorder would get of cycle k: the state, the command, the reference and gravity."""
        self.position[k], self.velocity[k], self.effort[k] = state.position, state.velocity, state.effort
        result = command.result
        if result is None:   # the safe command: the node publishes the command only
            self.answered[k] = False
            self.safe_reasons[k] = str(command.safe_reason)
        else:
            self.q_ref[k], self.qd_ref[k] = result.q_desired_rad, result.qd_desired_radps
            self.gravity[k] = result.gravity_base_mps2
        if command.torque_nm is not None:
            self.torque[k] = command.torque_nm
        if command.velocity_radps is not None and self.velocity_command is not None:
            self.velocity_command[k] = command.velocity_radps

    def advance(self, k: int, base: BaseMotion, command: Command) -> None:
        """Steps 6 and 4 of the next cycle: the sim gets the motion and the command of t_k (as
        its node converts them), integrates and publishes the state t_k+1."""
        arm_command = (ArmCommand.velocity(command.velocity_radps) if command.velocity_radps is not None
                       else ArmCommand.torque(command.torque_nm))
        t_ns = k * PERIOD_NS
        self.sim.on_motion(t_ns, base, 0.0)
        self.sim.on_command(t_ns, arm_command, 0.0)

    def run_data(self, imu_acceleration: np.ndarray) -> RunData:
        """The run as a bag of the graph would hold it (``imu_acceleration``: the /base/imu
        specific force per cycle)."""
        config = self.config
        if not self.sim.finished:
            raise ExperimentError(f"run {config.name}: stopped at cycle {self.sim.index} of {config.steps}")
        return recorded_run(config, self.position, self.velocity, self.effort, self.q_ref, self.qd_ref, self.torque,
                            self.gravity, self.answered, self.velocity_command, imu_acceleration)


def recorded_run(config: ExperimentConfig, position: np.ndarray, velocity: np.ndarray, effort: np.ndarray,
                 q_ref: np.ndarray, qd_ref: np.ndarray, torque: np.ndarray, gravity: np.ndarray,
                 answered: np.ndarray, velocity_command: np.ndarray | None, imu_acceleration: np.ndarray) -> RunData:
    """What the recorder of the graph holds of a run, from the per-cycle arrays of states t_0 ..
    t_N (n = steps + 1 rows): the state (position rad, velocity rad/s, effort = applied torque
    N m), the law's reference (rad, rad/s) and gravity estimate (m/s^2, base frame) where it
    answered (``answered`` False: the safe command, no reference published), the torque command
    N m (empty for a velocity-mode law), the velocity commands rad/s of a velocity-mode law (NaN at
    a safe command) and the IMU specific force (m/s^2, platform frame)."""
    n = config.steps + 1
    t_s = np.arange(n) * (PERIOD_NS / NS_PER_S)
    full = bool(answered.all())
    ref_t = t_s if full else t_s[answered]
    return RunData(
        name=config.name, config=config.to_dict(), joint_names=tuple(JOINT_NAMES),
        state_stamp_s=t_s, position=position, velocity=velocity, applied_torque=effort,
        reference_stamp_s=ref_t, reference_position=q_ref if full else q_ref[answered],
        reference_velocity=qd_ref if full else qd_ref[answered],
        command_stamp_s=t_s, command_torque=np.empty((n, 0)) if velocity_mode(config) else torque,
        gravity_stamp_s=ref_t, gravity_estimate=gravity if full else gravity[answered],
        imu_stamp_s=t_s, imu_acceleration=np.array(imu_acceleration, dtype=float),
        command_velocity=velocity_command)


def run_in_process(config: ExperimentConfig, model: PA10Model | None = None,
                   tape: PlatformTape | None = None) -> RunData:
    """Run one experiment without ROS; returns the arrays a bag of the same run would hold.

    ``tape``: the platform side of the run, ``platform_side(config, model.params.offset_x)``
    (computed here when not given; a campaign worker reuses it for every configuration of the
    same platform motion). The numbers are the same bit for bit either way, and the same as
    ``run_interleaved``."""
    model = model or PA10Model()
    offset_x = model.params.offset_x
    if tape is None:
        tape = platform_side(config, offset_x)
    elif tape.key != tape_key(config, offset_x) or tape.steps != config.steps:
        raise ExperimentError(f"platform tape {tape.key} ({tape.steps} steps) does not belong to "
                              f"{tape_key(config, offset_x)} ({config.steps} steps)")
    arm = ArmSide(config, model)
    for base, specific_force, roll_pitch in zip(tape.base, tape.specific_force_platform, tape.roll_pitch_rad):
        arm.cycle(base, specific_force, roll_pitch)
    return arm.run_data(tape.specific_force_platform)


def run_interleaved(config: ExperimentConfig, model: PA10Model | None = None) -> RunData:
    """``run_in_process`` with the platform side stepped in every cycle instead of from a tape
    (the lockstep cycle of docs/ARCHITECTURE.md as the graph runs it); the same numbers."""
    model = model or PA10Model()
    platform, arm = PlatformSide(config, model.params.offset_x), ArmSide(config, model)
    imu = np.empty((config.steps + 1, 3))
    for k in range(config.steps + 1):
        base, imu[k], roll_pitch = platform.step()
        arm.cycle(base, imu[k], roll_pitch)
    return arm.run_data(imu)


__all__ = ["ArmSide", "ExperimentConfig", "ExperimentError", "PlatformSide", "PlatformTape", "arm_plant",
           "controller_names", "loop_settings", "platform_side", "recorded_run", "run_in_process", "run_interleaved",
           "sim_loop_config", "tape_key", "velocity_mode"]
