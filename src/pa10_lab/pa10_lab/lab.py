"""The lab in one process: the very objects the graph's nodes wrap, stepped in the lockstep order.

One ``ExperimentConfig`` describes an experiment; ``run_in_process(config)`` runs it without DDS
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

import dataclasses
import functools
import json
import math
import os
from collections.abc import Iterable
from dataclasses import dataclass
from importlib import resources
from typing import Any

import numpy as np

from base_sensors import BaseSensorFilter, BaseSensorReading, SensorConfig, SimulatedAdcSource
from cuesim_bridge import PlatformEmulator, PlatformMotion, make_platform_trajectory, platform_trajectory_names
from cuesim_bridge.commander import PlatformCommander
from cuesim_bridge.config import LinkTiming
from pa10_controllers import canonical_name, controller_names, make_controller, trajectory_names
from pa10_controllers import spec as law_spec
from pa10_controllers.loop import Command, ControlLoop, LoopSettings
from pa10_controllers.parameters import settings as controller_settings
from pa10_dynamics import JOINT_NAMES, BaseMotion, PA10Model, PA10Parameters
from pa10_graph import ParameterSchema, SchemaError, period_ns
from pa10_metrics.run import RunData
from pa10_sim import EFFECTS, PLANT_PRESETS, ArmCommand, ArmMeasurement, ArmPlant, PlantConfig, PlantError, load_plant
from pa10_sim.scheduler import SimLoop, SimLoopConfig

from .errors import ExperimentError

PERIOD_NS = 2_000_000  # 500 Hz control (thesis section 5.2)
NS_PER_S = 1_000_000_000
# Seeds of the separate noise sources, derived from the experiment's one seed (same in the graph).
SENSOR_SEED_OFFSET = 1
# The bridge sends each platform command this long before its stamp (its `send_ahead` parameter,
# passed explicitly to the graph so both paths use this one value).
SEND_AHEAD_S = 0.03
# A lockstep graph publishes /clock every CLOCK_EVERY arm periods (pa10_sim `clock_every`): its
# nodes pair messages by stamp, so a 100 Hz clock spares six processes a callback per 2 ms step.
# The platform emulator publishes its (open-loop) motion EMULATOR_LEAD_PERIODS periods ahead of
# /clock (cuesim_emulator `lead`, >= CLOCK_EVERY), so the platform side never holds the arm loop up.
CLOCK_EVERY = 5
# The platform side runs ahead of the arm: the launcher gives it a lower priority than the sim and
# the controller, whose 2 ms loop is the critical path.
PLATFORM_SIDE_NICE = 5
# In real time the sim and the controller, the 2 ms loop itself, run SCHED_FIFO where permitted, as
# a real-time control loop would (both block between messages; the kernel's RT throttling applies).
LOOP_FIFO_PRIORITY = 10
# ... and the platform side's processes (base sensors, emulator, bridge) SCHED_FIFO below them: the
# controller needs each state's IMU sample in time, and under the normal scheduler (niced) they
# lose the CPU to anything else on the machine, the SCHED_FIFO loop first (measured, bench_graph
# 2026-12-17 14:34: the law answered 51.5 % of the states on 2 loaded cores).
PLATFORM_FIFO_PRIORITY = 5
EMULATOR_LEAD_PERIODS = 10
# Lockstep: how long (wall) the controller waits for a state's IMU sample (its sensor_timeout_s
# under stamp pairing) before it answers with its safe command. Simulated time stands still while
# it waits, so a long wait changes no number, and a dead base-sensor node still gets the arm its
# safe command, only later in wall time; the node's 0.5 s default (its meaning in real time: the
# oldest sample it pairs) turned a starved base-sensor process into a safe command and a run that
# no longer equalled the campaign (an IMU sample 0.5-0.66 s late, two graphs on 2 cores,
# 2026-12-18). Below the sim's command_timeout (3 s, pa10_sim/node.params.yaml), so that the
# controller's safe command, not the sim's, answers a state whose IMU sample never comes.
LOCKSTEP_SENSOR_TIMEOUT_S = 2.0


@functools.lru_cache(maxsize=1)
def _default_plant() -> PlantConfig:
    """pa10_sim's documented default plant (data/plant.yaml), read once per process (frozen)."""
    return PlantConfig.default()


