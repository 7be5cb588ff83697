#!/usr/bin/env python3
"""How much does the reference's gentle start move the angle WMISE? (issue 12, first bullet)

    .venv/bin/python src/pa10_fidelity/tools/fade_in_probe.py [--controllers PD,W-B_FULL] [--duration 20]
                                                              [--arm sine] [--starts blend,warp,none]

Runs each controller in process on zero / ARM once per start and prints the per-joint WMISE of
each, the ratios against the first, and Table E.1's measured row (sine; E.2 for ssine):

- `warp`: pa10_controllers' gentle start (today a time warp, q = q0 + f(tau(t)), over the data
  file's ramp_time_s);
- `blend`: the gentle start before it, q = q0 + b(t/T) f(t) (quintic b; re-built here around
  the pure trajectory, bit for bit the former `Trajectory.sample`);
- `none`: ramp_time_s = 0, the pure eqs. 5.24-5.28.

The probe substitutes its reference for `make_trajectory` in the lab (and in pa10_controllers'
ControlLoop, for a lab that builds its reference there) for the run; no file is changed.
"""
from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from typing import Any

import numpy as np

from pa10_fidelity import load_real_arm

STARTS = ("blend", "warp", "none")


class BlendStart:
    """The former gentle start: the motion f = q - q0 of the pure trajectory times the quintic
    blend b(s) = 10 s^3 - 15 s^4 + 6 s^5, s = t / T; qd, qdd by the product rule."""

    def __init__(self, pure: Any, ramp_time_s: float):
        self._pure = pure
        self._ramp = float(ramp_time_s)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._pure, name)

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        q, qd, qdd = self._pure.sample(t)
        ramp = self._ramp
        t = float(t)
        if ramp > 0.0 and 0.0 < t < ramp:
            q0 = self._pure.q0_rad
            f = q - q0
            s = t / ramp
            b = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)
            bd = 30.0 * s * s * (1.0 - s) ** 2 / ramp
            bdd = 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s) / (ramp * ramp)
            return q0 + b * f, bd * f + b * qd, bdd * f + 2.0 * bd * qd + b * qdd
        return q, qd, qdd


def reference_factory(start: str, make_trajectory: Callable[..., Any], ramp_time_s: float) -> Callable[..., Any]:
    """make_trajectory with the gentle start `start` whatever ramp the caller passes."""
    def make(name: str, **kwargs: Any) -> Any:
        kwargs.pop("ramp_time_s", None)
        if start == "warp":
            return make_trajectory(name, ramp_time_s=ramp_time_s, **kwargs)
        pure = make_trajectory(name, ramp_time_s=0.0, **kwargs)
        return BlendStart(pure, ramp_time_s) if start == "blend" else pure
    return make


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n")[0])
    parser.add_argument("--controllers", default="PD,grv_frc_PD,W-B_FULL,S-L_FULL")
    parser.add_argument("--duration", type=float, default=20.0)
    parser.add_argument("--arm", default="sine", choices=("sine", "ssine"))
    parser.add_argument("--starts", default=",".join(STARTS))
    args = parser.parse_args(argv)
    starts = args.starts.split(",")
    if any(s not in STARTS for s in starts):
        parser.error(f"--starts: each of {', '.join(STARTS)}")
    import pa10_controllers.loop
    import pa10_lab.lab as lab
    from pa10_controllers import load_data, make_trajectory
    from pa10_metrics.run import analyze_run

    ramp = float(load_data()["trajectories"]["ramp_time_s"])
    real = load_real_arm().appendix_e_table("zero", args.arm)
    patched = [(module, module.make_trajectory) for module in (lab, pa10_controllers.loop)
               if hasattr(module, "make_trajectory")]
    print(f"zero / {args.arm}, {args.duration:g} s, seed 0, ramp_time_s {ramp:g} s; WMISE S1 S2 E1 E2 W1 W2")
    try:
        for controller in args.controllers.split(","):
            wmise: dict[str, list[float]] = {}
            for start in starts:
                for module, _ in patched:
                    module.make_trajectory = reference_factory(start, make_trajectory, ramp)  # type: ignore[attr-defined]
                config = lab.ExperimentConfig(controller=controller, arm=args.arm, platform="zero",
                                              duration_s=args.duration, seed=0)
                wmise[start] = [row.wmise for row in analyze_run(lab.run_in_process(config))]
            first = starts[0]
            for start, values in wmise.items():
                ratio = "" if start == first else f"   /{first} " + " ".join(
                    f"{x / y:.3f}" for x, y in zip(values, wmise[first]))
                print(f"{controller:12s} {start:5s} " + " ".join(f"{v:.3e}" for v in values) + ratio)
            print(f"{controller:12s} {real.number:5s} " + " ".join(f"{v:.3e}" for v in real.row(controller)),
                  flush=True)
    finally:
        for module, original in patched:
            module.make_trajectory = original  # type: ignore[attr-defined]
    return 0


if __name__ == "__main__":
    sys.exit(main())
