"""The lab in one process: the very objects the graph's nodes wrap, stepped in the lockstep order.

One ``ExperimentConfig`` describes an experiment; ``run_in_process(config)`` runs it without DDS
(campaigns, model evaluation, tests) and ``graph_nodes(config)`` gives the node processes and
parameters of the same experiment for ``pa10 experiment`` (in pa10_bringup.graph). Both use the same seeds and the same
library calls in the order of docs/ARCHITECTURE.md, so a campaign run and a graph run of one
configuration give the same numbers (tests/pa10_bringup/test_graph.py).

One cycle k, t_k = k * 2 ms:
  1. the bridge's commands stamped <= t_k + send-ahead go to the platform emulator (33 Hz);
  2. the emulator gives the true platform-centre motion at t_k;
  3. the base sensors sample it (1 kHz ADC, moving average) and serve the IMU reading of t_k;
  4. the arm's measurement at t_k (encoder, velocity, torque noise);
  5. the controller answers state t_k with the IMU reading of t_k;
  6. the plant integrates t_k -> t_k+1 under that command, on the base motion of t_k.

Steps 1-3 (and the arm-base motion built from step 2) are open loop: they depend on (platform,
duration_s, seed) and the arm base's offset on the platform, never on the controller or the arm.
``platform_side(config)`` runs them alone, with the same objects in the same order, into a
read-only ``PlatformTape``; ``run_in_process`` then steps 4-6 on it. A campaign worker runs every
configuration of one platform motion on one tape (campaign.worker_tape); the numbers are the same
bit for bit as the interleaved cycle (tests/pa10_lab/test_lab_tape.py).
"""
from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from base_sensors import BaseSensorFilter, SensorConfig, SimulatedAdcSource
from cuesim_bridge import PlatformEmulator, make_platform_trajectory, platform_trajectory_names
from cuesim_bridge.commander import PlatformCommander
from cuesim_bridge.config import LinkTiming
from pa10_controllers import (
    LawSwitch,
    canonical_name,
    controller_names,
    load_data,
    make_controller,
    make_trajectory,
    trajectory_names,
)
from pa10_controllers import spec as law_spec
from pa10_dynamics import JOINT_NAMES, BaseMotion, PA10Model, PA10Parameters
from pa10_metrics.run import RunData
from pa10_sim import EFFECTS, ArmCommand, ArmPlant, PlantConfig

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
EMULATOR_LEAD_PERIODS = 10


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
    pa10_sim.EFFECTS, None = the documented defaults, () = a clean plant); controller_params:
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
        params = tuple(sorted((str(k), tuple(v) if isinstance(v, (list, tuple, np.ndarray)) else v)
                              for k, v in dict(self.controller_params).items()))
        object.__setattr__(self, "controller_params", params)
        if params:
            try:
                law_params: dict[str, Any] = dict(params)
                make_controller(self.controller, **law_params)
            except (TypeError, ValueError) as error:
                raise ExperimentError(f"controller_params {dict(params)}: {error}") from error
        if not self.name:
            object.__setattr__(self, "name", f"{self.controller}__{self.platform}__{self.arm}__s{self.seed}")

    @property
    def steps(self) -> int:
        """Number of control cycles: states t_0 .. t_N with N = duration / period."""
        return round(self.duration_s * NS_PER_S / PERIOD_NS)

    def plant_config(self) -> PlantConfig:
        if self.plant_effects is None:
            return PlantConfig.default()
        return PlantConfig.default().without(*[e for e in EFFECTS if e not in self.plant_effects])

    def to_dict(self) -> dict[str, Any]:
        """The configuration a bag stores (`/experiment/config`), JSON-friendly."""
        d = dataclasses.asdict(self)
        d["duration"] = d.pop("duration_s")
        d["plant"] = {"effects": list(self.plant_config().active_effects()),
                      "defaults": self.plant_effects is None}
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
                   controller_params=tuple(d.get("controller_params", {}).items()))


@dataclass
class LabParts:
    """The library objects of one experiment, built exactly as the nodes build them."""

    model: PA10Model
    plant: ArmPlant
    commander: PlatformCommander
    emulator: PlatformEmulator
    sensors: BaseSensorFilter
    law: LawSwitch
    send_ahead_ns: int
    extra: dict[str, Any] = field(default_factory=dict)


def _platform_parts(config: ExperimentConfig) -> tuple[PlatformCommander, PlatformEmulator, BaseSensorFilter]:
    """The platform side's objects, built exactly as the bridge, emulator and base-sensor nodes
    build them: (commander, emulator, calibrated sensors)."""
    trajectory = make_platform_trajectory(config.platform, duration=config.duration_s, seed=config.seed)
    timing = LinkTiming.default()
    commander, emulator = PlatformCommander(trajectory, timing=timing), PlatformEmulator()
    sensor_config = SensorConfig.load()
    source = SimulatedAdcSource(np.random.default_rng(config.seed + SENSOR_SEED_OFFSET), sensor_config)
    sensors = BaseSensorFilter(source)
    sensors.calibrate(-sensor_config.sample_period_s)  # zero reference before t = 0, as the node does
    return commander, emulator, sensors


def _arm_parts(config: ExperimentConfig, model: PA10Model) -> tuple[ArmPlant, LawSwitch]:
    """The arm side's objects, built as the sim and controller nodes build them: (plant, law)."""
    plant = ArmPlant(model, config.plant_config(), np.random.default_rng(config.seed))
    plant.reset(np.zeros(6))
    data = load_data()
    reference = make_trajectory(config.arm, joint=config.arm_joint, q0_rad=plant.measure().position,
                                ramp_time_s=float(data["trajectories"]["ramp_time_s"]))
    law = LawSwitch(make_controller(config.controller, model, reference, **dict(config.controller_params)),
                    float(data["switching"]["blend_time_s"]))
    return plant, law


