"""The parameter client (`pa10 param`, the launcher): list/get/set a node's parameters through
its standard rcl_interfaces services (`NODE/list_parameters`, `NODE/get_parameters`,
`NODE/set_parameters`) with rclpy's AsyncParameterClient, as `ros2 param` does.

VALUE is parsed as YAML, as `ros2 param set` does (`1` int, `1.0` double, `true` bool,
`[1.0, 2.0]` double array, anything else a string). `ParameterClient` is importable (the launcher
uses it to store every node's parameters in the experiment's configuration).
"""
from __future__ import annotations

import json
import sys
from collections.abc import Sequence

import yaml

from .errors import BringupError

DEFAULT_TIMEOUT_S = 15.0  # s: wait for a node's parameter services (see --timeout)


class ParameterError(BringupError):
    """A parameter request failed: the message names the node, the parameter and the reason."""


class ParameterClient:
    """Blocking list/get/set of one node's parameters over its parameter services.

    `node` is the rclpy node that calls the services (not spinning in another executor while a
    request runs); `target` the full name of the node whose parameters are read
    ("/pa10_controller" or "pa10_controller").
    """

    def __init__(self, node, target: str, timeout_s: float = DEFAULT_TIMEOUT_S):
        from rclpy.parameter_client import AsyncParameterClient

        self._node = node
        self.target = target if target.startswith("/") else "/" + target
        self.timeout_s = float(timeout_s)
        self._client = AsyncParameterClient(node, self.target)
        if not self._client.wait_for_services(timeout_sec=self.timeout_s):
            raise ParameterError(f"node {self.target} does not answer (no parameter services "
                                 f"within {self.timeout_s:g} s): is it running, in this ROS_DOMAIN_ID?")

    def _wait(self, future, what: str):
        from rclpy.executors import SingleThreadedExecutor

        # an executor of the node's own context (the node must not be spinning elsewhere)
        executor = SingleThreadedExecutor(context=self._node.context)
        try:
            executor.add_node(self._node)
            executor.spin_until_future_complete(future, timeout_sec=self.timeout_s)
        finally:
            executor.remove_node(self._node)
            executor.shutdown()
        if not future.done() or future.result() is None:
            raise ParameterError(f"node {self.target} did not answer {what} within "
                                 f"{self.timeout_s:g} s")
        return future.result()

    def list(self) -> list[str]:
        """Names of every parameter of the node, sorted."""
        result = self._wait(self._client.list_parameters(), "list_parameters")
        return sorted(result.result.names)

    def get(self, names: Sequence[str]) -> dict:
        """{name: Python value} of the given parameters; ParameterError for an unknown one."""
        from rcl_interfaces.msg import ParameterType
        from rclpy.parameter import parameter_value_to_python

        result = self._wait(self._client.get_parameters(list(names)), "get_parameters")
        if len(result.values) != len(names):  # rclpy answers nothing when any name is unknown
            missing = sorted(set(names) - set(self.list())) or list(names)
            raise ParameterError(f"node {self.target} has no parameter "
                                 f"{', '.join(repr(n) for n in missing)}")
        values = {}
        for name, value in zip(names, result.values):
            if value.type == ParameterType.PARAMETER_NOT_SET:
                raise ParameterError(f"node {self.target} has no parameter {name!r}")
            values[name] = parameter_value_to_python(value)
        return values

    def get_all(self) -> dict:
        """{name: value} of every parameter of the node."""
        return self.get(self.list())

    def set(self, name: str, value_text: str) -> None:
        """Set `name` to the YAML-parsed `value_text`; ParameterError with the node's reason if refused."""
        from rcl_interfaces.msg import Parameter as ParameterMsg
        from rclpy.parameter import Parameter, get_parameter_value

        message = ParameterMsg(name=name, value=get_parameter_value(str(value_text)))
        parameter = Parameter.from_parameter_msg(message)
        result = self._wait(self._client.set_parameters([parameter]), "set_parameters")
        outcome = result.results[0]
        if not outcome.successful:
            raise ParameterError(f"node {self.target} refused {name} = {value_text}: "
                                 f"{outcome.reason or 'no reason given'}")


def run_param_command(args) -> int:
    """`pa10 param` (pa10_bringup.verbs.param): one request, printed; the exit status."""
    import rclpy

    context = rclpy.Context()
    rclpy.init(context=context, signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    node = rclpy.create_node("pa10_param_client", context=context,
                             start_parameter_services=False)
    try:
        client = ParameterClient(node, args.node, timeout_s=args.timeout)
        if args.param_command == "list":
            for name in client.list():
                print(f"  {name}")
        elif args.param_command == "get":
            value = client.get([args.name])[args.name]
            print(json.dumps(value) if not isinstance(value, str) else value)
        elif args.param_command == "set":
            client.set(args.name, args.value)
            print("Set parameter successful")
        else:
            print(yaml.safe_dump({client.target: {"ros__parameters": client.get_all()}},
                                 default_flow_style=False), end="")
        return 0
    except ParameterError as error:
        print(f"pa10 param: error: {error}", file=sys.stderr)
        return 1
    finally:
        node.destroy_node()
        rclpy.shutdown(context=context)
