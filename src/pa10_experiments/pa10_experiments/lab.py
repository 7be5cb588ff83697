"""The lab in one process: the very objects the graph's nodes wrap, stepped in the lockstep order.

One ``ExperimentConfig`` describes an experiment; ``run_in_process(config)`` runs it without DDS
(campaigns, model evaluation, tests) and ``graph_nodes(config)`` gives the node processes and
parameters of the same experiment for ``pa10 experiment``. Both use the same seeds and the same
library calls in the order of docs/ARCHITECTURE.md, so a campaign run and a graph run of one
configuration give the same numbers (tests/pa10_experiments/test_campaign_vs_graph.py).

One cycle k, t_k = k * 2 ms:
  1. the bridge's commands stamped <= t_k + send-ahead go to the platform emulator (33 Hz);
  2. the emulator gives the true platform-centre motion at t_k;
  3. the base sensors sample it (1 kHz ADC, moving average) and serve the IMU reading of t_k;
  4. the arm's measurement at t_k (encoder, velocity, torque noise);
  5. the controller answers state t_k with the IMU reading of t_k;
  6. the plant integrates t_k -> t_k+1 under that command, on the base motion of t_k.
"""
from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass, field

import numpy as np
from base_sensors import BaseSensorFilter, SensorConfig, SimulatedAdcSource
from cuesim_bridge import PlatformEmulator, make_platform_trajectory, platform_trajectory_names
from cuesim_bridge.commander import PlatformCommander
from cuesim_bridge.config import LinkTiming
from pa10_controllers import (LawSwitch, canonical_name, controller_names, load_data, make_controller,
                              make_trajectory, trajectory_names)
from pa10_controllers import spec as law_spec
from pa10_dynamics import JOINT_NAMES, BaseMotion, PA10Model
from pa10_sim import EFFECTS, ArmCommand, ArmPlant, PlantConfig

from .analysis import RunData

PERIOD_NS = 2_000_000  # 500 Hz control (thesis section 5.2)
NS_PER_S = 1_000_000_000
# Seeds of the separate noise sources, derived from the experiment's one seed (same in the graph).
SENSOR_SEED_OFFSET = 1
# The bridge sends each platform command this long before its stamp (its `send_ahead` parameter,
# passed explicitly to the graph so both paths use this one value).
SEND_AHEAD_S = 0.03


class ExperimentError(ValueError):
    """A configuration that names something that does not exist, or an impossible value."""


def _choose(kind: str, name: str, valid) -> str:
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
    plant_effects: tuple | None = None
    name: str = ""
    controller_params: tuple = ()

    def __post_init__(self):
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
                make_controller(self.controller, **dict(params))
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

    def to_dict(self) -> dict:
        """The configuration a bag stores (`/experiment/config`), JSON-friendly."""
        d = dataclasses.asdict(self)
        d["duration"] = d.pop("duration_s")
        d["plant"] = {"effects": list(self.plant_config().active_effects()),
                      "defaults": self.plant_effects is None}
        d.pop("plant_effects")
        d["controller_params"] = {k: list(v) if isinstance(v, tuple) else v for k, v in self.controller_params}
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "ExperimentConfig":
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
    extra: dict = field(default_factory=dict)


def build_parts(config: ExperimentConfig, model: PA10Model | None = None) -> LabParts:
    model = model or PA10Model()
    plant = ArmPlant(model, config.plant_config(), np.random.default_rng(config.seed))
    plant.reset(np.zeros(6))
    trajectory = make_platform_trajectory(config.platform, duration=config.duration_s, seed=config.seed)
    timing = LinkTiming.default()
    commander, emulator = PlatformCommander(trajectory, timing=timing), PlatformEmulator()
    sensor_config = SensorConfig.load()
    source = SimulatedAdcSource(np.random.default_rng(config.seed + SENSOR_SEED_OFFSET), sensor_config)
    sensors = BaseSensorFilter(source)
    sensors.calibrate(-sensor_config.sample_period_s)  # zero reference before t = 0, as the node does
    data = load_data()
    reference = make_trajectory(config.arm, joint=config.arm_joint, q0_rad=plant.measure().position,
                                ramp_time_s=float(data["trajectories"]["ramp_time_s"]))
    law = LawSwitch(make_controller(config.controller, model, reference, **dict(config.controller_params)),
                    float(data["switching"]["blend_time_s"]))
    return LabParts(model, plant, commander, emulator, sensors, law, round(SEND_AHEAD_S * NS_PER_S))


