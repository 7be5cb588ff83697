"""Benchmark of pa10_sim and base_sensors: cost of one 2 ms control cycle.

Targets next to their baselines, in one run: the plant step (clean and default effects, fixed and
moving base, torque and velocity mode) next to one bare ``PA10Model.forward_dynamics`` call (a
plant step makes one rnea + one crba for its rigid-body terms and 2 sub-steps on Python floats,
about two forward-dynamics worth of work); the base
sensor read per 2 ms (observe + 2 ADC samples + moving average) next to a bare numpy mean of a
16 x 5 buffer. Writes bench/results/pa10_sim.md. Not a test: nothing here asserts on time.
"""
from __future__ import annotations

import platform
import statistics
import time
from pathlib import Path

import numpy as np

from base_sensors import BaseSensorFilter, SimulatedAdcSource
from pa10_dynamics import BaseMotion, PA10Model
from pa10_sim import ArmCommand, ArmPlant, PlantConfig

RESULTS = Path(__file__).parent / "results" / "pa10_sim.md"
Q0 = np.array([0.1, 0.5, 0.8, 0.1, 0.5, 0.1])
CYCLES = 1500


def per_call_us(function, calls=CYCLES, repeats=3):
    """Median over ``repeats`` of the mean time of one call, microseconds."""
    samples = []
    for _ in range(repeats):
        start = time.perf_counter()
        for k in range(calls):
            function(k)
        samples.append((time.perf_counter() - start) / calls * 1e6)
    return statistics.median(samples)


def moving_base(k):
    t = 0.002 * k
    return BaseMotion.from_roll_pitch(0.27 * np.sin(2.8 * t), 0.2 * np.sin(1.4 * t),
                                      0.76 * np.cos(2.8 * t), 0.28 * np.cos(1.4 * t),
                                      -2.1 * np.sin(2.8 * t), -0.39 * np.sin(1.4 * t))


def main() -> None:
    model = PA10Model()
    bases = [moving_base(k) for k in range(CYCLES)]  # built outside the timed loops
    hold = model.gravity(Q0)
    rows = []

    qd = np.full(6, 0.2)
    rows.append(("baseline: model.forward_dynamics, fixed base",
                 per_call_us(lambda k: model.forward_dynamics(Q0, qd, hold))))
    rows.append(("baseline: model.forward_dynamics, moving base",
                 per_call_us(lambda k: model.forward_dynamics(Q0, qd, hold, bases[k]))))

    def plant_case(config, moving, velocity_mode=False):
        plant = ArmPlant(model, config, np.random.default_rng(0))
        plant.reset(Q0)
        sine = 5.0 * np.sin(np.arange(CYCLES) * 0.01)

        def cycle(k):
            if k == 0:
                plant.reset(Q0)
            command = (ArmCommand.velocity(np.full(6, 0.1 * np.sin(k * 0.01))) if velocity_mode
                       else hold + sine[k])
            plant.step(command, bases[k] if moving else None)
        return per_call_us(cycle)

    clean, default = PlantConfig.clean(), PlantConfig.default()
    rows.append(("plant.step, clean, fixed base", plant_case(clean, False)))
    rows.append(("plant.step, clean, moving base", plant_case(clean, True)))
    rows.append(("plant.step, default effects, moving base", plant_case(default, True)))
    rows.append(("plant.step, default effects, moving base, velocity mode",
                 plant_case(default, True, velocity_mode=True)))
    rows.append(("baseline: BaseMotion.extrapolate (1 per plant step)",
                 per_call_us(lambda k: bases[k].extrapolate(0.001))))

    buffer = np.zeros((16, 5))
    rows.append(("baseline: numpy mean of a 16 x 5 buffer",
                 per_call_us(lambda k: buffer.mean(axis=0), calls=20000)))
    source = SimulatedAdcSource(np.random.default_rng(0))
    sensor = BaseSensorFilter(source)
    sensor.calibrate(-0.001)
    rotations = [b.rotation_base_in_world for b in bases]
    offset = [0]

    def sensor_cycle(k):
        t = 0.002 * (offset[0] + 1)
        offset[0] += 1
        source.observe(t, rotations[k], np.zeros(3))
        sensor.read(t)
    rows.append(("base sensors: observe + read per 2 ms (2 ADC samples)",
                 per_call_us(sensor_cycle)))

    rows += lab_cycle_rows()

    lines = [
        "# pa10_sim and base_sensors: cost of one 2 ms cycle",
        "",
        f"Machine: {platform.processor() or platform.machine()}, Python "
        f"{platform.python_version()}; median of 3 runs of {CYCLES} cycles "
        "(sensor baseline 20000). The control period is 2000 us.",
        "",
        "| what | us per call | share of the 2 ms period |",
        "|---|---:|---:|",
    ]
    lines += [f"| {name} | {us:.1f} | {us / 2000 * 100:.1f} % |" for name, us in rows]
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


def lab_cycle_rows(seconds: float = 2.0) -> list:
    """One in-process lab cycle (pa10_lab.lab order, grv_frc_PD_s_acc on sin_r0p2, default
    plant), timed by phase (bench_lab.interleaved_stages): the median over the cycles of each phase
    (robust to a shared machine)."""
    from bench_lab import STAGE_NAMES, interleaved_stages

    from pa10_lab.lab import ExperimentConfig

    config = ExperimentConfig(controller="grv_frc_PD_s_acc", platform="sin_r0p2", duration_s=seconds)
    median = np.median(interleaved_stages(config), axis=0) * 1e6
    names = STAGE_NAMES
    return [(f"lab cycle, median: {name}", us) for name, us in zip(names, median)]


if __name__ == "__main__":
    main()
