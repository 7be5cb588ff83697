"""`pa10 param list|get|set|dump NODE [NAME [VALUE]]`: `ros2 param` through the same services.

The standard rcl_interfaces parameter services of the node (`NODE/list_parameters`,
`NODE/get_parameters`, `NODE/set_parameters`) are called with rclpy's AsyncParameterClient.
VALUE is parsed as YAML, as `ros2 param set` does (`1` int, `1.0` double, `true` bool,
`[1.0, 2.0]` double array, anything else a string). A node that does not answer within
--timeout, an unknown parameter and a refused value (with the node's reason) exit with status 1.

`ParameterClient` is importable (the launcher uses it to store every node's parameters in the
experiment's configuration).
"""
from __future__ import annotations

import argparse


def register(parser: argparse.ArgumentParser) -> None:
    from ..param_client_node import DEFAULT_TIMEOUT_S  # rclpy is imported by its methods only
    from .arguments import positive_float

    parser.description = __doc__
    commands = parser.add_subparsers(dest="param_command", metavar="PARAM_COMMAND", required=True)
    for name, help_text in (("list", "names of a node's parameters"),
                            ("get", "value of one parameter"),
                            ("set", "set one parameter (VALUE parsed as YAML)"),
                            ("dump", "every parameter and value of a node, as YAML")):
        command = commands.add_parser(name, help=help_text)
        command.add_argument("node", metavar="NODE", help="node name, e.g. /pa10_controller")
        if name in ("get", "set"):
            command.add_argument("name", metavar="NAME")
        if name == "set":
            command.add_argument("value", metavar="VALUE")
        # DDS discovery of a new participant in a busy 500 Hz graph takes 3-6 s here (FastDDS
        # announces a participant 5 times at once, then every few seconds): 5 s was too tight
        command.add_argument("--timeout", type=positive_float, default=DEFAULT_TIMEOUT_S,
                             help=f"seconds to wait for the node (default {DEFAULT_TIMEOUT_S:g})")
        command.set_defaults(func=run_param)


def run_param(args) -> int:
    from ..param_client_node import run_param_command  # rclpy only when the verb runs

    return run_param_command(args)
