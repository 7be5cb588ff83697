"""`pa10 identify friction|motor-inertia|check` (issue 6): identification from experiments.

  pa10 identify friction --simulate [--joints S1,E1] --out FILE [--plant-friction FILE] [--bags DIR] [--sequential]
  pa10 identify friction BAG... --out FILE
  pa10 identify motor-inertia --simulate [--out FILE.yaml] [--plots DIR]
  pa10 identify check --simulate [--friction FILE] [--motor-inertia FILE] [--plot FILE.png]

Exit status: 0 done, 1 an input could not be used (the message says which and why), 2 bad usage.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from .arguments import experiment_seed, positive_float

PROG = "pa10 identify"


def _floats(text: str) -> list[float]:
    try:
        return [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}") from None


def _effects(text: str) -> tuple:
    from pa10_sim import EFFECTS

    names = tuple(x.strip() for x in text.split(",") if x.strip())
    unknown = [n for n in names if n not in EFFECTS]
    if unknown:
        raise argparse.ArgumentTypeError(f"unknown plant effect(s) {unknown}; valid: {', '.join(EFFECTS)}")
    return names


def _plant_options(parser) -> None:
    from pa10_sim import EFFECTS

    group = parser.add_argument_group("simulated arm (--simulate)")
    group.add_argument("--plant-friction", metavar="FILE", type=Path,
                       help="the simulated arm's true friction table (default: the shipped table)")
    group.add_argument("--plant-motor-inertia", metavar="FILE", type=Path,
                       help="the simulated arm's true k^2 I_m, YAML S1: ... W2: [kg m^2] (default Table 4.9)")
    group.add_argument("--plant-without", metavar="EFFECT,...", type=_effects, default=(),
                       help=f"switch plant effects off (of {', '.join(EFFECTS)}; default: all on)")
    group.add_argument("--seed", type=experiment_seed, default=0, help="seed of the plant's noise (default 0)")


def register(top: argparse.ArgumentParser) -> None:
    # imported only when `pa10 identify` is the verb: the sub-commands' help needs them
    from pa10_dynamics import JOINT_NAMES
    from pa10_identify import check as check_id  # the sub-commands' help is the modules' docstrings
    from pa10_identify import friction as friction_id
    from pa10_identify import motor_inertia as motor_id

    top.description, top.formatter_class = __doc__, argparse.RawDescriptionHelpFormatter
    sub = top.add_subparsers(dest="identify_command", metavar="WHAT")

    def usage(args) -> int:  # `pa10 identify` alone
        top.print_help()
        return 2

    top.set_defaults(func=usage)

    p = sub.add_parser("friction", help="friction table from constant-velocity runs (4.3.2)",
                       description=friction_id.__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("bags", nargs="*", metavar="BAG", help="constant-velocity run bags (instead of --simulate)")
    p.add_argument("--simulate", action="store_true", help="run the protocol on the simulated arm")
    p.add_argument("--joints", default=",".join(JOINT_NAMES), help="joints to run (default all six)")
    p.add_argument("--out", metavar="FILE", type=Path, required=True, help="friction table file to write")
    p.add_argument("--prior", metavar="FILE", type=Path,
                   help="table whose curves the joints not identified keep (default: the shipped table)")
    p.add_argument("--bags", dest="bag_dir", metavar="DIR", type=Path, help="write one bag per run here")
    p.add_argument("--plot", metavar="FILE", type=Path, help="Fig. 4.4 plot (default: FILE with .png)")
    p.add_argument("--velocities", type=_floats,
                   help="velocity magnitudes [rad/s] instead of the thesis grid (both signs are run)")
    p.add_argument("--warmup-s", type=float, help="warm-up duration [s] (default 600, step 1)")
    p.add_argument("--max-run-s", type=float,
                   help="cap on each run's constant-velocity duration [s] (default: the whole window)")
    p.add_argument("--sequential", action="store_true",
                   help="run the protocol's runs one after another on one arm (default: as one batch, "
                        "pa10_identify.friction_batch)")
    _plant_options(p)
    p.set_defaults(func=run_friction)

    p = sub.add_parser("motor-inertia", help="k^2 I_m per joint class from torque steps (4.3.3.4)",
                       description=motor_id.__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--simulate", action="store_true", help="run the steps on the simulated arm (required)")
    p.add_argument("--joints", default=",".join(JOINT_NAMES), help="joints to step (default all six)")
    p.add_argument("--out", metavar="FILE", type=Path, help="YAML to write (S1: ... W2:, kg m^2)")
    p.add_argument("--friction", metavar="FILE", type=Path, help="the model's friction table (default shipped)")
    p.add_argument("--plots", metavar="DIR", type=Path, help="write the Figs. 4.12-4.15 plots here")
    _plant_options(p)
    p.set_defaults(func=run_motor_inertia)

    p = sub.add_parser("check", help="open-loop sine torques, run against the model (4.3.4)",
                       description=check_id.__doc__,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--simulate", action="store_true", help="drive the simulated arm (required)")
    p.add_argument("--friction", metavar="FILE", type=Path, help="the model's friction table (default shipped)")
    p.add_argument("--motor-inertia", metavar="FILE", type=Path, help="the model's k^2 I_m YAML (default Table 4.9)")
    p.add_argument("--duration", type=positive_float, help="seconds (default 10)")
    p.add_argument("--plot", metavar="FILE", type=Path, help="Fig. 4.16 plot (PNG)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON, not Markdown")
    _plant_options(p)
    p.set_defaults(func=run_check_command)


def _fail(message: str, status: int = 1) -> int:
    print(f"{PROG}: error: {message}", file=sys.stderr)
    return status


def _plant(args):
    from pa10_dynamics import FrictionTable
    from pa10_identify import load_motor_inertia, simulated_plant

    friction = FrictionTable.load(args.plant_friction) if args.plant_friction else None
    inertia = load_motor_inertia(args.plant_motor_inertia) if args.plant_motor_inertia else None
    return simulated_plant(args.seed, friction, inertia, args.plant_without)


def run_friction(args) -> int:
    if bool(args.bags) == bool(args.simulate):
        return _fail("give either --simulate or bags (BAG...), not both and not neither", 2)
    from pa10_bags import BagError
    from pa10_dynamics import JOINT_NAMES, FrictionTable, PA10Model
    from pa10_dynamics.errors import DynamicsError
    from pa10_identify import IdentifyError, parse_joints
    from pa10_identify import friction as friction_id
    try:
        model = PA10Model()
        prior = FrictionTable.load(args.prior) if args.prior else model.friction_table
        if args.simulate:
            joints = parse_joints(args.joints)
            plant = _plant(args)
            velocities = {j: args.velocities for j in joints} if args.velocities else None

            points: list = []
            bag_config = {"seed": args.seed, "plant": {"effects": list(plant.config.active_effects())}}

            def finished(run):  # each run as it ends: estimate (or flag), report, bag
                point = friction_id.estimate_or_flag(run, model)
                status = "ok" if point.accepted else f"flagged: {point.reason}"
                print(f"{run.name}: reached {point.reached_rad_s:+.4f} rad/s, {point.torque_nm:+.3f} N m, "
                      f"{point.samples} samples, {status}", file=sys.stderr)
                if args.bag_dir:
                    friction_id.write_bag(args.bag_dir / run.name, run, bag_config)
                points.append(point)

            if args.sequential:
                friction_id.run_protocol(plant, joints, velocities, args.warmup_s, args.max_run_s, on_run=finished)
            else:
                from pa10_identify.friction_batch import run_protocol_batch

                run_protocol_batch(plant, joints, velocities, args.warmup_s, args.max_run_s, on_run=finished,
                                   seed=args.seed)
                # reported in the plan's order (joint, magnitude, + then -), not the order the runs ended
                points.sort(key=lambda p: (JOINT_NAMES.index(p.joint), abs(p.commanded_rad_s), -p.commanded_rad_s))
            reference = plant.true_model.friction_table
        else:
            runs = [friction_id.run_from_bag(path) for path in args.bags]
            points = friction_id.identify(runs, model)
            joints = tuple(n for n in JOINT_NAMES if any(p.joint == n for p in points))
            reference = None
        table = friction_id.friction_table(points, prior)
        report = friction_id.save_table(args.out, table, points)
        from pa10_identify.plots import plot_friction  # matplotlib only when it is needed

        plot = plot_friction(args.plot or args.out.with_suffix(".png"), table, joints, points, reference)
    except (IdentifyError, BagError, DynamicsError, ValueError) as error:  # every package error is a ValueError
        return _fail(str(error))
    flagged = sum(1 for p in points if not p.accepted)
    print(f"{PROG} friction: {len(points) - flagged} of {len(points)} runs in {args.out} "
          f"({flagged} flagged, see {report}); plot {plot}", file=sys.stderr)
    return 0


def run_motor_inertia(args) -> int:
    if not args.simulate:
        return _fail("motor-inertia runs its torque steps on the simulated arm: pass --simulate", 2)
    from pa10_bags import BagError
    from pa10_dynamics import JOINT_NAMES, FrictionTable
    from pa10_dynamics.errors import DynamicsError
    from pa10_identify import IdentifyError, model_with, parse_joints
    from pa10_identify import motor_inertia as motor_id
    try:
        joints = parse_joints(args.joints)
        model = model_with(FrictionTable.load(args.friction) if args.friction else None)
        plant = _plant(args)
        runs = motor_id.run_steps(plant, model, joints)
        fits = motor_id.fit_classes(runs, model)
        values = motor_id.motor_inertias(fits, model.params.motor_inertia)
        if args.out:
            motor_id.save_motor_inertias(args.out, values, fits)
        if args.plots:
            from pa10_identify.plots import plot_steps

            for sign, name in ((1.0, "motor_inertia_positive_steps.png"), (-1.0, "motor_inertia_negative_steps.png")):
                plot_steps(args.plots / name, runs, model, values, sign)
    except (IdentifyError, BagError, DynamicsError, ValueError) as error:  # every package error is a ValueError
        return _fail(str(error))
    print("\n".join(motor_id.summary_lines(fits)))
    truth = plant.true_model.params.motor_inertia
    print("simulated arm's true k^2 I_m: " + ", ".join(f"{n} {v:.4g}" for n, v in zip(JOINT_NAMES, truth)))
    if args.out:
        print(f"{PROG} motor-inertia: wrote {args.out}", file=sys.stderr)
    return 0


def run_check_command(args) -> int:
    if not args.simulate:
        return _fail("check drives the simulated arm: pass --simulate", 2)
    from pa10_bags import BagError
    from pa10_dynamics import FrictionTable
    from pa10_dynamics.errors import DynamicsError
    from pa10_identify import IdentifyError, load_motor_inertia, model_with
    from pa10_identify import check as check_id
    try:
        inertia = load_motor_inertia(args.motor_inertia) if args.motor_inertia else None
        model = model_with(FrictionTable.load(args.friction) if args.friction else None, inertia)
        result = check_id.run_check(_plant(args), model, args.duration, args.seed)
        if args.plot:
            from pa10_identify.plots import plot_check

            plot_check(args.plot, result)
    except (IdentifyError, BagError, DynamicsError, ValueError) as error:  # every package error is a ValueError
        return _fail(str(error))
    sys.stdout.write(json.dumps(result.summary, indent=2) + "\n" if args.json else check_id.summary_table(result))
    return 0
