"""Per-call cost of the PA10 model next to its floor (bare pinocchio.rnea) and the trace formulation.

Targets (issue 2): moving-base inverse_dynamics within 3x of the bare rnea call on the same model,
and at least 100x faster than the trace formulation of the tests.
"""
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
from common import per_call_us, write_table

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "pa10_dynamics"))
from trace_model import TraceModel, platform_transform

from pa10_dynamics import BaseMotion, PA10Model


def main():
    model = PA10Model()
    rng = np.random.default_rng(0)
    q, qd, qdd, u = (rng.uniform(-1, 1, 6) for _ in range(4))
    pose, rate, acc = rng.uniform(-0.2, 0.2, 6), rng.uniform(-0.5, 0.5, 6), rng.uniform(-1, 1, 6)
    base = BaseMotion.from_cuesim(pose, rate, acc)
    fixed_model, fixed_data = model.pin_model, model.pin_model.createData()
    float_model, float_data = model.pin_floating, model.pin_floating.createData()
    fq = np.concatenate([base.ff_configuration, q])
    fv, fa = np.concatenate([base.ff_velocity, qd]), np.concatenate([base.ff_acceleration, qdd])
    trace = TraceModel(model.params)
    a_p = platform_transform(pose, rate, acc, model.params.offset_x)

    floor_fixed = per_call_us(lambda: pin.rnea(fixed_model, fixed_data, q, qd, qdd))
    floor_float = per_call_us(lambda: pin.rnea(float_model, float_data, fq, fv, fa))
    trace_fixed = per_call_us(lambda: trace.torques(q, qd, qdd), repeat=3, min_time=0.2)
    trace_moving = per_call_us(lambda: trace.torques(q, qd, qdd, *a_p), repeat=3, min_time=0.2)
    calls = [
        ("inverse_dynamics, fixed base", lambda: model.inverse_dynamics(q, qd, qdd), floor_float, trace_fixed),
        ("inverse_dynamics, moving base", lambda: model.inverse_dynamics(q, qd, qdd, base), floor_float, trace_moving),
        ("forward_dynamics, fixed base", lambda: model.forward_dynamics(q, qd, u), floor_float, None),
        ("forward_dynamics, moving base", lambda: model.forward_dynamics(q, qd, u, base), floor_float, None),
        ("mass_matrix", lambda: model.mass_matrix(q), floor_fixed, None),
        ("gravity_matrix", lambda: model.gravity_matrix(q), floor_fixed, None),
        ("gravity (level)", lambda: model.gravity(q), floor_fixed, None),
        ("coriolis", lambda: model.coriolis(q, qd), floor_fixed, None),
        ("platform_terms (PF, PV, g_p)", lambda: model.platform_terms(q, qd, base), floor_float, None),
        ("BaseMotion.from_cuesim", lambda: BaseMotion.from_cuesim(pose, rate, acc), floor_float, None),
    ]
    rows = [["bare pinocchio.rnea, 6-DOF fixed model (floor)", f"{floor_fixed:.2f}", "1.00", ""],
            ["bare pinocchio.rnea, free-flyer + 6 model (floor)", f"{floor_float:.2f}", "1.00", ""],
            ["trace formulation, fixed base (tests/pa10_dynamics/trace_model.py)", f"{trace_fixed:.0f}", "", ""],
            ["trace formulation, moving base", f"{trace_moving:.0f}", "", ""]]
    for label, fn, floor, trace_time in calls:
        t = per_call_us(fn)
        rows.append([label, f"{t:.2f}", f"{t / floor:.2f}", f"{trace_time / t:.0f}x" if trace_time else ""])
    write_table("pa10_dynamics", "pa10_dynamics: per-call time (us)",
                ["call", "us per call", "ratio to its rnea floor", "speed-up over trace formulation"], rows,
                "Targets: moving-base inverse_dynamics <= 3x the free-flyer rnea floor; "
          ">= 100x faster than the trace formulation. "
                "Floors and calls measured in the same run (best of 7 repeats).")


if __name__ == "__main__":
    main()
