"""`pa10 experiment`: one experiment as the whole graph (one process per node), recorded to a bag.

The recorder starts first, then the controller, the base sensors, the platform emulator and
bridge, and last the arm simulator (the clock source), which ends the run after `--duration`
simulated seconds (pa10_bringup.orchestrator). A node that dies or never comes up fails the run
(exit status 1); a bad configuration exits 2.

The graph runs in a ROS domain of its own, chosen free (pa10_bringup.domains), said in the
summary and stored in the bag; `--ros-domain-id N` runs it in N instead. A publisher of the run's
topics that the run did not start fails it, named.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .arguments import duration, experiment_seed, ros_domain_id


def _config_from_args(args):
    from pa10_lab.config import ExperimentConfig

    effects = None
    if args.clean:
        effects = ()
    return ExperimentConfig(controller=args.controller, arm=args.arm, platform=args.platform,
                            duration_s=args.duration, seed=args.seed, arm_joint=args.arm_joint, plant_effects=effects,
                            plant=args.plant)


def _experiment(args) -> int:
    from pa10_lab import ExperimentError

    from ..orchestrator import run_graph_experiment, summary
    from .arguments import writable_file

    try:
        config = _config_from_args(args)
        bag = Path(args.bag) if args.bag else Path("bags") / config.name
        problem = writable_file(bag, "--bag")  # a bag directory created in bag.parent
        if problem:
            raise ExperimentError(problem)
        outcome = run_graph_experiment(config, bag, realtime=args.realtime, overwrite=args.overwrite,
                                       loop_priority=not args.no_loop_priority, ros_domain_id=args.ros_domain_id,
                                       compose=args.compose, viz=not args.no_viz)
    except ExperimentError as error:
        print(f"pa10 experiment: {error}", file=sys.stderr)
        return 2
    print(summary(config, outcome))
    return 0 if outcome.ok else 1


def _add_config_arguments(parser) -> None:
    parser.add_argument("--controller", default="grv_frc_PD", help="control law (thesis name or alias)")
    parser.add_argument("--arm", default="sine",
                        help="arm reference trajectory (ssine, sine, sstep, dstep, asinestep, hold)")
    parser.add_argument("--arm-joint", default="E1", help="stepping joint of asinestep")
    parser.add_argument("--platform", default="zero", help="platform disturbance trajectory")
    parser.add_argument("--duration", type=duration, default=20.0,
                        help="simulated seconds, a whole number of 2 ms periods")
    parser.add_argument("--seed", type=experiment_seed, default=0, help="seed of every noise")
    parser.add_argument("--clean", action="store_true", help="switch every plant effect off")
    parser.add_argument("--plant", metavar="PRESET|FILE",
                        help="the plant: a preset (pa10_sim.PLANT_PRESETS) or a plant file, e.g. of "
                             "`pa10 calibrate` (default: pa10_sim/data/plant.yaml)")


def register(experiment: argparse.ArgumentParser) -> None:
    _add_config_arguments(experiment)
    experiment.add_argument("--bag", help="bag directory (default bags/<name>)")
    experiment.add_argument("--realtime", action="store_true", help="wall-clock 500 Hz instead of lockstep")
    experiment.add_argument("--no-loop-priority", action="store_true",
                            help="real time: do not ask SCHED_FIFO for the sim and the controller "
                                 "(and, below them, the platform side)")
    experiment.add_argument("--compose", choices=("none", "arm", "sides", "all"), default="none",
                            help="none: a process per node; arm: the sim and the controller in one process "
                                 "(one executor); sides: that and the platform side with the viz node in "
                                 "another; all: every node in one process (pa10_bringup.graph)")
    experiment.add_argument("--no-viz", action="store_true",
                            help="do not run pa10_viz (/robot_description and the arm's markers)")
    experiment.add_argument("--overwrite", action="store_true", help="replace an existing bag")
    experiment.add_argument("--ros-domain-id", type=ros_domain_id, default=None, metavar="N",
                            help="run the graph in ROS domain N (default: a free domain of its own, isolated)")
    experiment.set_defaults(func=_experiment)
