"""Benchmark of the in-process lab (pa10_lab.lab): one cycle by stage, with and without the
platform tape, and a campaign throughput sample extrapolated to the thesis matrix.

1. One lockstep cycle of grv_frc_PD_s_acc on sin_r0p2 (default plant), the median over the cycles
   of each stage of the lab's one cycle (``PlatformSide.step``, ``ArmSide.cycle``: the nodes'
   ControlLoop and SimLoop), timed by subclasses of its stage methods: interleaved (every object
   stepped every cycle, what each run paid before the tape) next to the run on a platform tape (``lab.platform_side``, computed once, shared by every
   configuration of the same platform motion). The tape's own cost per cycle next to it.
2. A campaign sample: 7 platforms x 4 controllers x 2 arms (56 runs) of --duration s (default 20),
   on 2 processes without the tape (baseline: every run computes its platform side), then with the
   workers' tape cache on 1 and on 2 processes; wall time, CPU per cycle, and the thesis matrix
   (546 runs x 20 s) extrapolated from each.

The machine is shared: stage times are medians over cycles, throughput is one wall-clock sample.
Writes bench/results/lab.md. Run: .venv/bin/python bench/bench_lab.py [--duration S] [--skip-campaign]
"""
from __future__ import annotations

import argparse
import os
import platform
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from pa10_dynamics import BaseMotion, PA10Model
from pa10_lab import campaign
from pa10_lab.lab import ArmSide, ExperimentConfig, PlatformSide, platform_side, run_in_process
from pa10_metrics.run import analyze_run

RESULTS = Path(__file__).parent / "results" / "lab.md"
STAGE_CONFIG = ExperimentConfig(controller="grv_frc_PD_s_acc", platform="sin_r0p2", duration_s=2.0)
SAMPLE_CONTROLLERS = ("PD", "grv_frc_PD_s_acc", "W-B_FULL_adap", "S-L_FULL_s_rp")
THESIS_RUNS, THESIS_DURATION_S = 546, 20.0
STAGE_NAMES = ("platform commander + emulator", "base sensors observe + read", "BaseMotion.from_platform",
               "recording of the cycle", "controller (ControlLoop.step)",
               "sim (SimLoop: plant.step + state t_k+1)", "all of one cycle")


class _Timed:
    """Seconds per stage of the cycles stepped so far: the lab's own cycle (PlatformSide.step,
    ArmSide.cycle), each stage method timed by a subclass that calls it."""

    def __init__(self) -> None:
        self.row = [0.0] * len(STAGE_NAMES)

    def timed(self, column: int, function, *args):
        start = time.perf_counter()
        result = function(*args)
        self.row[column] = time.perf_counter() - start
        return result


class TimedPlatform(PlatformSide):
    def __init__(self, config: ExperimentConfig, offset_x: float, clock: _Timed) -> None:
        super().__init__(config, offset_x)
        self.clock = clock

    def motion(self, t_ns):
        return self.clock.timed(0, super().motion, t_ns)

    def reading(self, t_ns, motion):
        return self.clock.timed(1, super().reading, t_ns, motion)

    def base(self, motion) -> BaseMotion:
        return self.clock.timed(2, super().base, motion)


class TimedArm(ArmSide):
    def __init__(self, config: ExperimentConfig, model: PA10Model, clock: _Timed) -> None:
        super().__init__(config, model)
        self.clock = clock

    def record(self, k, state, command):
        return self.clock.timed(3, super().record, k, state, command)

    def answer(self, k, state, specific_force, roll_pitch):
        return self.clock.timed(4, super().answer, k, state, specific_force, roll_pitch)

    def advance(self, k, base, command):
        return self.clock.timed(5, super().advance, k, base, command)


def interleaved_stages(config: ExperimentConfig) -> np.ndarray:
    """(cycles, 7) seconds per stage of the interleaved cycle (lab.run_interleaved's):
    commander + emulator, sensors observe + read, BaseMotion.from_platform, recording,
    controller, sim, all."""
    clock, model = _Timed(), PA10Model()
    platform, arm = TimedPlatform(config, model.params.offset_x, clock), TimedArm(config, model, clock)
    samples = []
    for _ in range(config.steps):
        start = time.perf_counter()
        arm.cycle(*platform.step())
        clock.row[6] = time.perf_counter() - start
        samples.append(list(clock.row))
    return np.array(samples)


def tape_stages(config: ExperimentConfig, tape) -> np.ndarray:
    """(cycles, 4) seconds per stage of the cycle on a tape (lab.run_in_process' loop):
    recording, controller, sim (on the tape's frozen base), all."""
    clock = _Timed()
    arm = TimedArm(config, PA10Model(), clock)
    samples = []
    for base, force, roll_pitch, _ in zip(tape.base, tape.specific_force_platform, tape.roll_pitch_rad,
                                          range(config.steps)):
        start = time.perf_counter()
        arm.cycle(base, force, roll_pitch)
        samples.append((*clock.row[3:6], time.perf_counter() - start))
    return np.array(samples)


