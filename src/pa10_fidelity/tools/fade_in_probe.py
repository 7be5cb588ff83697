#!/usr/bin/env python3
"""How much does the reference's fade-in move the angle WMISE? (issue 12, first bullet)

    .venv/bin/python src/pa10_fidelity/tools/fade_in_probe.py [--controllers PD,W-B_FULL] [--duration 20]

Runs each controller in process on zero / sine twice, with the data file's fade-in and with none
(ramp_time_s = 0: the pure eqs. 5.24-5.25), and prints the per-joint WMISE of both, their ratio
and Table E.1's measured row. The lab reads ramp_time_s from pa10_controllers' data file; the
probe substitutes a copy of that data for the run (no file is changed).
"""
from __future__ import annotations

import argparse
import copy
import sys
from collections.abc import Callable
from typing import Any

from pa10_fidelity import load_real_arm


def _lab() -> Any:
    import pa10_lab.lab

    return pa10_lab.lab


def _analyze() -> Callable[[Any], list[Any]]:
    from pa10_metrics import analyze_run

    return analyze_run


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--controllers", default="PD,grv_frc_PD,W-B_FULL,S-L_FULL")
    parser.add_argument("--duration", type=float, default=20.0)
    args = parser.parse_args(argv)
    lab, analyze_run = _lab(), _analyze()
    original = lab.load_data
    real = load_real_arm().table("E.1")

    def with_ramp(ramp: float) -> Callable[[], dict]:
        def data() -> dict:
            d = copy.deepcopy(original())
            d["trajectories"]["ramp_time_s"] = ramp
            return d
        return data

    try:
        for controller in args.controllers.split(","):
            wmise: dict[float, list[float]] = {}
            for ramp in (float(original()["trajectories"]["ramp_time_s"]), 0.0):
                lab.load_data = with_ramp(ramp)
                config = lab.ExperimentConfig(controller=controller, arm="sine", platform="zero",
                                              duration_s=args.duration, seed=0)
                wmise[ramp] = [row.wmise for row in analyze_run(lab.run_in_process(config))]
            (fade, a), (_, b) = wmise.items()
            print(f"{controller:12s} fade {fade:g} s  " + " ".join(f"{v:.2e}" for v in a))
            print(f"{controller:12s} no fade     " + " ".join(f"{v:.2e}" for v in b)
                  + "   ratio " + " ".join(f"{x / y:.2f}" for x, y in zip(a, b)))
            print(f"{controller:12s} Table E.1   " + " ".join(f"{v:.2e}" for v in real.row(controller)), flush=True)
    finally:
        lab.load_data = original
    return 0


if __name__ == "__main__":
    sys.exit(main())
