"""Per-run cost of one 2 ms control cycle: pa10_controllers.batch.BatchControlLoop.step on N runs
against ControlLoop.step per run, same laws, same inputs, same run (issue 11).

Rows: the registered laws (controller_names(), the thesis' mix: chapter 5's and Table 8.1's; N = 273
is the 39 thesis controllers x 7 platforms' worth of rows, 546 the whole Appendix E matrix)
repeated to N, alternating the sine and ssine trajectories; N = 1 is given for single laws (the
node's case). Inputs: states near the reference with moving-base IMU samples, precomputed, so
only the loops are timed; the best of REPEATS passes (the machine is shared: the minimum measures
this code, the others the neighbours' load).
Writes bench/results/batch_laws.md. Run: nice -n 10 .venv/bin/python bench/bench_batch_laws.py
"""
from __future__ import annotations

import os
import time
from typing import Any

import numpy as np
import pinocchio as pin
from common import write_table

from pa10_controllers import controller_names
from pa10_controllers.batch import BatchControlLoop
from pa10_controllers.loop import ControlLoop, LoopSettings
from pa10_dynamics import PA10Model

CYCLES = 60
REPEATS = 5
PERIOD_NS = 2_000_000
Q0 = np.array([0.1, 0.5, 0.6, -0.2, 0.3, 0.1])


def inputs(n: int, seed: int = 0) -> list[tuple[np.ndarray, ...]]:
    rng = np.random.default_rng(seed)
    q = Q0 + 0.01 * rng.standard_normal((n, 6))
    out = []
    for _ in range(CYCLES + 1):
        q = q + 0.002 * rng.standard_normal((n, 6))
        out.append((q.copy(), 0.1 * rng.standard_normal((n, 6)), np.zeros((n, 6)),
                    np.array([0.0, 0.0, 9.81]) + 0.3 * rng.standard_normal((n, 3)),
                    0.05 * rng.standard_normal((n, 2))))
    return out


def settings_for(names: list[str]) -> list[LoopSettings]:
    return [LoopSettings.defaults(controller=name, trajectory=("sine", "ssine")[i % 2], sim_time=True)
            for i, name in enumerate(names)]


def time_batch(model: Any, settings: list[LoopSettings], data: list[tuple[np.ndarray, ...]]) -> tuple[float, float]:
    """Best per-run cost [us] of one cycle of BatchControlLoop.step, and of the compiled laws'
    call inside it (``law_kernel.law_rows`` through ``_KernelRows.compute``) in the same pass."""
    best, best_laws = float("inf"), float("inf")
    for _ in range(REPEATS):
        loop = BatchControlLoop(settings, model)
        loop.step(0, *data[0])                      # the first state builds the trajectories
        rows, spent = loop._rows, [0]
        compute = rows.compute

        def timed_compute(*args: Any) -> Any:
            start = time.perf_counter_ns()
            result = compute(*args)
            spent[0] += time.perf_counter_ns() - start
            return result
        rows.compute = timed_compute  # type: ignore[method-assign]
        start = time.perf_counter_ns()
        for k in range(1, CYCLES + 1):
            loop.step(k * PERIOD_NS, *data[k])
        elapsed = time.perf_counter_ns() - start
        if elapsed < best * CYCLES * len(settings) * 1e3:
            best = elapsed / CYCLES / len(settings) / 1e3
            best_laws = spent[0] / CYCLES / len(settings) / 1e3
    return best, best_laws


def time_loops(model: Any, settings: list[LoopSettings], data: list[tuple[np.ndarray, ...]]) -> float:
    """Best per-run cost [us] of one cycle of ControlLoop.step, run by run."""
    best = float("inf")
    rows = range(len(settings))
    for _ in range(REPEATS):
        loops = [ControlLoop(s, model) for s in settings]
        for i in rows:
            q, qd, tau, force, rp = data[0]
            loops[i].step(0, q[i], qd[i], tau[i], force[i], rp[i])
        start = time.perf_counter_ns()
        for k in range(1, CYCLES + 1):
            q, qd, tau, force, rp = data[k]
            stamp = k * PERIOD_NS
            for i in rows:
                loops[i].step(stamp, q[i], qd[i], tau[i], force[i], rp[i])
        best = min(best, (time.perf_counter_ns() - start) / CYCLES / len(settings) / 1e3)
    return best