def run_in_process(config: ExperimentConfig, model: PA10Model | None = None) -> RunData:
    """Run one experiment without ROS; returns the arrays a bag of the same run would hold."""
    parts = build_parts(config, model)
    n = config.steps + 1
    offset_x = parts.model.params.offset_x
    t_s = np.arange(n) * (PERIOD_NS / NS_PER_S)
    position, velocity, effort = np.empty((n, 6)), np.empty((n, 6)), np.empty((n, 6))
    q_ref, qd_ref = np.empty((n, 6)), np.empty((n, 6))
    torque = np.empty((n, 6))
    gravity, imu = np.empty((n, 3)), np.empty((n, 3))
    velocity_mode = law_spec(config.controller).command == "velocity"
    for k in range(n):
        t_ns = k * PERIOD_NS
        for command in parts.commander.due(t_ns + parts.send_ahead_ns):
            parts.emulator.command(command.stamp_ns / NS_PER_S, command.result.pose)
        motion = parts.emulator.motion(t_ns / NS_PER_S)
        parts.sensors.source.observe(t_ns / NS_PER_S, motion.rotation_platform_in_world,
                                     motion.linear_acceleration_in_world)
        reading = parts.sensors.read(t_ns / NS_PER_S)
        base = BaseMotion.from_platform(motion.rotation_platform_in_world, motion.position_platform_in_world,
                                        motion.linear_velocity_in_world, motion.angular_velocity_in_world,
                                        motion.linear_acceleration_in_world, motion.angular_acceleration_in_world,
                                        offset_x=offset_x)
        m = parts.plant.measure()
        result = parts.law.compute(t_ns / NS_PER_S, m.position, m.velocity, reading.specific_force_platform,
                                   np.array([reading.roll_rad, reading.pitch_rad]))
        position[k], velocity[k], effort[k] = m.position, m.velocity, m.effort
        q_ref[k], qd_ref[k], torque[k] = result.q_desired_rad, result.qd_desired_radps, result.torque_nm
        gravity[k], imu[k] = result.gravity_base_mps2, reading.specific_force_platform
        if k == n - 1:
            break  # the last state is answered but not integrated (the sim stops at t_N)
        command = (ArmCommand.velocity(result.velocity_command_radps) if velocity_mode
                   else ArmCommand.torque(result.torque_nm))
        parts.plant.step(command, base, PERIOD_NS / NS_PER_S)
    return RunData(
        name=config.name, config=config.to_dict(), joint_names=tuple(JOINT_NAMES),
        state_stamp_s=t_s, position=position, velocity=velocity, applied_torque=effort,
        reference_stamp_s=t_s, reference_position=q_ref, reference_velocity=qd_ref,
        command_stamp_s=t_s, command_torque=np.empty((n, 0)) if velocity_mode else torque,
        gravity_stamp_s=t_s, gravity_estimate=gravity, imu_stamp_s=t_s, imu_acceleration=imu,
    )


def config_json(config: ExperimentConfig, parameters: dict | None = None) -> str:
    d = config.to_dict()
    if parameters:
        d["parameters"] = parameters
    return json.dumps(d, sort_keys=True)


__all__ = ["ExperimentConfig", "ExperimentError", "LabParts", "build_parts", "config_json", "controller_names",
           "run_in_process"]


# -- the same experiment as a ROS graph -------------------------------------------------------
def graph_nodes(config: ExperimentConfig, *, realtime: bool = False, emulator_port: int = 47800,
                bridge_port: int = 47801):
    """NodeSpecs of the experiment's graph (namespaces /pa10, /platform, /base), the clock source
    (pa10_sim) last. Parameters come from the configuration, with the seeds of run_in_process."""
    from .launch import NodeSpec

    sim_time = {"use_sim_time": True}
    effects = set(config.plant_config().active_effects())
    plant = {f"plant.{effect}": effect in effects for effect in EFFECTS}
    return [
        NodeSpec("pa10_controller", "pa10_controllers.node:main", "/pa10",
                 {**sim_time, "controller": config.controller, "trajectory": config.arm,
                  "trajectory_joint": config.arm_joint,
                  **{k: [float(x) for x in v] if isinstance(v, tuple) else v for k, v in config.controller_params}}),
        NodeSpec("base_sensors", "base_sensors.node:main", "/base",
                 {**sim_time, "seed": config.seed + SENSOR_SEED_OFFSET}),
        NodeSpec("cuesim_emulator", "cuesim_bridge.emulator_node:main", "/platform",
                 {**sim_time, "port": emulator_port, "peer_port": bridge_port}),
        NodeSpec("cuesim_bridge", "cuesim_bridge.bridge_node:main", "/platform",
                 {**sim_time, "trajectory": config.platform, "seed": config.seed, "duration": float(config.duration_s),
                  "port": bridge_port, "emulator_port": emulator_port, "send_ahead": SEND_AHEAD_S}),
        NodeSpec("pa10_sim", "pa10_sim.node:main", "/pa10",
                 {"mode": "realtime" if realtime else "lockstep", "platform": True, "seed": config.seed,
                  "duration": float(config.duration_s), **plant}),
    ]
