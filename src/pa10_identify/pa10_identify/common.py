"""What the identification experiments share: the error, the data file, the simulated arm, the
joint-holding law and the recorder of one run (a ``pa10_metrics.RunData``, the one run type).

Units: joint side, rad, rad/s, N m; time s (sim time, 2 ms control period).
"""
from __future__ import annotations

import functools
import os
from collections.abc import Iterable, Mapping
from dataclasses import replace
from importlib import resources
from typing import Any

import numpy as np
import numpy.typing as npt
import yaml

from pa10_controllers import load_data as controller_data
from pa10_dynamics import JOINT_NAMES, FrictionTable, PA10Model, PA10Parameters
from pa10_metrics.run import RunData
from pa10_sim import EFFECTS, ArmCommand, ArmMeasurement, ArmPlant, PlantConfig

PERIOD_S = 0.002  # 500 Hz control (thesis section 5.2), the rate every run is recorded at


class IdentifyError(ValueError):
    """An identification input (bag, run, option) that cannot be used; the message says why."""


@functools.cache
def settings() -> dict[str, Any]:
    """The parsed data/identify.yaml (sections friction, motor_inertia, check)."""
    text = resources.files("pa10_identify").joinpath("data/identify.yaml").read_text()
    document: dict[str, Any] = yaml.safe_load(text)
    return document


def joint_index(name: str) -> int:
    """Index of joint ``name`` (S1 .. W2); IdentifyError listing the valid names otherwise."""
    if name not in JOINT_NAMES:
        raise IdentifyError(f"unknown joint {name!r}; valid: {', '.join(JOINT_NAMES)}")
    return JOINT_NAMES.index(name)


def parse_joints(text: str) -> tuple[str, ...]:
    """'S1,E1' -> ('S1', 'E1'), each checked, in the order of JOINT_NAMES, no duplicates."""
    names = [part.strip() for part in str(text).split(",") if part.strip()]
    if not names:
        raise IdentifyError(f"no joint named in {text!r}; valid: {', '.join(JOINT_NAMES)}")
    for name in names:
        joint_index(name)
    return tuple(name for name in JOINT_NAMES if name in names)


def load_motor_inertia(path: str | os.PathLike[str]) -> np.ndarray:
    """(6,) k^2 I_m [kg m^2, joint side] from a YAML file ``S1: 2.5`` ... (all six joints)."""
    try:
        with open(path, encoding="utf-8") as stream:
            document = yaml.safe_load(stream)
    except (OSError, yaml.YAMLError) as error:
        raise IdentifyError(f"motor inertia file {path}: cannot read: {error}") from None
    if not isinstance(document, dict):
        raise IdentifyError(f"motor inertia file {path}: expected a mapping S1: ... W2: [kg m^2]")
    missing = [name for name in JOINT_NAMES if name not in document]
    if missing:
        raise IdentifyError(f"motor inertia file {path}: no value for joint(s) {missing}")
    values = []
    for name in JOINT_NAMES:
        try:
            value = float(document[name])
        except (TypeError, ValueError):
            raise IdentifyError(f"motor inertia file {path}: {name} is not a number: "
                                f"{document[name]!r}") from None
        if not (np.isfinite(value) and value >= 0.0):
            raise IdentifyError(f"motor inertia file {path}: {name} must be finite and >= 0, "
                                f"got {value}")
        values.append(value)
    return np.array(values)


def model_with(friction: FrictionTable | None = None,
               motor_inertia: np.ndarray | None = None) -> PA10Model:
    """The thesis model with another friction table and/or reflected motor inertias (6,)."""
    params = PA10Parameters.load() if motor_inertia is None else PA10Parameters.load(
        motor_inertia=np.asarray(motor_inertia, dtype=float))
    return PA10Model(params=params, friction=friction)


def simulated_plant(seed: int = 0, friction: FrictionTable | None = None,
                    motor_inertia: np.ndarray | None = None, without: Iterable[str] = ()) -> ArmPlant:
    """The simulated arm of ``--simulate``: the documented default plant (data/plant.yaml of
    pa10_sim, every effect on) whose friction is exactly ``friction`` (default: the shipped
    table) and whose motor inertias are ``motor_inertia`` (default: Table 4.9).

    The plant's factors on friction (``friction_scale`` and the per-joint ``joint_friction_scale``,
    ``joint_static_scale`` of a calibrated plant) are set to 1: the table handed in IS the true friction, so a round trip can be checked against it; its other
    effects stay on unless named in ``without`` (names of pa10_sim.EFFECTS).
    """
    unknown = sorted(set(without) - set(EFFECTS))
    if unknown:
        raise IdentifyError(f"unknown plant effect(s) {unknown}; valid: {', '.join(EFFECTS)}")
    config = replace(PlantConfig.default(), friction_scale=1.0, joint_friction_scale=(1.0,) * 6,
                     joint_static_scale=(1.0,) * 6).without(*without)
    return ArmPlant(model_with(friction, motor_inertia), config, np.random.default_rng(seed))


