"""One experiment's configuration and the nodes' parameters it gives, without the lab's objects.

``ExperimentConfig`` (one experiment of the thesis' matrix, checked against the name lists of the
laws, trajectories, platform motions and plant effects), the lab's timing constants, and the
controller's and the sim's node parameters of a configuration (``controller_parameters``,
``sim_parameters``, ``sim_node_parameters``). `pa10 experiment` and the launch files describe a
graph with these alone: this module loads none of the compiled laws, the plant or the model
(their packages load their modules at first use), which ``pa10_lab.lab`` (the in-process lab,
which re-exports these names) does.
"""
from __future__ import annotations

import dataclasses
import functools
import math
import os
from collections.abc import Iterable
from dataclasses import dataclass
from importlib import resources
from typing import Any

import numpy as np

from cuesim_bridge import platform_trajectory_names
from pa10_controllers import canonical_name, trajectory_names
from pa10_dynamics import JOINT_NAMES
from pa10_graph import ParameterSchema, SchemaError
from pa10_sim import EFFECTS, PLANT_PRESETS, PlantConfig, PlantError, load_plant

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
            # (the laws' registry and the node's schema load the compiled kernels: only when asked)
            from pa10_controllers.parameters import settings as controller_settings
            from pa10_controllers.registry import make_controller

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



# -- the nodes' parameters of a configuration -------------------------------------------------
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



def sim_node_parameters(config: ExperimentConfig, *, realtime: bool = False) -> dict[str, Any]:
    """The sim node's parameters for ``config`` checked against its schema, defaults filled in;
    ExperimentError naming the parameter otherwise."""
    try:
        return dict(_sim_schema().validate(sim_parameters(config, realtime=realtime)))
    except SchemaError as error:
        raise ExperimentError(f"pa10_sim parameters: {error}") from error