def bare_rnea_us(model: Any) -> float:
    """One bare pinocchio.rnea call of the arm [us], best of REPEATS: the machine's gauge (the
    issue's floor, about 1.6 us on an idle machine)."""
    data = model.pin_model.createData()
    q, v, a = np.full(6, 0.3), np.full(6, 0.1), np.full(6, 0.2)
    best = float("inf")
    for _ in range(REPEATS):
        start = time.perf_counter_ns()
        for _ in range(2000):
            pin.rnea(model.pin_model, data, q, v, a)
        best = min(best, (time.perf_counter_ns() - start) / 2000 / 1e3)
    return best


def main() -> None:
    model = PA10Model()
    gauge_before = bare_rnea_us(model)
    names = list(controller_names())
    rows: list[list[Any]] = []
    cases: list[tuple[str, list[str]]] = [
        (f"N = 1, {name}", [name]) for name in ("PD", "grv_frc_PD_s_acc", "W-B_FULL_adap", "S-L_FULL_s_rp")]
    for n in (14, 39, 273, 546):
        cases.append((f"N = {n}, the {len(names)} laws repeated", [names[i % len(names)] for i in range(n)]))
    single: list[float] = []
    single_laws: list[float] = []
    for label, chosen in cases:
        settings = settings_for(chosen)
        data = inputs(len(settings))
        batch_us, laws_us = time_batch(model, settings, data)
        loop_us = time_loops(model, settings, data)
        groups = len(BatchControlLoop(settings, model).groups)
        rows.append([label, groups, f"{batch_us:.1f}", f"{laws_us:.1f}", f"{loop_us:.1f}", f"{loop_us / batch_us:.2f}"])
        if len(chosen) == 1:
            single.append(batch_us / loop_us)
            single_laws.append(laws_us)
    gauge_after = bare_rnea_us(model)
    load = os.getloadavg()[0]
    notes = (f"One bare pinocchio.rnea call in this run: {gauge_before:.2f} us before, {gauge_after:.2f} us "
             f"after (about 1.6 us when idle); load average {load:.1f} on {os.cpu_count()} cores at the end "
             "(a loaded machine slows the many small numpy and Python calls of both loops more than one "
             "Pinocchio call: compare the two columns, not the absolute numbers).\n\n"
             f"Per-run cost of one control cycle [us] (best of {REPEATS} passes of {CYCLES} cycles): the batch's "
             "step divided by N, and within it the laws' one call per cycle (law_kernel.law_rows, compiled: "
             "every row's law), against ControlLoop.step per run on the same rows and inputs in the same run. "
             "Groups: the law families (the rows' codes; one kernel call for all of them).\n\n"
             f"N = 1 (the node): the batch's step costs {min(single):.0f} to {max(single):.0f} times "
             "ControlLoop.step: its loop around the laws (stamps, checks, safe commands) is a fixed number "
             "of numpy calls on small arrays, where ControlLoop works on Python floats; so ControlLoop stays "
             "the node's and the single run's loop, around the same compiled laws (Controller.compute calls "
             "law_rows with one row), and tests/pa10_controllers/test_batch.py binds the two loops (row i = "
             f"ControlLoop.step to 1e-12). The compiled laws inside the batch of one cost {min(single_laws):.0f} "
             f"to {max(single_laws):.0f} us.")
    write_table("batch_laws", "Batched control laws: per-run cost per 2 ms cycle",
                ["case", "groups", "BatchControlLoop [us/run]", "of which law_rows [us/run]",
                 "ControlLoop.step [us/run]", "speed-up"],
                rows, notes)


if __name__ == "__main__":
    main()
