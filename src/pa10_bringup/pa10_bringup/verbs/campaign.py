"""`pa10 campaign`: the thesis' experiment matrix (or any part of it), in-process and in parallel.

    pa10 campaign --controllers all --platforms all --arms all --duration 20 --seed 0 --jobs 2 --out results/
    pa10 campaign --controllers PD,grv_frc_PD,grv_frc_PD_s_acc --platforms sin_r0p2 --arms sine --bags --out r/
    pa10 campaign ... --cluster tcp://scheduler:8786    # the same runs on a Dask distributed cluster
    pa10 campaign ... --batch-size 40 --batch-memory 1024   # batches of at most 40 runs / 1 GiB
    pa10 campaign ... --per-run                           # each run alone (the node-equal path of before)

The runs go out in batches (pa10_lab.batch: N runs stepped together per cycle, each run's numbers
those of the run alone), across --jobs processes or the --cluster's workers; --per-run steps each
run alone.

Writes DIR/results.csv (controller,platform,arm,joint,wmise,wmcnr), DIR/tables.md (Appendix E and
F layout), DIR/plots/ (bar charts ordered by S1+S2+E1), DIR/errors.txt for runs that failed, and
with --bags one bag per run in DIR/bags/. A non-empty DIR is refused unless --overwrite, which
replaces these outputs (and only intact bags: pa10_bags.remove_bag) and leaves other files alone.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from .arguments import cluster_address, duration, experiment_seed, positive_int


def _names(text: str, all_names, kind: str, valid) -> list[str]:
    """A comma-separated list, or 'all'; unknown names refused up front, listing the valid ones."""
    from pa10_lab import ExperimentError

    if text.strip() == "all":
        return list(all_names)
    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names:
        raise ExperimentError(f"--{kind}: empty list")
    bad = [n for n in names if not valid(n)]
    if bad:
        raise ExperimentError(f"--{kind}: unknown {', '.join(map(repr, bad))}; "
                              f"valid: {', '.join(all_names)} (or 'all')")
    return names


def _is_controller(name: str) -> bool:
    from pa10_controllers import canonical_name

    try:
        canonical_name(name)
        return True
    except ValueError:
        return False


def _prepare_out(out: Path, bag_names: list[str], overwrite: bool) -> None:
    """--out: a new or empty directory; a non-empty one only with --overwrite, which replaces the
    campaign's own outputs and, with --bags, only intact bags (pa10_bags.remove_bag's rules,
    checked here for every run before the first one starts). Other files are left alone."""
    from pa10_bags import BagError, removable_files
    from pa10_lab import ExperimentError

    if out.exists() and not out.is_dir():
        raise ExperimentError(f"--out {out}: it is a file, not a directory")
    if out.is_dir() and any(out.iterdir()) and not overwrite:
        raise ExperimentError(f"--out {out} is not empty (an earlier campaign?): choose another "
                              f"directory or pass --overwrite to replace its results")
    for name in bag_names:
        try:
            removable_files(out / "bags" / name, logs=False)
        except BagError as error:
            raise ExperimentError(f"--bags: {error}") from None
    out.mkdir(parents=True, exist_ok=True)


def _campaign(args) -> int:
    from cuesim_bridge import platform_trajectory_names
    from pa10_analysis.tables import rows_to_csv, rows_to_markdown
    from pa10_controllers import trajectory_names
    from pa10_lab import ExperimentError
    from pa10_lab.batch import DEFAULT_MEMORY_LIMIT_BYTES
    from pa10_lab.campaign import (
        DEFAULT_BATCH_SIZE,
        THESIS_ARMS,
        THESIS_PLATFORMS,
        make_matrix,
        rows_of,
        run_campaign,
        thesis_controllers,
    )

    if args.per_run and (args.batch_size is not None or args.batch_memory is not None or args.engine is not None):
        print("pa10 campaign: --per-run runs each run alone: it takes no --batch-size, --batch-memory or --engine",
              file=sys.stderr)
        return 2
    try:
        controllers = _names(args.controllers, thesis_controllers(), "controllers", _is_controller)
        platforms = _names(args.platforms, THESIS_PLATFORMS, "platforms", lambda n: n in platform_trajectory_names())
        arms = _names(args.arms, THESIS_ARMS, "arms", lambda n: n in trajectory_names())
        configs = make_matrix(controllers, platforms, arms, args.duration, args.seed, plant=args.plant)
    except ExperimentError as error:
        print(f"pa10 campaign: {error}", file=sys.stderr)
        return 2
    out = Path(args.out)
    try:
        _prepare_out(out, [c.name for c in configs] if args.bags else [], args.overwrite)
    except (ExperimentError, OSError) as error:
        message = error if isinstance(error, ExperimentError) else f"--out {out}: {error.strerror}"
        print(f"pa10 campaign: {message}", file=sys.stderr)
        return 2
    bag_dir = str(out / "bags") if args.bags else None
    print(f"campaign: {len(configs)} runs of {args.duration:g} s ({len(controllers)} controllers x "
          f"{len(platforms)} platforms x {len(arms)} arms), "
          f"{'cluster ' + args.cluster if args.cluster else f'{args.jobs} local processes'}", flush=True)
    start = time.monotonic()
    try:
        outcomes = run_campaign(configs, jobs=args.jobs, cluster=args.cluster, bag_dir=bag_dir,
                                progress=not args.no_progress, per_run=args.per_run,
                                batch_size=args.batch_size or DEFAULT_BATCH_SIZE,
                                memory_limit_bytes=(args.batch_memory or DEFAULT_MEMORY_LIMIT_BYTES >> 20) << 20,
                                engine=args.engine)
    except (ExperimentError, ValueError, OSError, TimeoutError) as error:  # e.g. a scheduler that refuses
        print(f"pa10 campaign: {error}", file=sys.stderr)
        return 2
    wall = time.monotonic() - start
    rows = rows_of(outcomes)
    failed = [o for o in outcomes if o.error]
    try:
        (out / "results.csv").write_text(rows_to_csv(rows))
        (out / "tables.md").write_text(rows_to_markdown(rows))
        if failed:
            (out / "errors.txt").write_text("".join(f"{o.config.name}: {o.error}\n" for o in failed))
        else:  # an earlier campaign's (--overwrite): stale, not this one's
            (out / "errors.txt").unlink(missing_ok=True)
        if rows and not args.no_plots:
            from pa10_analysis.plots import plot_bars

            (out / "plots").mkdir(exist_ok=True)
            for metric in ("wmise", "wmcnr"):
                plot_bars(rows, out / "plots", metric)
    except OSError as error:
        print(f"pa10 campaign: cannot write the results in {out}: {error.strerror}", file=sys.stderr)
        return 2
    simulated = len(configs) * args.duration
    print(f"{len(configs) - len(failed)}/{len(configs)} runs in {wall:.1f} s: {60 * len(configs) / wall:.1f} runs/min, "
          f"{simulated / wall:.1f} simulated s per wall s; results in {out}")
    for o in failed:
        print(f"FAILED {o.config.name}: {o.error}", file=sys.stderr)
    return 1 if failed else 0


def register(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--controllers", default="all",
                        help="comma-separated law names, or 'all' (Table 8.1 + PA10_vel)")
    parser.add_argument("--platforms", default="all",
                        help="comma-separated platform trajectories, or 'all' (Appendix E)")
    parser.add_argument("--arms", default="all", help="comma-separated arm trajectories, or 'all' (sine, ssine)")
    parser.add_argument("--duration", type=duration, default=20.0,
                        help="simulated seconds per run, a whole number of 2 ms periods")
    parser.add_argument("--seed", type=experiment_seed, default=0)
    parser.add_argument("--plant", metavar="PRESET|FILE",
                        help="the plant: a preset (pa10_sim.PLANT_PRESETS) or a plant file, e.g. of "
                             "`pa10 calibrate` (default: pa10_sim/data/plant.yaml)")
    parser.add_argument("--jobs", type=positive_int, default=2, help="local worker processes (>= 1)")
    parser.add_argument("--cluster", type=cluster_address,
                        help="Dask scheduler address (tcp://host:port) instead of local processes")
    parser.add_argument("--batch-size", type=positive_int, metavar="N",
                        help="runs stepped together per batch, at most (default 300: pa10_lab.campaign.DEFAULT_BATCH_SIZE)")
    parser.add_argument("--batch-memory", type=positive_int, metavar="MIB",
                        help="memory one batch may take, MiB (default 3072: pa10_lab.batch.DEFAULT_MEMORY_LIMIT_BYTES); "
                             "a longer run than fits is refused")
    parser.add_argument("--engine", choices=("vectorised", "reference"),
                        help="the batch classes: vectorised (default; numpy over the runs) or reference "
                             "(the scalar plant and controller loop per run, the test oracle)")
    parser.add_argument("--per-run", action="store_true",
                        help="step each run alone (run_in_process, the path of before) instead of in batches")
    parser.add_argument("--out", required=True, help="output directory")
    parser.add_argument("--bags", action="store_true", help="also write one bag per run (DIR/bags/)")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace the results (and, with --bags, the intact bags) of an earlier "
                             "campaign in DIR; without it a non-empty DIR is refused")
    parser.add_argument("--no-plots", action="store_true")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.set_defaults(func=_campaign)