def stage_rows() -> list:
    config = STAGE_CONFIG
    offset_x = PA10Model().params.offset_x
    platform_side(ExperimentConfig(platform=config.platform, duration_s=0.1), offset_x)  # first-use imports
    start = time.perf_counter()
    tape = platform_side(config, offset_x)
    tape_us = (time.perf_counter() - start) / (config.steps + 1) * 1e6
    interleaved = np.median(interleaved_stages(config), axis=0) * 1e6
    tape_stages(config, tape)                     # first run on the tape: fills its midpoint memo
    on_tape = np.median(tape_stages(config, tape), axis=0) * 1e6
    rows = []
    for i, name in enumerate(STAGE_NAMES):
        if i < 3:
            rows.append((name, f"{interleaved[i]:.1f}", "(in the tape)"))
        else:
            rows.append((name, f"{interleaved[i]:.1f}", f"{on_tape[i - 3]:.1f}"))
    rows.append(("platform_side per cycle (once per platform motion)", "", f"{tape_us:.1f}"))
    return rows


def _run_without_tape(config: ExperimentConfig):
    """A campaign run that computes its own platform side (the baseline)."""
    return tuple(analyze_run(run_in_process(config, campaign._worker_model())))


def _warm_up_worker(_index: int) -> int:
    campaign._worker_model()
    return os.getpid()


def campaign_rows(duration_s: float) -> tuple[list, int]:
    configs = campaign.make_matrix(SAMPLE_CONTROLLERS, campaign.THESIS_PLATFORMS, campaign.THESIS_ARMS,
                                   duration_s, 0)
    cycles = len(configs) * (configs[0].steps + 1)
    rows = []

    def record(label, jobs, wall, cpu):
        per_cycle = cpu / cycles * 1e6
        thesis_wall = wall * (THESIS_RUNS / len(configs)) * (THESIS_DURATION_S / duration_s)
        rows.append((label, jobs, f"{wall:.1f}", f"{per_cycle:.0f}", f"{thesis_wall / 60:.1f}"))

    def cpu_now():
        t = os.times()
        return t.user + t.system + t.children_user + t.children_system

    # baseline: every run its own platform side, 2 processes
    with ProcessPoolExecutor(max_workers=2) as pool:
        list(pool.map(_warm_up_worker, range(2)))
        cpu0, start = cpu_now(), time.perf_counter()
        list(pool.map(_run_without_tape, configs))
        wall = time.perf_counter() - start
    record("without the tape (each run its own platform side)", 2, wall, cpu_now() - cpu0)
    for jobs in (1, 2):
        campaign._TAPES.clear()
        cpu0, start = cpu_now(), time.perf_counter()
        outcomes = campaign.run_campaign(configs, jobs=jobs, progress=False)
        wall = time.perf_counter() - start
        assert not [o.error for o in outcomes if o.error], [o.error for o in outcomes if o.error]
        record("with the workers' tape cache (campaign.run_campaign)", jobs, wall, cpu_now() - cpu0)
    return rows, len(configs)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=THESIS_DURATION_S, help="simulated s per sample run")
    parser.add_argument("--skip-campaign", action="store_true")
    args = parser.parse_args()
    lines = ["# pa10_lab: one cycle by stage, with and without the platform tape", "",
             f"Machine: {platform.processor() or platform.machine()}, Python {platform.python_version()}, "
             f"{os.cpu_count()} cores (shared), {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}.", "",
             f"One cycle of {STAGE_CONFIG.controller} on {STAGE_CONFIG.platform}, default plant, "
             f"{STAGE_CONFIG.steps} cycles, median per stage (us). The control period is 2000 us.", "",
             "| stage | interleaved (us) | on the tape (us) |", "|---|---:|---:|"]
    lines += [f"| {name} | {a} | {b} |" for name, a, b in stage_rows()]
    if not args.skip_campaign:
        rows, runs = campaign_rows(args.duration)
        lines += ["", f"Campaign sample: {len(SAMPLE_CONTROLLERS)} controllers ({', '.join(SAMPLE_CONTROLLERS)}) x "
                  f"{len(campaign.THESIS_PLATFORMS)} platforms x {len(campaign.THESIS_ARMS)} arms = {runs} runs of "
                  f"{args.duration:g} s; CPU per cycle = process CPU time (workers included) / cycles; the thesis "
                  f"matrix ({THESIS_RUNS} runs x {THESIS_DURATION_S:g} s) extrapolated from the wall time. Target: "
                  "< 10 min on 2 cores, <= ~200 us CPU per cycle.", "",
                  "| campaign | processes | wall s | CPU us / cycle | thesis matrix, min (extrapolated) |",
                  "|---|---:|---:|---:|---:|"]
        lines += [f"| {label} | {jobs} | {wall} | {cpu} | {thesis} |" for label, jobs, wall, cpu, thesis in rows]
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
