"""`pa10 calibrate`: fit the plant's per-joint friction to the real arm's training tables (issue 12).

    pa10 calibrate --out plants/calibrated.yaml --budget-min 30              # defaults: E.1,E.2,E.5,E.6
    pa10 calibrate --out p.yaml --tables E.1,E.3 --controllers PD,W-B_FULL --params friction,static
    pa10 calibrate --out p.yaml --optimiser trf --torque-tables none         # the gradient fit
    pa10 calibrate --out p.yaml --tables E.1,E.2,E.3,E.4,E.5,E.6 --torque-tables auto   # + Tables 7.1-7.4
    pa10 campaign --plant plants/calibrated.yaml ...                          # use the fitted plant

The engine is pa10_fidelity.calibrate (its docstring: loss, optimiser, Jacobian, state). The state
file (default OUT.state.json) keeps every evaluation: an interrupted calibration resumes when the
same command is run again; a corrupt state file or one of another calibration is refused (the file
is kept). Exit status 0, 2 with one line on stderr for a bad input, 130 when interrupted.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any


def _names(text: str) -> list[str]:
    return [n.strip() for n in text.split(",") if n.strip()]


def _calibrate(args: argparse.Namespace) -> int:
    from pa10_fidelity import FidelityError
    from pa10_fidelity.calibrate import Calibration, Evaluation, auto_torque_tables, checked_subset, write_plant

    out = Path(args.out)
    state = Path(args.state) if args.state else out.with_name(out.name + ".state.json")
    bar: Any = None
    try:
        if out.exists() and out.is_dir():
            raise FidelityError(f"--out {out} is a directory; give the plant file to write")
        tables = _names(args.tables)
        torque_tables = (auto_torque_tables(tables) if args.torque_tables.strip() == "auto"
                         else [] if args.torque_tables.strip() == "none" else _names(args.torque_tables))
        subset = checked_subset(tables, _names(args.controllers), args.duration, args.seed,
                                torque_tables=torque_tables)
        calibration_args = dict(groups=_names(args.params), base_plant=args.base_plant, state_path=state,
                                budget_s=60.0 * args.budget_min, jobs=args.jobs, max_evaluations=args.max_evaluations,
                                optimiser=args.optimiser)
        calibration = Calibration(subset, **calibration_args)  # every refusal before any output
        if not args.no_progress:
            from tqdm import tqdm

            bar = tqdm(total=round(60.0 * args.budget_min), unit="s", desc="calibrate", dynamic_ncols=True,
                       bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.0f}/{total:.0f} s of budget{postfix}")
            best: list[float] = []

            def progress(e: Evaluation, count: int, elapsed: float) -> None:
                best.append(e.loss)
                bar.n = min(elapsed, bar.total)
                bar.set_postfix_str(f"eval {count}, loss {e.loss:.4f} (best {min(best):.4f}), "
                                    f"median factor {e.median_factor:.2f}"
                                    + ("" if e.torque_median_factor is None
                                       else f", torque {e.torque_median_factor:.2f}"), refresh=True)

            calibration.progress = progress
        if calibration.state.evaluations:
            print(f"calibrate: resuming from {state} ({len(calibration.state.evaluations)} evaluations, "
                  f"{calibration.state.elapsed_s / 60.0:.1f} min spent)", file=sys.stderr, flush=True)
        result = calibration.run()
        if bar is not None:
            bar.close()
            bar = None
        path = write_plant(result, out)
    except FidelityError as error:
        if bar is not None:
            bar.close()
        print(f"pa10 calibrate: {error}", file=sys.stderr)
        return 2
    except OSError as error:
        if bar is not None:
            bar.close()
        print(f"pa10 calibrate: {getattr(error, 'filename', None) or out}: {error.strerror or error}", file=sys.stderr)
        return 2
    loss = result.provenance["loss"]
    fitted = "; ".join(f"{k} {', '.join(f'{v:.3g}' for v in values)}" for k, values in result.provenance["fitted"].items())
    print(f"calibrate: {result.evaluations} evaluations ({result.resumed} replayed from the state file), "
          f"{'converged' if result.converged else 'budget or evaluation limit reached'}; loss {loss['before']:.4f} -> "
          f"{loss['after']:.4f}, median factor {loss['median_factor_before']:.2f} -> {loss['median_factor_after']:.2f}, "
          f"within 2x {100 * loss['within_2x_before']:.0f} % -> {100 * loss['within_2x_after']:.0f} % "
          f"({loss['cells']} training cells)"
          + ("" if "torque_cells" not in loss else
             f", torque median factor {loss['torque_median_factor_before']:.2f} -> "
             f"{loss['torque_median_factor_after']:.2f} ({loss['torque_cells']} Tables 7.x cells)")
          + f"; {fitted}; wrote {path}")
    return 0


def _budget(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not (0.0 < value <= 24 * 60.0):
        raise argparse.ArgumentTypeError(f"must be > 0 and at most 1440 minutes, got {text}")
    return value


def register(parser: argparse.ArgumentParser) -> None:
    """Add the arguments of `pa10 calibrate` to its parser (the `pa10` command's verb table)."""
    from pa10_fidelity.calibrate import (
        DEFAULT_CONTROLLERS,
        DEFAULT_GROUPS,
        DEFAULT_OPTIMISER,
        DEFAULT_TABLES,
        GROUPS,
        OPTIMISER_DESCRIPTIONS,
    )

    from .arguments import duration, experiment_seed, positive_int

    parser.add_argument("--out", required=True, help="plant file to write (YAML, loadable with --plant FILE)")
    parser.add_argument("--tables", default=",".join(DEFAULT_TABLES),
                        help="training tables of the loss, comma-separated (of E.1-E.6; held-out ones are refused)")
    parser.add_argument("--torque-tables", default="auto", metavar="auto|none|LIST",
                        help="training Tables 7.x whose full-model row joins the loss (of 7.1-7.4; held-out ones are "
                             "refused); auto (default): those of the --tables' platform motions; none: angles only")
    parser.add_argument("--controllers", default=",".join(DEFAULT_CONTROLLERS),
                        help="controllers of the loss, comma-separated (Appendix E rows, PA10_vel excluded)")
    parser.add_argument("--params", default=",".join(DEFAULT_GROUPS),
                        help=f"parameter groups to fit, comma-separated, of {', '.join(GROUPS)} "
                             "(per joint; bounds in pa10_sim/data/plant.yaml)")
    parser.add_argument("--optimiser", default=DEFAULT_OPTIMISER,
                        help="; ".join(f"{k}: {v}" for k, v in OPTIMISER_DESCRIPTIONS.items())
                        + f" (default {DEFAULT_OPTIMISER}; an unknown name is refused listing these)")
    parser.add_argument("--base-plant", metavar="PRESET|FILE", help="the plant the fit starts from (default: default)")
    parser.add_argument("--duration", type=duration, default=20.0, help="simulated seconds per run")
    parser.add_argument("--seed", type=experiment_seed, default=0)
    parser.add_argument("--budget-min", type=_budget, default=30.0,
                        help="time budget of the whole calibration, resumed runs included (minutes)")
    parser.add_argument("--max-evaluations", type=positive_int, default=200,
                        help="at most this many campaigns of the subset")
    parser.add_argument("--jobs", type=positive_int, default=2, help="local worker processes")
    parser.add_argument("--state", help="state file (default OUT.state.json): a rerun resumes from it")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.set_defaults(func=_calibrate)