class JointHold:
    """Holds the joints not under test "stopped" (4.3.3.4 step 1) in torque mode: PD on the
    angle error about the posture plus the modelled gravity, Table 5.1 gains (pa10_controllers
    data, motor scale x gear ratio: joint side N m/rad and N m s/rad)."""

    def __init__(self, model: PA10Model, posture_rad: npt.ArrayLike) -> None:
        gains = controller_data()["pid"]
        ratio = model.params.gear_ratio
        self.model = model
        self.posture_rad = np.asarray(posture_rad, dtype=float)
        self.kp = np.asarray(gains["kp_motor"], dtype=float) * ratio
        self.kd = np.asarray(gains["kd_motor"], dtype=float) * ratio

    def torque(self, position_rad: np.ndarray, velocity_rad_s: np.ndarray) -> np.ndarray:
        """(6,) joint torque [N m] that holds every joint at the posture."""
        torque: np.ndarray = (self.model.gravity(position_rad) + self.kp * (self.posture_rad - position_rad)
                              - self.kd * velocity_rad_s)
        return torque


def identification_run(name: str, config: Mapping[str, Any], stamp_s: np.ndarray, position: np.ndarray,
                       velocity: np.ndarray, applied_torque: np.ndarray, *, command_torque: np.ndarray | None = None,
                       command_velocity: np.ndarray | None = None) -> RunData:
    """An identification run as the one run type: the state x_k at t_k (arrays (N, 6) in
    JOINT_NAMES order: rad, rad/s, N m) and the command that answered it (stamped t_k, as on
    /pa10/command): command_torque (N, 6) N m of a torque-mode run, or command_velocity (N, 6)
    rad/s of a velocity-mode run (then command_torque is empty (N, 0)). No reference (empty)."""
    n = len(stamp_s)
    return RunData(
        name=name, config=dict(config), joint_names=tuple(JOINT_NAMES), state_stamp_s=stamp_s,
        position=position, velocity=velocity, applied_torque=applied_torque,
        reference_stamp_s=np.empty(0), reference_position=np.empty((0, 6)), reference_velocity=np.empty((0, 6)),
        command_stamp_s=stamp_s, command_torque=np.empty((n, 0)) if command_torque is None else command_torque,
        command_velocity=command_velocity)


def run_joint(run: RunData) -> str:
    """The joint an identification run tests (its configuration's ``joint``)."""
    return str(run.config["joint"])


class Recorder:
    """Steps an ArmPlant one 2 ms cycle at a time and keeps what a bag of the run would hold."""

    def __init__(self, plant: ArmPlant) -> None:
        self.plant = plant
        self._rows: list[tuple[float, np.ndarray, np.ndarray, np.ndarray, ArmCommand]] = []
        self.recording = False

    def start(self) -> None:
        self._rows = []
        self.recording = True

    def step(self, command: ArmCommand) -> ArmMeasurement:
        """Answer the current state with ``command`` and integrate one period; returns the new
        measurement."""
        if self.recording:
            m = self.plant.measure()
            self._rows.append((self.plant.time, m.position, m.velocity, m.effort, command))
        return self.plant.step(command, None, PERIOD_S)

    def stop(self, name: str = "", config: Mapping[str, Any] | None = None) -> RunData:
        """End the recording: the run (``identification_run``), the last state stored too
        (answered by a zero command)."""
        m = self.plant.measure()
        mode = self._rows[0][4].mode if self._rows else "velocity"
        last = ArmCommand(mode, np.zeros(6))
        rows = [*self._rows, (self.plant.time, m.position, m.velocity, m.effort, last)]
        self.recording = False
        self._rows = []
        values = np.array([row[4].value for row in rows])
        velocity_mode = mode == "velocity"
        return identification_run(
            name, config or {}, np.array([row[0] for row in rows]), np.array([row[1] for row in rows]),
            np.array([row[2] for row in rows]), np.array([row[3] for row in rows]),
            command_torque=None if velocity_mode else values, command_velocity=values if velocity_mode else None)
