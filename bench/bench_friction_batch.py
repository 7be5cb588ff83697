"""Benchmark of `pa10 identify friction --simulate` (thesis 4.3.2) for all six joints on the
thesis' full grid (716 runs) with its 600 s warm-up: the sequential protocol
(``friction.run_protocol``: one run after the other on one arm) next to the batch
(``friction_batch.run_protocol_batch``), side by side in one run.

- sequential: too long to run here (about 25 000 simulated s); measured on a subset (joint --joint,
  --subset of its velocities, a --warmup-s warm-up) as wall s per simulated s, then extrapolated
  to the full protocol's simulated seconds (its warm-ups, recorded runs and the positioning moves
  between runs at the positioning speed, from the plan ``friction.plan_protocol``);
- batch: the warm-up batch (6 arms) measured over --warmup-s and extrapolated linearly to 600 s
  (its cost per cycle does not change along the sinusoid), and the batch of every
  constant-velocity run measured whole (``constant_velocity_runs`` of the full grid, each run
  from the posture); with --full the whole protocol once, as the CLI runs it.

The machine is shared (2 cores): one wall-clock sample per row. Writes
bench/results/friction_batch.md. Run: .venv/bin/python bench/bench_friction_batch.py [--full]
"""
from __future__ import annotations

import argparse
import time

import numpy as np
from common import write_table

from pa10_dynamics import JOINT_NAMES
from pa10_identify import run_protocol, settings, simulated_plant
from pa10_identify.friction import plan_protocol
from pa10_identify.friction_batch import _arm, constant_velocity_runs, run_protocol_batch, warm_up
from pa10_lab.batch import DEFAULT_ENGINE
from pa10_sim import ArmPlant

PERIOD_S = 0.002


def protocol_seconds(warmup_s: float) -> tuple[float, float, float, int]:
    """Simulated seconds of the full sequential protocol: (warm-ups, recorded runs, positioning
    moves at the positioning speed, number of runs); each run ends |v| brake_time past its travel."""
    s = settings()["friction"]
    warm, plans = plan_protocol(JOINT_NAMES, warmup_s=warmup_s)
    recorded = moves = 0.0
    runs = 0
    for plan in plans:
        here = 0.0
        for run in plan.runs:
            moves += abs(run.start_rad - here) / s["positioning_speed_rad_s"]
            recorded += run.travel_rad / abs(run.velocity_rad_s) + s["rest_before_s"] + s["rest_after_s"]
            here = run.start_rad + np.sign(run.velocity_rad_s) * run.travel_rad
            runs += 1
    return warm * len(plans), recorded, moves, runs


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--joint", default="S2", help="joint of the sequential subset (default S2)")
    parser.add_argument("--subset", type=int, default=6, help="velocities of the sequential subset")
    parser.add_argument("--warmup-s", type=float, default=20.0, help="warm-up measured (s, default 20: one period of its sinusoid)")
    parser.add_argument("--batch-joints", default=",".join(JOINT_NAMES),
                        help="joints of the measured batch of runs (default all six; fewer for a quick look)")
    parser.add_argument("--full", action="store_true", help="also run the whole batch protocol once")
    args = parser.parse_args()
    warm_s, recorded_s, moves_s, count = protocol_seconds(600.0)
    total_s = warm_s + recorded_s + moves_s
    rows = []
    # sequential, on a subset: wall per simulated second
    grid = plan_protocol([args.joint])[1][0].runs
    magnitudes = sorted({abs(r.velocity_rad_s) for r in grid})
    subset = magnitudes[-args.subset // 2:] + magnitudes[:args.subset - args.subset // 2]
    plant = simulated_plant(seed=0)
    start = time.perf_counter()
    run_protocol(plant, [args.joint], {args.joint: subset}, warmup_s=args.warmup_s)
    wall = time.perf_counter() - start
    per_s = wall / plant.time
    rows.append([f"sequential (run_protocol), subset: {args.joint} at {len(subset)} velocities x 2 signs, "
                 f"{args.warmup_s:g} s warm-up", f"{wall:.1f}", f"{plant.time:.0f}", f"{per_s * 1e3:.0f}",
                 f"{per_s * total_s / 60:.1f} (extrapolated)"])
    # batch: warm-up batch over warmup_s, extrapolated to 600 s
    template = simulated_plant(seed=0)
    _, plans = plan_protocol(JOINT_NAMES, warmup_s=args.warmup_s)
    engine_plant = DEFAULT_ENGINE.plant
    arms = [_arm(template.model, template.config, 0, j) for j in range(6)]
    start = time.perf_counter()
    warm_up(engine_plant, arms, np.array([p.posture for p in plans]), list(range(6)),
            np.array([p.centre_rad for p in plans]), np.array([p.amplitude_rad for p in plans]), args.warmup_s)
    warm_wall = time.perf_counter() - start
    warm_full = warm_wall * 600.0 / args.warmup_s
    rows.append([f"batch ({DEFAULT_ENGINE.name} engine): warm-up of the 6 joints together, {args.warmup_s:g} s",
                 f"{warm_wall:.1f}", f"{6 * args.warmup_s:.0f}", f"{warm_wall / (6 * args.warmup_s) * 1e3:.0f}",
                 f"{warm_full / 60:.1f} for 600 s (extrapolated)"])
    # batch: every constant-velocity run of the full grid, measured whole
    chosen = [p for p in plans if p.joint in args.batch_joints.split(",")]
    planned = [run for plan in chosen for run in plan.runs]
    run_arms: list[ArmPlant] = []
    for plan in chosen:
        for number, _run in enumerate(plan.runs, start=1):
            arm = _arm(template.model, template.config, 0, JOINT_NAMES.index(plan.joint), number)
            arm.reset(plan.posture)
            run_arms.append(arm)
    start = time.perf_counter()
    runs = constant_velocity_runs(engine_plant, run_arms, planned, np.zeros(len(planned), dtype=int))
    runs_wall = time.perf_counter() - start
    simulated = sum(r.state_stamp_s[-1] - r.state_stamp_s[0] for r in runs)
    rows.append([f"batch ({DEFAULT_ENGINE.name} engine): all {len(planned)} constant-velocity runs of "
                 f"{', '.join(p.joint for p in chosen)} together",
                 f"{runs_wall:.1f}", f"{simulated:.0f} recorded", f"{runs_wall / simulated * 1e3:.1f}",
                 f"{runs_wall / 60:.1f} (measured)"])
    rows.append(["batch: the whole protocol (warm-up extrapolated + runs measured)", "", "", "",
                 f"{(warm_full + runs_wall) / 60:.1f}"])
    if args.full:
        start = time.perf_counter()
        run_protocol_batch(simulated_plant(seed=0), JOINT_NAMES)
        wall = time.perf_counter() - start
        rows.append([f"batch ({DEFAULT_ENGINE.name} engine): the whole protocol, measured once", f"{wall:.1f}",
                     f"{total_s:.0f}", f"{wall / total_s * 1e3:.1f}", f"{wall / 60:.1f} (measured)"])
    write_table("friction_batch", "pa10 identify friction --simulate, all six joints, the thesis' full grid",
                ["what", "wall s", "simulated s", "wall ms per simulated s", "full protocol, min"], rows,
                f"Full protocol: {count} runs; {warm_s:.0f} s of warm-up, {recorded_s:.0f} s recorded, about "
                f"{moves_s:.0f} s of positioning between runs (sequential; from the plan at the positioning speed) "
                f"= {total_s:.0f} simulated s. The batch runs each constant-velocity run from the posture its "
                "joint's warm-up left (no run waits for another).")


if __name__ == "__main__":
    main()
