"""Golden outputs of every registered law: a fixed seeded open-loop input sequence (states near and
far from the sine reference, saturating errors, joints beyond the push-back limits, fast joints for
the anti-windup, IMU gravity) and the outputs of each law over it.

`python tests/pa10_controllers/golden.py` writes data/golden_laws.npz with the code checked out;
it was written with the code before the laws were split into terms (commit 4666117), and
test_golden.py asserts that the code of today reproduces it.

Regenerated once since, on purpose, when the reference's gentle start became a time warp
(pa10_controllers/trajectories.py; issue 12: the blend fade-in drove the sine above Table 8.2's
velocities). The inputs and the laws sample the reference, so every reference-dependent array
moved; the laws did not: the new code with the old trajectory module reproduced the old fixture
to 1e-12 (all 329 arrays), and the old fixture's recorded references were the old trajectory's.
"""
from __future__ import annotations

import pathlib
from typing import Any

import numpy as np

import pa10_controllers as pc

CYCLES = 240
DT = 0.002
T0 = 0.5                      # t = 0.5 .. 0.978 s: inside the reference's 1 s gentle start (time warp)
FIXTURE = pathlib.Path(__file__).parent / "data" / "golden_laws.npz"
CONFIGS: dict[str, dict[str, Any]] = {
    "default": {},
    "filtered": {"velocity_filter": "mean_median", "velocity_filter_length": 5,
                 "adaptation_start_mps2": (5.66, -5.66, -5.66)},
}
# a run-time switching sequence (cycle -> law), blends overlapping at cycles 60-70
SWITCHES = {40: "W-B_FULL_adap", 60: "S-L_noCC_s_acc", 110: "PA10_vel", 140: "PID", 190: "grv_frc_sat_sl_adap"}


def inputs() -> list[tuple[float, np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
    """(t, q, qd, specific force, roll-pitch) per cycle, from one seeded generator."""
    rng = np.random.default_rng(20261216)
    traj = pc.make_trajectory("sine")
    out = []
    for k in range(CYCLES):
        t = T0 + DT * k
        q_d, qd_d, _ = traj.sample(t)
        q = q_d + 0.003 * rng.standard_normal(6)
        qd = qd_d + 0.02 * rng.standard_normal(6)
        if k % 17 == 5:
            q = q + 0.6 * rng.standard_normal(6)        # large error: saturation
        if k % 29 == 7:
            q[3] = 4.6                                  # E2 beyond its push-back limit
            q[0] = -3.2                                 # S1 below its limit
        if k % 23 == 11:
            qd = qd + 3.0                               # faster than rated: anti-windup
        sf = np.array([0.0, 0.0, 9.81]) + 0.3 * rng.standard_normal(3)
        rp = 0.05 * rng.standard_normal(2)
        out.append((t, q, qd, sf, rp))
    return out


def _record(results: list[pc.ControlResult]) -> dict[str, np.ndarray]:
    """The outputs of a run (the reference is the trajectory's: recorded once, by the switching run)."""
    arrays = {"torque": np.array([r.torque_nm for r in results]),
              "gravity": np.array([r.gravity_base_mps2 for r in results]),
              "saturated": np.array([r.saturated for r in results]),
              "updated": np.array([r.adaptation_updated for r in results])}
    if any(r.velocity_command_radps is not None for r in results):
        arrays["velocity"] = np.array([np.full(6, np.nan) if r.velocity_command_radps is None
                                       else r.velocity_command_radps for r in results])
    return arrays


def compute() -> dict[str, np.ndarray]:
    """Every law under every configuration, and the switching sequence: name -> array."""
    from pa10_dynamics import PA10Model
    model = PA10Model()
    traj = pc.make_trajectory("sine")
    sequence = inputs()
    arrays: dict[str, np.ndarray] = {}
    for config, params in CONFIGS.items():
        for name in pc.controller_names():
            law = pc.make_controller(name, model, traj, **params)
            results = [law.compute(t, q, qd, specific_force=sf, roll_pitch=rp) for t, q, qd, sf, rp in sequence]
            for field, array in _record(results).items():
                arrays[f"{config}/{name}/{field}"] = array
    switch = pc.LawSwitch(pc.make_controller("grv_frc_PD", model, traj), blend_time_s=0.05)
    results = []
    for k, (t, q, qd, sf, rp) in enumerate(sequence):
        if k in SWITCHES:
            switch.switch(pc.make_controller(SWITCHES[k], model, traj))
        results.append(switch.compute(t, q, qd, sf, rp))
    for field, array in _record(results).items():
        arrays[f"switching/{field}"] = array
    arrays["switching/q_desired"] = np.array([r.q_desired_rad for r in results])
    arrays["switching/qdd_desired"] = np.array([r.qdd_desired_radps2 for r in results])
    return arrays


if __name__ == "__main__":
    FIXTURE.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(FIXTURE, **compute())
    print(f"wrote {FIXTURE}")
