"""`pa10 model-eval` (issue 5 section 3).

    pa10 model-eval --arm sine --platform sin_r2p0 [--duration 20] [--seed 0] [--variants fixed|moving]
                    [--jobs 2] [--format md|csv] [--plant PRESET|FILE]

The PID experiment and each model variant simulated in closed loop under the same PID,
reference and platform motion (thesis 5.2.1, 7.4); prints torque WMISE with variants as rows and
joints as columns (Fig. 5.4 set on the zero platform, Tables 7.1-7.12 set on a moving one).
--plant is the experiment's plant (the "real arm"); the models are always the model itself.
`pa10 fidelity RESULTS --model-eval FILE.csv` compares the csv with Tables 7.x.
"""
from __future__ import annotations

import argparse
import sys

from .arguments import experiment_seed, positive_float, positive_int


def _valid(kind: str, name: str, names) -> str | None:
    names = list(names)
    return None if name in names else f"unknown {kind} {name!r}; valid: {', '.join(names)}"


def _model_eval(args) -> int:
    from cuesim_bridge import platform_trajectory_names
    from pa10_analysis.model_eval import ModelEvalError, evaluate_models, thesis_table, variant_sets
    from pa10_controllers import trajectory_names

    for problem in (_valid("--arm", args.arm, trajectory_names()),
                    _valid("--platform", args.platform, platform_trajectory_names()),
                    None if args.variants is None else _valid("--variants", args.variants, variant_sets())):
        if problem:
            print(f"pa10 model-eval: {problem}", file=sys.stderr)
            return 2
    try:
        result = evaluate_models(args.arm, args.platform, duration_s=args.duration, seed=args.seed,
                                 variant_set=args.variants, jobs=args.jobs, plant=args.plant)
    except (ModelEvalError, ValueError) as error:
        print(f"pa10 model-eval: {error}", file=sys.stderr)
        return 2
    sys.stdout.write(result.to_csv() if args.format == "csv" else result.to_markdown(thesis_table(args.arm,
                                                                                                  args.platform)))
    return 0


def register(parser: argparse.ArgumentParser) -> None:
    parser.description, parser.formatter_class = __doc__, argparse.RawDescriptionHelpFormatter
    parser.add_argument("--arm", default="sine", help="PA10 trajectory (default sine)")
    parser.add_argument("--platform", default="sin_r2p0", help="platform trajectory (default sin_r2p0 = roll sin)")
    parser.add_argument("--duration", type=positive_float, default=20.0, help="simulated seconds (default 20)")
    parser.add_argument("--seed", type=experiment_seed, default=0)
    parser.add_argument("--variants", default=None,
                        help="fixed (Fig. 5.4) or moving (Tables 7.1-7.12); default: fixed on zero, else moving")
    parser.add_argument("--jobs", type=positive_int, default=2, help="worker processes (default 2)")
    parser.add_argument("--format", choices=("md", "csv"), default="md")
    parser.add_argument("--plant", metavar="PRESET|FILE",
                        help="the experiment's plant: a preset (pa10_sim.PLANT_PRESETS) or a plant file, e.g. of "
                             "`pa10 calibrate` (default: pa10_sim/data/plant.yaml)")
    parser.set_defaults(func=_model_eval)
