"""`pa10 demo`: two short moving-base experiments of the full graph (what `make demo` runs):
gravity compensation that knows the platform's tilt against the constant-gravity model."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .arguments import duration, experiment_seed


def _demo(args) -> int:
    """A moving-base run that shows the point of the thesis: gravity compensation that knows the
    platform's tilt (accelerometer, eq. 8.3) against the constant-gravity model, same disturbance."""
    from pa10_lab import ExperimentError
    from pa10_lab.config import ExperimentConfig
    from pa10_metrics.run import analyze_run, run_data_from_bag

    from ..orchestrator import run_graph_experiment, summary

    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        print(f"pa10 demo: --out {out}: {error.strerror}", file=sys.stderr)
        return 2
    results = {}
    status = 0
    for controller in ("grv_frc_PD", "grv_frc_PD_s_acc"):
        config = ExperimentConfig(controller=controller, arm="sine", platform="sin_r0p2", duration_s=args.duration,
                                  seed=args.seed)
        try:  # overwrite: only the demo's own intact bags (pa10_bags.remove_bag), else one line
            outcome = run_graph_experiment(config, out / config.name, overwrite=True)
        except ExperimentError as error:
            print(f"pa10 demo: {error}", file=sys.stderr)
            return 2
        print(summary(config, outcome), flush=True)
        status |= 0 if outcome.ok else 1
        if outcome.ok:
            results[controller] = {r.joint: r.wmise for r in analyze_run(run_data_from_bag(outcome.bag))}
    if len(results) == 2:
        const, acc = results["grv_frc_PD"], results["grv_frc_PD_s_acc"]
        print("\nPD + gravity + friction on a pitching platform (sin_r0p2), angle WMISE (eq. 5.22):")
        print("  joint   constant g   accelerometer g   ratio")
        for joint in ("S1", "S2", "E1", "E2", "W1", "W2"):
            print(f"  {joint:5} {const[joint]:12.2e} {acc[joint]:17.2e}   {acc[joint] / const[joint]:5.2f}")
        s = sum(const[j] for j in ("S1", "S2", "E1")), sum(acc[j] for j in ("S1", "S2", "E1"))
        print(f"  S1+S2+E1: the measured gravity changes the tracking error by {100 * (s[1] / s[0] - 1):+.0f}% "
              f"(thesis, beside Fig. 8.5: about -30%)")
    return status


def register(demo: argparse.ArgumentParser) -> None:
    demo.add_argument("--duration", type=duration, default=10.0,
                      help="simulated seconds per run, a whole number of 2 ms periods")
    demo.add_argument("--seed", type=experiment_seed, default=0)
    demo.add_argument("--out", default="bags/demo", help="where the demo's bags go")
    demo.set_defaults(func=_demo)
