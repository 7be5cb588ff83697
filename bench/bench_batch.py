"""Benchmark of the batched lab (pa10_lab.batch, issue 11), side by side in one run:

(a) the same configurations (the 39 thesis controllers x --platforms x 2 arm trajectories, --duration
    s each) through today's per-run loop (``run_campaign(per_run=True)``: run_in_process + analysis
    per run) and through batches (``run_campaign``, one batch per platform motion) on each engine,
    one process each (no pool: the per-cycle figures are CPU of one core); the simulation alone
    as well (``run_in_process`` per run next to ``run_batch``); a batch of N = 1 next to one run.
(b) one bare ``pinocchio.rnea`` call of the arm (the physical floor of issue 11), measured in the
    same run, and each path's ratio wall / (runs x cycles x rnea).
(c) the full thesis matrix (546 runs x 20 s, --jobs 2) extrapolated from (a): CPU per run-cycle x
    546 x 10 001 cycles / 2 processes; measured once with --full.

The machine is shared (2 cores, other agents): one wall-clock sample per row.
Writes bench/results/batch.md. Run: .venv/bin/python bench/bench_batch.py [--duration S] [--full]
"""
from __future__ import annotations

import argparse
import os
import resource
import time

import numpy as np
import pinocchio as pin
from common import per_call_us, write_table

from pa10_dynamics import PA10Model
from pa10_lab import batch
from pa10_lab.campaign import (
    DEFAULT_BATCH_SIZE,
    THESIS_ARMS,
    make_batches,
    make_matrix,
    run_campaign,
    thesis_controllers,
    thesis_matrix,
)
from pa10_lab.lab import ExperimentConfig, arm_plant, loop_settings, platform_side, run_in_process

THESIS_RUNS, THESIS_CYCLES = 546, 10_001
PLATFORMS = ("sin_r0p2", "sea_all_2")


def cpu_s() -> float:
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def timed(function) -> tuple[float, float, object]:
    """(wall s, CPU s, result) of one call."""
    cpu0, start = cpu_s(), time.perf_counter()
    result = function()
    return time.perf_counter() - start, cpu_s() - cpu0, result


def rnea_us(model: PA10Model) -> float:
    """One bare pinocchio.rnea of the arm (fixed base, 6 joints) from Python, us."""
    data = model.pin_model.createData()
    rng = np.random.default_rng(0)
    q, v, a = rng.uniform(-1, 1, 6), rng.uniform(-1, 1, 6), rng.uniform(-1, 1, 6)
    return per_call_us(lambda: pin.rnea(model.pin_model, data, q, v, a))


def setup_ms(configs: list[ExperimentConfig], model: PA10Model, *, shared: bool) -> float:
    """Wall ms per run of what a batch builds per run at start-up (the controller's LoopSettings
    and the plant), with the true models and default configs shared (today) or built afresh for
    every run (before: the caches cleared before each run)."""
    from pa10_controllers import config as controller_config
    from pa10_sim import plant as sim_plant

    start = time.perf_counter()
    for c in configs:
        if not shared:
            sim_plant._true_model.cache_clear()
            sim_plant._link_model.cache_clear()
            controller_config._defaults.cache_clear()
        loop_settings(c, model)
        arm_plant(c, model)
    return (time.perf_counter() - start) / len(configs) * 1e3


