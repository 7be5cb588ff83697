"""`pa10 param` against a real node with parameters, over the standard parameter services."""
import threading

import pytest
import rclpy
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.executors import SingleThreadedExecutor

from pa10_bringup.cli import main
from pa10_bringup.param_client_node import ParameterClient, ParameterError


@pytest.fixture
def target_node():
    """A node /param_target with kp (double, refuses negatives), law (read-only string)."""
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node("param_target", context=context)

    def validate(parameters):
        for parameter in parameters:
            if parameter.name == "kp" and parameter.value < 0.0:
                return SetParametersResult(successful=False, reason="kp must be >= 0")
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(validate)
    node.declare_parameter("kp", 61.3, ParameterDescriptor(description="gain"))
    node.declare_parameter("law", "PD", ParameterDescriptor(read_only=True))
    node.declare_parameter("gains", [1.0, 2.0])
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    thread = threading.Thread(target=executor.spin, daemon=True)
    thread.start()
    yield node
    executor.shutdown()
    thread.join(timeout=10)
    node.destroy_node()
    rclpy.shutdown(context=context)


def test_list_get_set_through_the_cli(target_node, capsys):
    assert main(["param", "list", "/param_target"]) == 0
    listed = capsys.readouterr().out.split()
    assert {"kp", "law", "gains", "use_sim_time"} <= set(listed)
    assert main(["param", "get", "/param_target", "kp"]) == 0
    assert capsys.readouterr().out.strip() == "61.3"
    assert main(["param", "set", "/param_target", "kp", "80.5"]) == 0
    assert "Set parameter successful" in capsys.readouterr().out
    assert target_node.get_parameter("kp").value == 80.5
    assert main(["param", "set", "/param_target", "gains", "[3.0, 4.0]"]) == 0
    assert list(target_node.get_parameter("gains").value) == [3.0, 4.0]
    assert main(["param", "dump", "/param_target"]) == 0
    assert "kp: 80.5" in capsys.readouterr().out


def test_refusals_carry_the_node_reason(target_node, capsys):
    assert main(["param", "set", "/param_target", "kp", "-1.0"]) == 1
    assert "refused kp = -1.0: kp must be >= 0" in capsys.readouterr().err
    assert target_node.get_parameter("kp").value == 61.3
    assert main(["param", "set", "param_target", "law", "PID"]) == 1
    assert "read-only" in capsys.readouterr().err
    assert main(["param", "get", "/param_target", "nothing"]) == 1
    assert "has no parameter 'nothing'" in capsys.readouterr().err


def test_client_api_and_integer_value_refused_for_double(target_node):
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node("param_test_client", context=context)
    try:
        client = ParameterClient(node, "/param_target")
        assert client.get(["kp", "law"]) == {"kp": 61.3, "law": "PD"}
        # YAML "80" is an integer (as in ros2 param): the double parameter refuses it
        with pytest.raises(ParameterError, match="refused kp = 80: Wrong parameter type"):
            client.set("kp", "80")
        assert client.get_all()["gains"] == [1.0, 2.0]
    finally:
        node.destroy_node()
        rclpy.shutdown(context=context)


def test_node_that_does_not_answer(capsys):
    assert main(["param", "list", "/no_such_node", "--timeout", "0.5"]) == 1
    assert "node /no_such_node does not answer" in capsys.readouterr().err
