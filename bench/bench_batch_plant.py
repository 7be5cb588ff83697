"""Benchmark of pa10_sim.batch: the per-run cost of one 2 ms plant step, N runs stepped together.

Side by side in one run, the same configurations: ``BatchPlant.step`` of N runs (default plant:
every effect on; a moving base, the bench_pa10_sim motion; torque mode, gravity-holding
command) against N ``ArmPlant.step`` calls, for N = 1, 39, 273, 546; and the two rigid-body
backends of the batch (``rigid_body="compiled"``, ``"pinocchio"``: rneaInParallel + one crba per run;
``"numpy"``: the vectorised RNEA/CRBA of pa10_dynamics.batch), with one bare ``pinocchio.rnea``
of the floating arm as the floor. Target (issue 11): < 8 us per run-step at N >= 273; at N = 1 the
node's path (ArmPlant) must not get slower. ``"compiled"`` (the default since 2026-12-17: the
per-row RNEA/CRBA of pa10_dynamics.compiled, which ArmPlant also uses) is the third backend. Writes bench/results/batch_plant.md. Not a test:
nothing here asserts on time. Run it under ``nice -n 10`` on a shared machine.
"""
from __future__ import annotations

import sys
import time

import numpy as np
import pinocchio as pin
from common import write_table

from pa10_dynamics import BaseMotion, PA10Model
from pa10_sim import ArmPlant, PlantConfig
from pa10_sim.batch import BaseMotionBatch, BatchPlant

Q0 = np.array([0.1, 0.5, 0.8, 0.1, 0.5, 0.1])
SIZES = (1, 39, 273, 546)
STEPS = 60  # per timed repeat (0.12 s of simulated time)
REPEATS = 3


def moving_base(k: int) -> BaseMotion:
    t = 0.002 * k
    return BaseMotion.from_roll_pitch(0.27 * np.sin(2.8 * t), 0.2 * np.sin(1.4 * t),
                                      0.76 * np.cos(2.8 * t), 0.28 * np.cos(1.4 * t),
                                      -2.1 * np.sin(2.8 * t), -0.39 * np.sin(1.4 * t)).freeze()


def plants(model: PA10Model, n: int) -> list[ArmPlant]:
    out = []
    for i in range(n):
        plant = ArmPlant(model, PlantConfig.default(), np.random.default_rng(i))
        plant.reset(Q0)
        out.append(plant)
    return out


def best_us(function, steps: int) -> float:
    """Best over REPEATS of the mean CPU time of one call of ``function(k)``, microseconds (the
    process's CPU time, not wall time: the machine is shared, and a batch's cost is its CPU)."""
    best = float("inf")
    for r in range(REPEATS):
        start = time.process_time()
        for k in range(steps):
            function(r * steps + k)
        best = min(best, (time.process_time() - start) / steps)
    return best * 1e6


def main() -> None:
    model = PA10Model()
    hold = model.gravity(Q0)
    motions = [moving_base(k) for k in range(REPEATS * STEPS)]
    rows = []
    floor = pin.rnea  # one bare rnea of the floating arm (the unit)
    data = model.pin_floating.createData()
    fq, fv, fa = np.zeros(13), np.full(12, 0.1), np.zeros(12)
    fq[6], fq[7:] = 1.0, Q0
    rnea_us = best_us(lambda k: floor(model.pin_floating, data, fq, fv, fa), 2000)
    for n in SIZES:
        scalar = plants(model, n)
        scalar_us = best_us(lambda k: [p.step(hold, motions[k]) for p in scalar], STEPS) / n
        commands = np.tile(hold, (n, 1))
        mode = np.zeros(n, dtype=bool)
        bases = [BaseMotionBatch.stack([motions[k]] * n) for k in range(len(motions))]
        costs = {}
        for backend in ("compiled", "pinocchio", "numpy"):
            batch = BatchPlant(plants(model, n), rigid_body=backend)
            costs[backend] = best_us(lambda k: batch.step(commands, mode, bases[k]), STEPS) / n
        rows.append([n, f"{scalar_us:.1f}", f"{costs['compiled']:.1f}", f"{costs['pinocchio']:.1f}",
                     f"{costs['numpy']:.1f}", f"{scalar_us / costs['compiled']:.1f}",
                     f"{costs['compiled'] / rnea_us:.1f}"])
        print(rows[-1], file=sys.stderr)
    notes = (f"CPU time of the process (`time.process_time`). One bare `pinocchio.rnea` of the floating arm "
             f"in this run: {rnea_us:.2f} us. Per run-step: "
             "the cost of one 2 ms step of one run (the batch's whole step divided by N). Default plant "
             "(data/plant.yaml: payload, parameter errors, compliance, noises, quantisation), moving base "
             "(one frozen platform motion shared by every run, as a campaign shares its platforms), torque "
             f"mode. Best of {REPEATS} x {STEPS} steps. The rows of the batch equal the ArmPlant steps bit "
             "for bit with the compiled backend (ArmPlant's own terms and the same sub-steps, "
             "tests/pa10_sim/test_batch_plant.py); speed-up and batch / bare rnea: the compiled backend.")
    write_table("batch_plant", "pa10_sim.batch: BatchPlant.step against ArmPlant.step, per run-step",
                ["N", "ArmPlant us/run", "BatchPlant (compiled) us/run", "BatchPlant (pinocchio) us/run",
                 "BatchPlant (numpy RNEA/CRBA) us/run",
                 "speed-up", "batch / bare rnea"], rows, notes)


if __name__ == "__main__":
    main()