def engines() -> list[batch.BatchEngine]:
    return [batch.REFERENCE] if batch.DEFAULT_ENGINE is batch.REFERENCE else [batch.REFERENCE, batch.DEFAULT_ENGINE]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=2.0, help="simulated s per run in (a) (default 2)")
    parser.add_argument("--platforms", type=int, default=1, choices=(1, 2), help="platform motions in (a)")
    parser.add_argument("--full", action="store_true", help="also run the whole thesis matrix once (c)")
    args = parser.parse_args()
    model = PA10Model()
    floor_us = rnea_us(model)
    configs = make_matrix(thesis_controllers(), PLATFORMS[:args.platforms], THESIS_ARMS, args.duration, 0)
    cycles = configs[0].steps + 1
    run_cycles = len(configs) * cycles
    tapes = {c.platform: platform_side(c, model.params.offset_x) for c in configs}
    rows: list[list[str]] = []
    per_cycle: dict[str, float] = {}

    def record(label: str, wall: float, cpu: float, count: int = run_cycles) -> None:
        us = cpu / count * 1e6
        per_cycle[label] = us
        baseline = per_cycle.get("per-run loop, campaign", us)
        rows.append([label, f"{wall:.1f}", f"{us:.1f}", f"{baseline / us:.2f}x",
                     f"{us / (2 * floor_us):.1f}",
                     f"{us * THESIS_RUNS * THESIS_CYCLES / 2 * 1e-6 / 60:.2f}"])

    # (a) campaign paths, one process, analysis included
    run_campaign(configs[:2], jobs=1, progress=False, per_run=True)   # first-use imports and caches
    wall, cpu, _ = timed(lambda: run_campaign(configs, jobs=1, progress=False, per_run=True))
    record("per-run loop, campaign", wall, cpu)
    for engine in engines():
        wall, cpu, outcomes = timed(lambda: run_campaign(configs, jobs=1, progress=False, batch_size=78,
                                                         engine=engine.name))
        failed = [o for o in outcomes if o.error]   # type: ignore[attr-defined]
        record(f"batched ({engine.name} engine), campaign" + (f" ({len(failed)} FAILED)" if failed else ""), wall, cpu)
    # the simulation alone
    wall, cpu, _ = timed(lambda: [run_in_process(c, model, tapes[c.platform]) for c in configs])
    record("per-run loop, simulation only (run_in_process)", wall, cpu)
    for engine in engines():
        wall, cpu, _ = timed(lambda: batch.run_batch(configs, model, [tapes[c.platform] for c in configs],
                                                     engine=engine))
        record(f"batched ({engine.name} engine), simulation only (run_batch)", wall, cpu)
    one = ExperimentConfig(controller="W-B_FULL_adap", platform=PLATFORMS[0], duration_s=args.duration)
    wall, cpu, _ = timed(lambda: run_in_process(one, model, tapes[one.platform]))
    record("one run alone (W-B_FULL_adap), run_in_process", wall, cpu, cycles)
    for engine in engines():
        wall, cpu, _ = timed(lambda: batch.run_batch([one], model, [tapes[one.platform]], engine=engine))
        record(f"a batch of N = 1 ({engine.name} engine)", wall, cpu, cycles)
    fresh_ms, shared_ms = (setup_ms(configs, model, shared=False), setup_ms(configs, model, shared=True))
    notes = [f"Start-up per run (LoopSettings + plant, the default calibrated plant): {fresh_ms:.1f} ms with every "
             f"model built afresh (before), {shared_ms:.1f} ms with the true models and default configs shared "
             f"(today); x 546 runs = {fresh_ms * 546e-3:.1f} s against {shared_ms * 546e-3:.1f} s of CPU.",
             f"(a) {len(configs)} runs = {len(thesis_controllers())} controllers x {args.platforms} platform(s) "
             f"({', '.join(PLATFORMS[:args.platforms])}) x {len(THESIS_ARMS)} arms, {args.duration:g} s "
             f"({cycles} cycles) each, seed 0, one process; CPU per run-cycle = CPU s / (runs x cycles).",
             f"(b) one bare pinocchio.rnea of the arm: {floor_us:.2f} us (best of 7, this run). "
             "floor ratio = the thesis matrix' wall on 2 processes / (546 x 10 001 x rnea), from the CPU per "
             "run-cycle (CPU / (2 rnea)) or, measured, from its wall; issue 11's target: <= 4.",
             f"(c) thesis matrix ({THESIS_RUNS} runs x {THESIS_CYCLES} cycles, 2 processes) extrapolated = "
             "CPU per run-cycle x runs x cycles / 2; target < 1 min."]
    if args.full:
        matrix = thesis_matrix(20.0, 0)
        count = len(matrix) * THESIS_CYCLES
        # the former default batch size (80) first, then today's (the children's peak RSS is a
        # running maximum: the second figure is the larger batches' own)
        for size in (80, DEFAULT_BATCH_SIZE):
            wall, cpu, outcomes = timed(lambda: run_campaign(matrix, jobs=2, progress=False, batch_size=size))
            failed = [o for o in outcomes if o.error]   # type: ignore[attr-defined]
            peak_mib = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
            largest = max(map(len, make_batches(matrix, batch_size=size, jobs=2)))
            notes.append(f"Thesis matrix measured, --batch-size {size}: batches of up to {largest} runs, peak "
                         f"resident memory of a worker process {peak_mib:.0f} MiB (estimate "
                         f"{batch.batch_bytes(matrix[:largest]) / 2**20:.0f} MiB of recording per batch).")
            rows.append([f"thesis matrix measured ({batch.DEFAULT_ENGINE.name} engine, --jobs 2, --batch-size "
                         f"{size}, {len(failed)} failed)",
                         f"{wall:.1f}", f"{cpu / count * 1e6:.1f}",
                         f"{per_cycle['per-run loop, campaign'] / (cpu / count * 1e6):.2f}x",
                         f"{wall / (count * floor_us * 1e-6):.1f}",
                         f"{wall / 60:.2f} (measured)"])
    write_table("batch", "pa10_lab.batch: batched runs next to the per-run loop (issue 11)",
                ["path", "wall s", "CPU us per run-cycle", "speed-up vs per-run campaign (CPU)", "floor ratio",
                 "thesis matrix, min (extrapolated)"], rows, "\n".join(notes))


if __name__ == "__main__":
    main()
