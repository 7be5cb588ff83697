"""Probe: does a candidate plant effect move the Appendix E cells? (issue 12, session 7)

Before an effect is added to the plant (and to `pa10 calibrate`'s parameters) it must be shown to
move the cells the calibration would fit. This tool runs a few controllers on one training table
with the effect switched in by wrapping ``ArmPlant.step`` in this process only (nothing of the
library changes), and prints r = log10(sim / real) per joint, S1..W2:

    python src/pa10_fidelity/tools/probe_effects.py --effect delay --size 1.0 --plant uncalibrated
    python src/pa10_fidelity/tools/probe_effects.py --effect ripple --size 0.03 --table E.1

Effects (``--size`` in the unit given):
- ``delay``: the torque command reaches the joint late by size x one 2 ms cycle (0..1): the step
  applies size x the previous command + (1 - size) x the new one (the same impulse as a command
  switched size x 2 ms into the step; the servo loop's communication latency, 4.3.3.4 / 5.2).
- ``ripple``: harmonic-drive torque ripple of size x the rated torque at twice the wave
  generator's turn, tau_j = size x rated_j x sin(2 k q_j), k = 50 (the gear ratio).
- none: the plant as it is (the reference row of a probe).
Compliance (the wrist's stiffness) needs no wrapper: probe it with a plant file whose
``compliance.stiffness`` is changed (``--plant FILE``).
"""
from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from typing import Any

import numpy as np

CONTROLLERS = ("PD", "grv_frc_PD", "W-B_FULL_s_acc", "S-L_FULL_adap", "lin_FULL_s_rp")


def _wrap_step(transform: Callable[[Any, np.ndarray], np.ndarray]) -> None:
    from pa10_sim import plant

    step = plant.ArmPlant.step

    def wrapped(self: Any, command: Any, base: Any = None, dt: float = 0.002) -> Any:
        if not isinstance(command, plant.ArmCommand):
            command = plant.ArmCommand.torque(command)
        if command.mode == "torque":
            command = plant.ArmCommand.torque(transform(self, np.array(command.value)))
        return step(self, command, base, dt)

    plant.ArmPlant.step = wrapped  # type: ignore[method-assign]


def install(effect: str, size: float) -> None:
    """Switch the effect in for every ArmPlant of this process."""
    if effect == "delay":
        def delay(p: Any, u: np.ndarray) -> np.ndarray:
            previous = getattr(p, "_probe_previous", u)
            p._probe_previous = u
            return np.asarray(size * previous + (1.0 - size) * u)
        _wrap_step(delay)
    elif effect == "ripple":
        from pa10_dynamics import PA10Parameters

        rated = np.asarray(PA10Parameters.default().rated_torque)
        _wrap_step(lambda p, u: np.asarray(u + size * rated * np.sin(2.0 * 50.0 * np.asarray(p.position))))
    elif effect != "none":
        raise SystemExit(f"probe_effects: unknown effect {effect!r}; valid: none, delay, ripple")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--effect", default="none")
    parser.add_argument("--size", type=float, default=0.0)
    parser.add_argument("--plant", default="uncalibrated", help="preset or plant file")
    parser.add_argument("--table", action="append", help="training table(s), default E.1 and E.5")
    parser.add_argument("--duration", type=float, default=10.0)
    args = parser.parse_args()
    install(args.effect, args.size)
    from pa10_fidelity import load_real_arm
    from pa10_lab.lab import ExperimentConfig, run_in_process
    from pa10_metrics.run import analyze_run

    real = load_real_arm()
    for number in args.table or ["E.1", "E.5"]:
        table = real.table(number)
        for controller in CONTROLLERS:
            run = run_in_process(ExperimentConfig(controller=controller, platform=table.platform or "", arm=table.arm,
                                                  duration_s=args.duration, seed=0, plant=args.plant))
            r = [math.log10(row.wmise / real_value) for row, real_value in zip(analyze_run(run), table.rows[controller])]
            print(number, controller, " ".join(f"{v:+.2f}" for v in r), flush=True)


if __name__ == "__main__":
    main()