@functools.lru_cache(maxsize=64)
def _plant_of(spec: str, stamp: tuple[int, int] | None) -> PlantConfig:
    """The plant of a preset name or file (``stamp``: the file's mtime and size, so that a
    rewritten file is read again), read once per process and version."""
    return load_plant(spec)


def plant_of(spec: str | None) -> PlantConfig:
    """The plant of ``ExperimentConfig.plant`` (None: the documented default); ExperimentError
    naming the file or the valid presets for a bad one."""
    if spec is None:
        return _default_plant()
    stamp = None
    if spec not in PLANT_PRESETS:
        try:
            st = os.stat(spec)
            stamp = (st.st_mtime_ns, st.st_size)
        except OSError:
            pass  # load_plant names the problem
    try:
        return _plant_of(spec, stamp)
    except PlantError as error:
        raise ExperimentError(str(error)) from None


def _choose(kind: str, name: str, valid: Iterable[str]) -> str:
    valid = list(valid)
    if name not in valid:
        raise ExperimentError(f"unknown {kind} {name!r}; valid: {', '.join(valid)}")
    return name


@dataclass(frozen=True)
class ExperimentConfig:
    """One experiment of the thesis' matrix (section 8.3) and everything that makes it repeatable.

    controller: a law of pa10_controllers (thesis names and aliases accepted, stored canonical);
    arm: reference trajectory (ssine, sine, sstep, dstep, asinestep, hold); arm_joint: the
    stepping joint of asinestep; platform: disturbance trajectory of cuesim_bridge; duration_s:
    simulated seconds; seed: every noise; plant_effects: the plant's effects switched on (names of
    pa10_sim.EFFECTS, None = the documented defaults, () = a clean plant); plant: the plant those
    effects are switched on in, a preset name of pa10_sim.PLANT_PRESETS or a plant file (stored as
    an absolute path; None = the default plant, pa10_sim/data/plant.yaml); controller_params:
    (name, value) pairs overriding the law's thesis defaults (ControllerConfig fields, e.g.
    ("adaptation_start_mps2", (5.66, -5.66, -5.66)), the deliberately wrong start of Figs. 8.10-8.13),
    which the graph passes as the controller node's parameters of the same names.
    """

    controller: str = "grv_frc_PD"
    arm: str = "sine"
    platform: str = "zero"
    duration_s: float = 20.0
    seed: int = 0
    arm_joint: str = "E1"
    plant_effects: tuple[str, ...] | None = None
    name: str = ""
    controller_params: tuple[tuple[str, Any], ...] = ()
    plant: str | None = None

    def __post_init__(self) -> None:
        try:
            object.__setattr__(self, "controller", canonical_name(self.controller))
        except ValueError as error:
            raise ExperimentError(str(error)) from error
        _choose("arm trajectory", self.arm, trajectory_names())
        _choose("platform trajectory", self.platform, platform_trajectory_names())
        _choose("arm joint", self.arm_joint, JOINT_NAMES)
        if not (isinstance(self.duration_s, (int, float)) and math.isfinite(self.duration_s) and self.duration_s > 0):
            raise ExperimentError(f"duration_s must be a finite number > 0, got {self.duration_s!r}")
        if not (isinstance(self.seed, int) and self.seed >= 0):
            raise ExperimentError(f"seed must be an integer >= 0, got {self.seed!r}")
        if self.plant_effects is not None:
            effects = tuple(self.plant_effects)
            for effect in effects:
                _choose("plant effect", effect, EFFECTS)
            object.__setattr__(self, "plant_effects", effects)
        if self.plant is not None:
            if not isinstance(self.plant, str) or not self.plant:
                raise ExperimentError(f"plant must be a preset name or a plant file, got {self.plant!r}")
            if self.plant not in PLANT_PRESETS:
                object.__setattr__(self, "plant", os.path.abspath(self.plant))
            plant_of(self.plant)  # refused here, before any run starts
        params = tuple(sorted((str(k), tuple(v) if isinstance(v, (list, tuple, np.ndarray)) else v)
                              for k, v in dict(self.controller_params).items()))
        object.__setattr__(self, "controller_params", params)
        if params:
            try:
                law_params: dict[str, Any] = dict(params)
                make_controller(self.controller, **law_params)
                # and as the controller node takes them: its schema's ranges, limits on the model
                controller_settings(controller_parameters(self))
            except (TypeError, ValueError) as error:
                raise ExperimentError(f"controller_params {dict(params)}: {error}") from error
        if not self.name:
            object.__setattr__(self, "name", f"{self.controller}__{self.platform}__{self.arm}__s{self.seed}")

    @property
    def steps(self) -> int:
        """Number of control cycles: states t_0 .. t_N with N = duration / period."""
        return round(self.duration_s * NS_PER_S / PERIOD_NS)

    def plant_config(self) -> PlantConfig:
        plant = plant_of(self.plant)
        if self.plant_effects is None:
            return plant
        return plant.without(*[e for e in EFFECTS if e not in self.plant_effects])

    def to_dict(self) -> dict[str, Any]:
        """The configuration a bag stores (`/experiment/config`), JSON-friendly."""
        d = dataclasses.asdict(self)
        d["duration"] = d.pop("duration_s")
        d["plant"] = {"effects": list(self.plant_config().active_effects()),
                      "defaults": self.plant_effects is None, "file": self.plant}
        d.pop("plant_effects")
        d["controller_params"] = {k: list(v) if isinstance(v, tuple) else v for k, v in self.controller_params}
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> ExperimentConfig:
        plant = d.get("plant", {})
        effects = None if plant.get("defaults", True) else plant.get("effects")
        return cls(controller=d["controller"], arm=d["arm"], platform=d["platform"],
                   duration_s=float(d["duration"]), seed=int(d["seed"]), arm_joint=d.get("arm_joint", "E1"),
                   plant_effects=None if effects is None else tuple(effects), name=d.get("name", ""),
                   controller_params=tuple(d.get("controller_params", {}).items()), plant=plant.get("file"))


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
def controller_parameters(config: ExperimentConfig, *, realtime: bool = False,
                          fixed_base: bool = False) -> dict[str, Any]:
    """The parameters of the controller node for ``config`` (what the graph passes it): lockstep on
    the platform pairs each state with the IMU sample of its stamp and waits for it up to
    LOCKSTEP_SENSOR_TIMEOUT_S; real time, or a fixed base (no IMU), takes the latest sample."""
    stamp = not (realtime or fixed_base)
    return {"use_sim_time": True, "controller": config.controller, "trajectory": config.arm,
            "trajectory_joint": config.arm_joint, "imu_pairing": "stamp" if stamp else "latest",
            **({"sensor_timeout_s": LOCKSTEP_SENSOR_TIMEOUT_S} if stamp else {}),
            **{k: [float(x) for x in v] if isinstance(v, tuple) else v for k, v in config.controller_params}}


