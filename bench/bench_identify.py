"""Benchmark of `pa10 identify` (pa10_identify): the identification next to the
experiment it analyses, per second of recorded run, in one process.

- friction steps 3-9 (``estimate_point``) on a 10 s constant-velocity run, next to the simulated
  experiment of the same 10 s (ArmPlant velocity mode, default effects);
- the eq. 4.5 simulation of the motor-inertia fit (``simulate_eq_4_5``, one call per fit
  evaluation) on a 2 s torque-step run, next to the ArmPlant run of those 2 s;
- one whole class fit (``fit_classes``, E2, both step signs).

Writes bench/results/identify.md. Not a test: nothing here asserts on time.
"""
from __future__ import annotations

import time

from common import write_table

from pa10_identify import estimate_point, model_with, run_protocol, simulated_plant
from pa10_identify.motor_inertia import fit_classes, run_steps, simulate_eq_4_5


def timed(function, repeats: int = 3) -> tuple[float, object]:
    """Best wall time of ``repeats`` calls [s] and the last result."""
    best, result = float("inf"), None
    for _ in range(repeats):
        start = time.perf_counter()
        result = function()
        best = min(best, time.perf_counter() - start)
    return best, result


def main() -> None:
    model = model_with()
    rows = []

    def friction_run():
        plant = simulated_plant(seed=0)
        return run_protocol(plant, ["S1"], {"S1": [0.1]}, warmup_s=0.0, max_run_s=10.0)[0]

    t_sim, run = timed(friction_run, repeats=1)
    seconds = run.state_stamp_s[-1] - run.state_stamp_s[0]
    t_est, point = timed(lambda: estimate_point(run, model))
    rows.append(["baseline: simulated friction run (ArmPlant, velocity mode), incl. positioning",
                 f"{t_sim / seconds * 1e3:.1f}", f"{seconds:.1f} s run"])
    rows.append(["friction steps 3-9 (estimate_point)", f"{t_est / seconds * 1e3:.1f}",
                 f"{point.samples} samples kept, {100 * t_est / t_sim:.1f} % of the experiment"])

    plant = simulated_plant(seed=0, without=("payload", "parameter_errors"))
    t_steps, runs = timed(lambda: run_steps(plant, model, ["E2"]), repeats=1)
    step_seconds = sum(r.state_stamp_s[-1] - r.state_stamp_s[0] for r in runs)
    t_eq45, _ = timed(lambda: simulate_eq_4_5(runs[0], model, 0.06))
    one = runs[0].state_stamp_s[-1] - runs[0].state_stamp_s[0]
    rows.append(["baseline: torque-step run (ArmPlant, torque mode + hold law)",
                 f"{t_steps / step_seconds * 1e3:.1f}", f"{len(runs)} runs of {one:.1f} s"])
    rows.append(["eq. 4.5 simulation of one fit evaluation (simulate_eq_4_5)", f"{t_eq45 / one * 1e3:.1f}",
                 f"{100 * t_eq45 / (t_steps / len(runs)):.1f} % of one run"])
    t_fit, fits = timed(lambda: fit_classes(runs, model), repeats=1)
    rows.append(["whole fit of class (E2), both signs (fit_classes)", f"{t_fit / step_seconds * 1e3:.1f}",
                 f"{fits[0].evaluations} evaluations, {t_fit:.2f} s in all"])
    write_table("identify", "pa10 identify: identification cost next to the experiment's",
                ["what", "ms per second of run", "notes"], rows,
                "Per second of recorded 500 Hz data; best of 3 for the analysis, one pass for the simulations.")


if __name__ == "__main__":
    main()
