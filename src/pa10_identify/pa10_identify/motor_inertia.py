"""Reflected motor inertias from torque steps (thesis section 4.3.3.4, eq. 4.5, Tables 4.8, 4.9).

Experiment (step 1), ``run_steps``: joint i alone gets the step torque of Table 4.8 (rated motor
torque / denominator, times the gear ratio), plus the modelled gravity for the joints affected by
it (eq. 4.6); every other joint is held still (``JointHold``). Both signs.

Fit (steps 2-3), ``fit_classes``: for each joint class (S1, S2), (E1), (E2), (W1, W2) the one
k^2 I_m that minimises the mean squared error of angle and velocity between the runs and the
simulation of eq. 4.5,

    (I~_i + k^2 I_m,i) q''_i + g_i(q) + F_i(q'_i) = tau_i,

driven by the measured applied torque tau_i, with the stiction of Appendix C.2 (a joint at rest
stays at rest while |tau_i - g_i| is inside the static friction band). I~_i is the inertia of the
locked rigid body about joint i (the link part of the model's mass matrix, constant while only
joint i moves), F_i the model's friction table (eq. 3.19), g_i its gravity.

Units: kg m^2 joint side, N m, rad, rad/s, s.
"""
from __future__ import annotations

import os
from bisect import bisect_right
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml
from scipy.optimize import minimize_scalar

from pa10_dynamics import JOINT_NAMES, PA10Model
from pa10_metrics.run import RunData
from pa10_sim import ArmCommand, ArmPlant

from .common import PERIOD_S, IdentifyError, JointHold, Recorder, joint_index, run_joint, settings

EXPERIMENT = "identify_motor_inertia"


def step_torque(run: RunData) -> float:
    """The signed step level tau_1 [N m, joint side] of a torque-step run (its configuration's
    ``step_torque_nm``; ``joint`` names the stepped joint)."""
    return float(run.config["step_torque_nm"])


@dataclass(frozen=True)
class ClassFit:
    """The fitted k^2 I_m [kg m^2] of one joint class and the fit's cost (dimensionless: the
    angle and velocity MSEs, each over the run's mean square, summed over the runs), also at
    k^2 I_m = 0 (the thesis' "simulation 1")."""

    joints: tuple[str, ...]
    motor_inertia_kg_m2: float
    cost: float
    cost_without_motor: float
    evaluations: int


def step_torques(model: PA10Model) -> np.ndarray:
    """(6,) tau_1 of Table 4.8 at the joint [N m]: rated motor torque / denominator x k."""
    denominators = np.asarray(settings()["motor_inertia"]["step_denominators"], dtype=float)
    torques: np.ndarray = model.params.rated_torque_motor / denominators * model.params.gear_ratio
    return torques


def run_steps(plant: ArmPlant, model: PA10Model, joints: Sequence[str],
              signs: Sequence[float] = (1.0, -1.0)) -> list[RunData]:
    """Step 1 of 4.3.3.4 on ``plant`` for each joint and sign; ``model`` gives the gravity
    compensation (eq. 4.6) and holds the other joints. Each run starts at rest at the posture."""
    s = settings()["motor_inertia"]
    posture = np.asarray(s["posture_rad"], dtype=float)
    compensated = set(s["gravity_compensated"])
    hold = JointHold(model, posture)
    levels = step_torques(model)
    steps = int(round(s["duration_s"] / PERIOD_S))
    runs = []
    for joint in joints:
        j = joint_index(joint)
        for sign in signs:
            plant.reset(posture)
            recorder = Recorder(plant)
            recorder.start()
            name = f"step_{joint}_{'p' if sign > 0 else 'n'}"
            for k in range(steps):
                t = k * PERIOD_S
                m = plant.measure()
                u = hold.torque(m.position, m.velocity)
                u[j] = model.gravity(m.position)[j] if joint in compensated else 0.0
                if s["step_on_s"] <= t < s["step_off_s"]:
                    u[j] += sign * levels[j]
                recorder.step(ArmCommand.torque(u))
            runs.append(recorder.stop(name, {"experiment": EXPERIMENT, "name": name, "joint": joint,
                                             "step_torque_nm": float(sign * levels[j])}))
    return runs


class _JointFriction:
    """F_i(v) of one joint from the model's table (eq. 3.19, the table's own points with (0, 0)
    and linear extrapolation): a scalar function for the 1-DOF simulation."""

    def __init__(self, model: PA10Model, j: int):
        table = model.friction_table
        curve = table.joints[j]
        v = np.concatenate([curve.velocity[curve.velocity < 0], [0.0], curve.velocity[curve.velocity > 0]])
        f = np.concatenate([curve.torque[curve.velocity < 0], [0.0], curve.torque[curve.velocity > 0]])
        self.v, self.f = v.tolist(), f.tolist()
        self.slope = (np.diff(f) / np.diff(v)).tolist()
        self.static_positive = float(table.static_positive[j])
        self.static_negative = float(table.static_negative[j])
        self.stick_velocity = float(table.stick_velocity)
        self.on = model.terms.friction

    def __call__(self, x: float) -> float:
        if not self.on:
            return 0.0
        k = min(max(bisect_right(self.v, x) - 1, 0), len(self.slope) - 1)
        return float(self.f[k] + self.slope[k] * (x - self.v[k]))


