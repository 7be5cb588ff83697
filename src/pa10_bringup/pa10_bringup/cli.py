"""The `pa10` command: one entry point, one sub-command module per capability.

Each module in SUBCOMMAND_MODULES defines ``register(subparsers)``, which adds its sub-commands
with ``parser.set_defaults(func=handler)``; a handler takes the parsed arguments and returns the
process exit status.
"""
from __future__ import annotations

import argparse
import importlib
import sys

SUBCOMMAND_MODULES = (
    "pa10_experiments.bag_commands",       # pa10 bag info|play|recover|record
    "pa10_experiments.param_commands",     # pa10 param get|set|list
    "pa10_experiments.analysis_commands",  # pa10 analyze
    "pa10_experiments.experiment_commands",  # pa10 experiment, pa10 demo
    "pa10_experiments.campaign_commands",  # pa10 campaign
    "pa10_experiments.identify_commands",  # pa10 identify friction|motor-inertia|check
    "pa10_experiments.report_commands",    # pa10 model-eval, pa10 report
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="pa10",
        description="PA10-6CE on a moving base: experiments, bags, analysis, campaigns.",
    )
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for module_name in SUBCOMMAND_MODULES:
        importlib.import_module(module_name).register(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