def sim_parameters(config: ExperimentConfig, *, realtime: bool = False, fixed_base: bool = False) -> dict[str, Any]:
    """The parameters of the arm simulator node for ``config`` (what the graph passes it)."""
    effects = set(config.plant_config().active_effects())
    return {"mode": "realtime" if realtime else "lockstep", "platform": not fixed_base, "seed": config.seed,
            "clock_every": CLOCK_EVERY, "duration": float(config.duration_s), "plant_file": config.plant or "",
            **{f"plant.{effect}": effect in effects for effect in EFFECTS}}


@functools.lru_cache(maxsize=1)
def _sim_schema() -> ParameterSchema:
    return ParameterSchema.load(str(resources.files("pa10_sim").joinpath("node.params.yaml")))


def sim_loop_config(config: ExperimentConfig) -> SimLoopConfig:
    """The sim node's SimLoopConfig for ``config``: its parameters checked against the node's
    schema (defaults filled in) and mapped as the node maps them."""
    try:
        p: dict[str, Any] = dict(_sim_schema().validate(sim_parameters(config)))
    except SchemaError as error:
        raise ExperimentError(f"pa10_sim parameters: {error}") from error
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


def config_json(config: ExperimentConfig, parameters: dict[str, Any] | None = None) -> str:
    d = config.to_dict()
    if parameters:
        d["parameters"] = parameters
    return json.dumps(d, sort_keys=True)


__all__ = ["ArmSide", "ExperimentConfig", "ExperimentError", "PlatformSide", "PlatformTape", "arm_plant",
           "config_json", "controller_names", "controller_parameters", "loop_settings", "platform_side",
           "recorded_run", "run_in_process", "run_interleaved", "sim_loop_config", "sim_parameters", "tape_key",
           "velocity_mode"]