def build_parts(config: ExperimentConfig, model: PA10Model | None = None) -> LabParts:
    model = model or PA10Model()
    plant, law = _arm_parts(config, model)
    commander, emulator, sensors = _platform_parts(config)
    return LabParts(model, plant, commander, emulator, sensors, law, round(SEND_AHEAD_S * NS_PER_S))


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
    """Run the platform side of ``config`` alone: steps 1-3 of every cycle (module docstring) and
    the arm-base motion of the cycle, with the very objects and calls of the nodes, in their
    order. ``offset_x``: the arm base's offset rX on the platform [m] (default: the data file's,
    what ``PA10Model()`` uses)."""
    if offset_x is None:
        offset_x = PA10Parameters.default().offset_x
    offset_x = float(offset_x)
    commander, emulator, sensors = _platform_parts(config)
    send_ahead_ns = round(SEND_AHEAD_S * NS_PER_S)
    n = config.steps + 1
    bases = []
    readings = np.empty((n, 5))
    source = sensors.source
    assert isinstance(source, SimulatedAdcSource)  # the lab's sensors read the true motion
    for k in range(n):
        t_ns = k * PERIOD_NS
        for command in commander.due(t_ns + send_ahead_ns):
            emulator.command(command.stamp_ns / NS_PER_S, command.result.pose)
        motion = emulator.motion(t_ns / NS_PER_S)
        source.observe(t_ns / NS_PER_S, motion.rotation_platform_in_world,
                       motion.linear_acceleration_in_world)
        reading = sensors.read(t_ns / NS_PER_S)
        bases.append(BaseMotion.from_platform(
            motion.rotation_platform_in_world, motion.position_platform_in_world,
            motion.linear_velocity_in_world, motion.angular_velocity_in_world,
            motion.linear_acceleration_in_world, motion.angular_acceleration_in_world,
            offset_x=offset_x).freeze())
        readings[k, :3] = reading.specific_force_platform
        readings[k, 3], readings[k, 4] = reading.roll_rad, reading.pitch_rad
    specific_force, roll_pitch = readings[:, :3].copy(), readings[:, 3:].copy()
    specific_force.setflags(write=False)
    roll_pitch.setflags(write=False)
    return PlatformTape(config.platform, float(config.duration_s), config.seed, offset_x, tuple(bases),
                        specific_force, roll_pitch)


def run_in_process(config: ExperimentConfig, model: PA10Model | None = None,
                   tape: PlatformTape | None = None) -> RunData:
    """Run one experiment without ROS; returns the arrays a bag of the same run would hold.

    ``tape``: the platform side of the run, ``platform_side(config, model.params.offset_x)``
    (computed here when not given; a campaign worker reuses it for every configuration of the
    same platform motion). The numbers are the same bit for bit either way."""
    model = model or PA10Model()
    offset_x = model.params.offset_x
    if tape is None:
        tape = platform_side(config, offset_x)
    elif tape.key != tape_key(config, offset_x) or tape.steps != config.steps:
        raise ExperimentError(f"platform tape {tape.key} ({tape.steps} steps) does not belong to "
                              f"{tape_key(config, offset_x)} ({config.steps} steps)")
    plant, law = _arm_parts(config, model)
    n = config.steps + 1
    t_s = np.arange(n) * (PERIOD_NS / NS_PER_S)
    position, velocity, effort = np.empty((n, 6)), np.empty((n, 6)), np.empty((n, 6))
    q_ref, qd_ref = np.empty((n, 6)), np.empty((n, 6))
    torque = np.empty((n, 6))
    gravity = np.empty((n, 3))
    velocity_mode = law_spec(config.controller).command == "velocity"
    bases, specific_force, roll_pitch = tape.base, tape.specific_force_platform, tape.roll_pitch_rad
    for k in range(n):
        t_ns = k * PERIOD_NS
        m = plant.measure()
        # steps 1-3 of the cycle are the tape's row k; 4-6 as the sim and controller nodes do them
        result = law.compute(t_ns / NS_PER_S, m.position, m.velocity, specific_force[k], roll_pitch[k])
        position[k], velocity[k], effort[k] = m.position, m.velocity, m.effort
        q_ref[k], qd_ref[k], torque[k] = result.q_desired_rad, result.qd_desired_radps, result.torque_nm
        gravity[k] = result.gravity_base_mps2
        if k == n - 1:
            break  # the last state is answered but not integrated (the sim stops at t_N)
        command = (ArmCommand.velocity(result.velocity_command_radps) if velocity_mode
                   else ArmCommand.torque(result.torque_nm))
        plant.step(command, bases[k], PERIOD_NS / NS_PER_S)
    return RunData(
        name=config.name, config=config.to_dict(), joint_names=tuple(JOINT_NAMES),
        state_stamp_s=t_s, position=position, velocity=velocity, applied_torque=effort,
        reference_stamp_s=t_s, reference_position=q_ref, reference_velocity=qd_ref,
        command_stamp_s=t_s, command_torque=np.empty((n, 0)) if velocity_mode else torque,
        gravity_stamp_s=t_s, gravity_estimate=gravity, imu_stamp_s=t_s, imu_acceleration=specific_force.copy(),
    )


def config_json(config: ExperimentConfig, parameters: dict[str, Any] | None = None) -> str:
    d = config.to_dict()
    if parameters:
        d["parameters"] = parameters
    return json.dumps(d, sort_keys=True)


__all__ = ["ExperimentConfig", "ExperimentError", "LabParts", "PlatformTape", "build_parts", "config_json",
           "controller_names", "platform_side", "run_in_process", "tape_key"]
