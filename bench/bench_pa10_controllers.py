"""Per-cycle compute time of every pa10_controllers law, next to its baselines, in one run.

Baselines measured in the same run: a bare numpy PD of the same Table 5.1 gains (the floor of a
model-free law), one pinocchio.rnea call on the PA10 model (the floor of a model-based law), and
the pa10_dynamics calls the model-based laws make (friction table, inverse dynamics, G(q)).
Targets (issue 3): every law < 100 us per cycle, the model-free ones < 20 us.
Writes bench/results/pa10_controllers.md. Run: .venv/bin/python bench/bench_pa10_controllers.py
"""
import pathlib
import platform
import time

import numpy as np
import pinocchio as pin

import pa10_controllers as pc
from pa10_dynamics import PA10Model

CYCLES = 500
REPEATS = 7
DT = 0.002
RESULT = pathlib.Path(__file__).parent / "results" / "pa10_controllers.md"


def per_call_us(function, inputs, setup=None):
    """Best over REPEATS of the mean time per call [us] of function(*inputs[k]) (the minimum: the
    machine is shared, so the other runs measure the neighbours' load, not this code)."""
    samples = []
    for _ in range(REPEATS):
        if setup is not None:
            setup()
        start = time.perf_counter_ns()
        for args in inputs:
            function(*args)
        samples.append((time.perf_counter_ns() - start) / len(inputs) / 1e3)
    return min(samples)


def main():
    model = PA10Model()
    traj = pc.make_trajectory("sine")
    rng = np.random.default_rng(0)
    start_t = 2.0
    states = []
    for k in range(CYCLES):     # states near the sine reference: the unsaturated working regime
        q_d, qd_d, _ = traj.sample(start_t + DT * k)
        states.append((q_d + 0.002 * rng.standard_normal(6), qd_d + 0.01 * rng.standard_normal(6)))
    sensors = {"specific_force": np.array([0.1, -0.2, 9.8]), "roll_pitch": np.array([0.05, -0.03])}

    rows = []
    kp = np.array(pc.load_data()["pid"]["kp_motor"]) * 50.0
    kd = np.array(pc.load_data()["pid"]["kd_motor"]) * 50.0

    def bare_pd(t, q, qd):
        q_d, qd_d, _ = traj.sample(t)
        return np.clip(-kp * (q - q_d) - kd * (qd - qd_d), -232.0, 232.0)

    timed = [(start_t + DT * k, q, qd) for k, (q, qd) in enumerate(states)]
    baseline_pd = per_call_us(bare_pd, timed)
    data = model.pin_model.createData()
    zero = np.zeros(6)
    baseline_rnea = per_call_us(lambda q, qd: pin.rnea(model.pin_model, data, q, qd, zero), states)
    dynamics = {
        "PA10Model.friction": per_call_us(lambda q, qd: model.friction(qd), states),
        "PA10Model.gravity_matrix": per_call_us(lambda q, qd: model.gravity_matrix(q), states),
        "PA10Model.inverse_dynamics": per_call_us(lambda q, qd: model.inverse_dynamics(q, qd, zero), states),
        "PA10Model.coriolis_matrix": per_call_us(lambda q, qd: model.coriolis_matrix(q, qd), states),
        "Trajectory.sample (sine)": per_call_us(lambda t, q, qd: traj.sample(t), timed),
    }

    for name in pc.controller_names():
        law = pc.make_controller(name, model, traj)

        def restart(law=law):      # every run replays the same cycles from a fresh law
            law.reset()

        def cycle(t, q, qd, law=law):
            law.compute(t, q, qd, **sensors)
        us = per_call_us(cycle, timed, setup=restart)
        model_based = pc.spec(name).model_based
        target = 100.0 if model_based else 20.0
        rows.append((name, "model-based" if model_based else "model-free", us, target))

    # The call the lab and the node make: LawSwitch.compute (no blend running) around the law.
    switch_rows = []
    for name in ("PD", "PID", "sat_sl", "grv_frc_PD_s_acc"):
        switch = pc.LawSwitch(pc.make_controller(name, model, traj), 0.5)

        def restart(switch=switch):
            switch.active.reset()

        def switched(t, q, qd, switch=switch):
            switch.compute(t, q, qd, **sensors)
        switch_rows.append((name, per_call_us(switched, timed, setup=restart),
                            next(us for law, _, us, _ in rows if law == name)))

    lines = [
        "# pa10_controllers: per-cycle compute time",
        "",
        f"Machine: {platform.processor() or platform.machine()}, Python {platform.python_version()}, "
        f"numpy {np.__version__}, pinocchio {pin.__version__}. Best of {REPEATS} runs of "
        f"{CYCLES} cycles along the sine trajectory (states near the reference), every law with "
        "the thesis model (friction on) and the base-sensor inputs supplied.",
        "",
        "| law | kind | us / cycle | target us | meets | x bare numpy PD | x one rnea |",
        "|---|---|---:|---:|---|---:|---:|",
    ]
    for name, kind, us, target in rows:
        lines.append(f"| {name} | {kind} | {us:.1f} | {target:.0f} | {'yes' if us < target else 'NO'} | "
                     f"{us / baseline_pd:.1f} | {us / baseline_rnea:.1f} |")
    lines += ["", "Baselines and the pa10_dynamics calls inside the model-based laws (same run):", "",
              "| call | us / call |", "|---|---:|",
              f"| bare numpy PD of the same gains (trajectory sample + clip) | {baseline_pd:.1f} |",
              f"| one pinocchio.rnea on the PA10 model | {baseline_rnea:.1f} |"]
    lines += [f"| {call} | {us:.1f} |" for call, us in dynamics.items()]
    lines += ["", "LawSwitch.compute (what the lab and the controller node call, no blend running), same run:", "",
              "| law | LawSwitch.compute us | Controller.compute us | switch overhead us |", "|---|---:|---:|---:|"]
    lines += [f"| {name} | {us:.1f} | {law_us:.1f} | {us - law_us:.1f} |" for name, us, law_us in switch_rows]
    worst_free = max(us for _, kind, us, _ in rows if kind == "model-free")
    worst_model = max(us for _, kind, us, _ in rows if kind == "model-based")
    lines += ["", f"Slowest model-free law: {worst_free:.1f} us (target 20); slowest model-based law: "
              f"{worst_model:.1f} us (target 100).", ""]
    RESULT.parent.mkdir(parents=True, exist_ok=True)
    RESULT.write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