def simulate_eq_4_5(run: RunData, model: PA10Model, motor_inertia_kg_m2: float) -> tuple[np.ndarray, np.ndarray]:
    """Angle (N,) rad and velocity (N,) rad/s of joint ``run_joint(run)`` by eq. 4.5 under the run's
    measured applied torque (held over each 2 ms sample), from the run's first angle at rest."""
    j = joint_index(run_joint(run))
    substeps = int(settings()["motor_inertia"]["substeps"])
    q0 = run.position[0].copy()
    link = model.with_terms(motor_inertia=False).mass_matrix(q0)[j, j]
    inertia = link + motor_inertia_kg_m2
    if not inertia > 0.0:
        raise IdentifyError(f"joint {run_joint(run)}: total inertia {inertia} kg m^2 must be > 0")
    # g_i along the joint's own motion (the others are held): tabulated, interpolated per sample
    span = np.linspace(run.position[:, j].min() - 0.5, run.position[:, j].max() + 0.5, 201)
    posture = np.tile(q0, (span.size, 1))
    posture[:, j] = span
    gravity = np.array([model.gravity(q)[j] for q in posture])
    friction = _JointFriction(model, j)
    torque = run.applied_torque[:, j].tolist()
    h = (float(np.median(np.diff(run.state_stamp_s))) if run.state_stamp_s.size > 1 else PERIOD_S) / substeps
    n = len(torque)
    q_out, v_out = np.empty(n), np.empty(n)
    q, v = float(q0[j]), 0.0
    for k in range(n):
        q_out[k], v_out[k] = q, v
        drive = torque[k] - float(np.interp(q, span, gravity))
        for _ in range(substeps):
            if (friction.on and abs(v) < friction.stick_velocity
                    and friction.static_negative < drive < friction.static_positive):
                v = 0.0  # App. C.2: held by stiction
                continue
            new_v = v + h * (drive - friction(v)) / inertia
            if friction.on and v * new_v < 0.0:
                new_v = 0.0  # App. C.1: a sign change in one sub-step stops the joint there
            v = new_v
            q += h * v
    return q_out, v_out


def _cost(runs: Sequence[RunData], model: PA10Model, motor_inertia: float) -> float:
    total = 0.0
    for run in runs:
        j = joint_index(run_joint(run))
        q, v = simulate_eq_4_5(run, model, motor_inertia)
        angle = run.position[:, j] - run.position[0, j]
        total += (np.mean((run.position[:, j] - q) ** 2) / max(np.mean(angle ** 2), 1e-12)
                  + np.mean((run.velocity[:, j] - v) ** 2) / max(np.mean(run.velocity[:, j] ** 2), 1e-12))
    return float(total)


def fit_classes(runs: Sequence[RunData], model: PA10Model) -> list[ClassFit]:
    """Steps 2-3: one k^2 I_m per joint class that has runs, by bounded scalar minimisation of
    the angle + velocity MSE (search interval: data/identify.yaml search_scale x Table 4.9)."""
    s = settings()["motor_inertia"]
    reference = model.params.motor_inertia  # Table 4.9 (pa10_dynamics data), the search's scale
    fits = []
    for joints in s["classes"]:
        members = [r for r in runs if run_joint(r) in joints]
        if not members:
            continue
        scale = float(max(reference[joint_index(joints[0])], 1e-6))
        lo, hi = (float(x) * scale for x in s["search_scale"])
        result = minimize_scalar(lambda x, members=members: _cost(members, model, x), bounds=(lo, hi), method="bounded",
                                 options={"xatol": s["relative_tolerance"] * scale})
        if not result.success:
            raise IdentifyError(f"class {joints}: the fit did not converge: {result.message}")
        value = float(result.x)
        if value <= lo * 1.01 or value >= hi * 0.99:
            raise IdentifyError(f"class {joints}: the fitted motor inertia {value:.4g} kg m^2 lies on "
                                f"the search bound [{lo:.4g}, {hi:.4g}]: the runs do not determine it")
        fits.append(ClassFit(tuple(r for r in joints if any(run_joint(m) == r for m in members)), value,
                             float(result.fun), _cost(members, model, 0.0), int(result.nfev)))
    return fits


def motor_inertias(fits: Sequence[ClassFit], prior: np.ndarray) -> np.ndarray:
    """(6,) k^2 I_m [kg m^2]: each fitted class's value on all its joints (4.3.3.4: one motor
    per class), ``prior`` for the joints of classes not fitted."""
    classes = settings()["motor_inertia"]["classes"]
    values = np.asarray(prior, dtype=float).copy()
    for fit in fits:
        for joints in classes:
            if fit.joints[0] in joints:
                for name in joints:
                    values[joint_index(name)] = fit.motor_inertia_kg_m2
    return values


def save_motor_inertias(path: str | os.PathLike[str], values: np.ndarray, fits: Sequence[ClassFit]) -> None:
    """YAML ``S1: 2.5`` ... (k^2 I_m, kg m^2, joint side) with a header naming what was fitted."""
    fitted = ", ".join("(" + ", ".join(f.joints) + f") {f.motor_inertia_kg_m2:.4g}" for f in fits) or "none"
    header = ("# Reflected motor inertias k^2 I_m [kg m^2], joint side (thesis 4.3.3.4, eq. 4.5, Table 4.9),\n"
              f"# identified by `pa10 identify motor-inertia`: {fitted}; other joints: prior values.\n")
    document = {name: round(float(v), 6) for name, v in zip(JOINT_NAMES, values)}
    Path(path).write_text(header + yaml.safe_dump(document, sort_keys=False))


def summary_lines(fits: Sequence[ClassFit]) -> list[str]:
    return [f"class ({', '.join(f.joints)}): k^2 I_m = {f.motor_inertia_kg_m2:.4f} kg m^2, cost {f.cost:.4g} "
            f"(with I_m = 0: {f.cost_without_motor:.4g}), {f.evaluations} simulations" for f in fits]


__all__ = ["EXPERIMENT", "ClassFit", "fit_classes", "motor_inertias", "run_steps", "save_motor_inertias",
           "simulate_eq_4_5", "step_torque", "step_torques", "summary_lines"]
