"""`pa10 report` (issue 5 section 4).

    pa10 report --out DIR [--duration S] [--jobs 2] [--seed 0] [--quick] [--plant PRESET|FILE]

Runs the campaign subset and the model evaluations its claims need and writes
DIR/REPORT.md (each conclusion of sections 5.3, 7.5, 8.4, 8.5 beside the figure measured here),
DIR/results.csv, DIR/model_eval.csv and DIR/plots/.
"""
from __future__ import annotations

import argparse
import sys
import time

from .arguments import experiment_seed, positive_float, positive_int, writable_directory


def _report(args) -> int:
    from pa10_analysis.report import ReportError, write_report

    problem = writable_directory(args.out, "--out")
    if problem:
        print(f"pa10 report: {problem}", file=sys.stderr)
        return 2
    start = time.monotonic()
    try:
        path = write_report(args.out, duration_s=args.duration, quick=args.quick, jobs=args.jobs, seed=args.seed,
                            progress=not args.no_progress, plant=args.plant)
    except (ReportError, ValueError, OSError) as error:
        print(f"pa10 report: {error}", file=sys.stderr)
        return 2
    print(f"pa10 report: {path} written in {time.monotonic() - start:.0f} s")
    return 0


def register(parser: argparse.ArgumentParser) -> None:
    parser.description, parser.formatter_class = __doc__, argparse.RawDescriptionHelpFormatter
    parser.add_argument("--out", required=True, help="output directory")
    parser.add_argument("--duration", type=positive_float, default=None,
                        help="simulated seconds per run (default 20, --quick 0.6)")
    parser.add_argument("--jobs", type=positive_int, default=2, help="worker processes (default 2)")
    parser.add_argument("--seed", type=experiment_seed, default=0)
    parser.add_argument("--plant", metavar="PRESET|FILE",
                        help="the plant of every run: a preset (pa10_sim.PLANT_PRESETS) or a plant file "
                             "(default: pa10_sim/data/plant.yaml)")
    parser.add_argument("--quick", action="store_true", help="short runs (a smoke test of the whole report)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.set_defaults(func=_report)
