"""`pa10 model-eval` and `pa10 report` (issue 5 sections 3 and 4).

    pa10 model-eval --arm sine --platform sin_r2p0 [--duration 20] [--seed 0] [--variants fixed|moving]
                    [--jobs 2] [--format md|csv]
    pa10 report --out DIR [--duration S] [--jobs 2] [--seed 0] [--quick]

model-eval: the PID experiment and each model variant simulated in closed loop under the same PID,
reference and platform motion (thesis 5.2.1, 7.4); prints torque WMISE with variants as rows and
joints as columns (Fig. 5.4 set on the zero platform, Tables 7.1-7.12 set on a moving one).
report: runs the campaign subset and the model evaluations its claims need and writes
DIR/REPORT.md (each conclusion of sections 5.3, 7.5, 8.4, 8.5 beside the figure measured here),
DIR/results.csv, DIR/model_eval.csv and DIR/plots/.
"""
from __future__ import annotations

import argparse
import sys
import time


def _valid(kind: str, name: str, names) -> str | None:
    names = list(names)
    return None if name in names else f"unknown {kind} {name!r}; valid: {', '.join(names)}"


def _model_eval(args) -> int:
    from cuesim_bridge import platform_trajectory_names
    from pa10_controllers import trajectory_names

    from .model_eval import ModelEvalError, evaluate_models, thesis_table, variant_sets

    for problem in (_valid("--arm", args.arm, trajectory_names()),
                    _valid("--platform", args.platform, platform_trajectory_names()),
                    None if args.variants is None else _valid("--variants", args.variants, variant_sets())):
        if problem:
            print(f"pa10 model-eval: {problem}", file=sys.stderr)
            return 2
    try:
        result = evaluate_models(args.arm, args.platform, duration_s=args.duration, seed=args.seed,
                                 variant_set=args.variants, jobs=args.jobs)
    except (ModelEvalError, ValueError) as error:
        print(f"pa10 model-eval: {error}", file=sys.stderr)
        return 2
    sys.stdout.write(result.to_csv() if args.format == "csv" else result.to_markdown(thesis_table(args.arm,
                                                                                                  args.platform)))
    return 0


def _report(args) -> int:
    from .report import ReportError, write_report

    start = time.monotonic()
    try:
        path = write_report(args.out, duration_s=args.duration, quick=args.quick, jobs=args.jobs, seed=args.seed,
                            progress=not args.no_progress)
    except (ReportError, ValueError) as error:
        print(f"pa10 report: {error}", file=sys.stderr)
        return 2
    print(f"pa10 report: {path} written in {time.monotonic() - start:.0f} s")
    return 0


def _positive_float(text: str) -> float:
    value = float(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text}")
    return value


def _positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {text}")
    return value


def register(subparsers) -> None:
    parser = subparsers.add_parser("model-eval", help="torque WMISE of model variants against a PID experiment",
                                   description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--arm", default="sine", help="PA10 trajectory (default sine)")
    parser.add_argument("--platform", default="sin_r2p0", help="platform trajectory (default sin_r2p0 = roll sin)")
    parser.add_argument("--duration", type=_positive_float, default=20.0, help="simulated seconds (default 20)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--variants", default=None,
                        help="fixed (Fig. 5.4) or moving (Tables 7.1-7.12); default: fixed on zero, else moving")
    parser.add_argument("--jobs", type=_positive_int, default=2, help="worker processes (default 2)")
    parser.add_argument("--format", choices=("md", "csv"), default="md")
    parser.set_defaults(func=_model_eval)

    parser = subparsers.add_parser("report", help="the thesis' conclusions beside this simulation's (REPORT.md)",
                                   description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", required=True, help="output directory")
    parser.add_argument("--duration", type=_positive_float, default=None,
                        help="simulated seconds per run (default 20, --quick 0.6)")
    parser.add_argument("--jobs", type=_positive_int, default=2, help="worker processes (default 2)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--quick", action="store_true", help="short runs (a smoke test of the whole report)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.set_defaults(func=_report)
