"""The `pa10` command: one entry point, one thin module per verb (`pa10_bringup.verbs.<verb>`).

Each verb module defines ``register(parser)``, which adds the verb's arguments to its parser with
``parser.set_defaults(func=handler)``; a handler takes the parsed arguments and returns the process
exit status. Only the module of the verb given on the command line is imported, and each verb
imports what it uses when it runs: `pa10 --help` imports nothing but argparse and this table.
"""
from __future__ import annotations

import argparse
import importlib
import os
import sys
from typing import Any, NoReturn

# (verb, module, one-line help): the one table of the command's verbs, in the order of `--help`.
VERBS = (
    ("bag", "pa10_bringup.verbs.bag", "record, inspect, play and recover rosbag2 MCAP bags"),
    ("param", "pa10_bringup.verbs.param", "list, get and set node parameters (ros2 param)"),
    ("analyze", "pa10_bringup.verbs.analyze", "angle WMISE and WMCNR per bag and joint (tables, plots)"),
    ("experiment", "pa10_bringup.verbs.experiment", "run the whole graph (one process per node) into a bag"),
    ("demo", "pa10_bringup.verbs.demo", "the main job: a short moving-base experiment of the full graph"),
    ("campaign", "pa10_bringup.verbs.campaign", "many in-process experiments (the thesis matrix), in parallel"),
    ("identify", "pa10_bringup.verbs.identify", "identify friction, motor inertias; open-loop check"),
    ("model-eval", "pa10_bringup.verbs.model_eval", "torque WMISE of model variants against a PID experiment"),
    ("report", "pa10_bringup.verbs.report", "the thesis' conclusions beside this simulation's (REPORT.md)"),
    ("fidelity", "pa10_fidelity.cli", "a campaign's results.csv against the real arm's Appendix E, cell by cell"),
    ("calibrate", "pa10_bringup.verbs.calibrate", "fit the plant's per-joint friction to the real arm's training tables"),
)


def _chosen_verb(argv: list[str]) -> str | None:
    """The verb of the command line: its first argument that is not an option."""
    return next((arg for arg in argv if not arg.startswith("-")), None)


class OneLineParser(argparse.ArgumentParser):
    """An argument error is ONE line on stderr (`pa10 VERB: error: ...; see pa10 VERB --help`)
    and exit status 2, not the usage block: every bad input of the command is one line."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")

    def _get_values(self, action: argparse.Action, arg_strings: list[str]) -> Any:
        # argparse drops a value "--" (`--frames=--`) and hands the option an empty list
        given = list(arg_strings)
        if action.option_strings and action.nargs is None and given == ["--"]:
            self.error(f"argument {'/'.join(action.option_strings)}: expected one value, got '--'")
        return super()._get_values(action, arg_strings)


def build_parser(verb: str | None = "*") -> argparse.ArgumentParser:
    """The parser with every verb's full arguments (verb "*"), or with only `verb`'s (the other
    verbs listed with their help; None: the top level only, for `pa10 --help`)."""
    parser = OneLineParser(
        prog="pa10",
        description="PA10-6CE on a moving base: experiments, bags, analysis, campaigns.",
    )
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, module_name, help_text in VERBS:
        sub = subparsers.add_parser(name, help=help_text)
        if verb in ("*", name):
            importlib.import_module(module_name).register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(_chosen_verb(argv))
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:
        # the reader of our output went away (`pa10 bag info BAG | head`): stop quietly, as
        # coreutils do; stdout is pointed at /dev/null so that Python's exit flush stays silent
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141  # 128 + SIGPIPE, a shell's status for it


if __name__ == "__main__":
    sys.exit(main())
