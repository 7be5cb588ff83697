"""`ros2 node|topic|param` on a small graph started with `ros2 run`: the simulated arm on a fixed
base (`pa10_sim_node`, platform false) and `pa10_controller_node`, namespace /pa10, lockstep."""
from __future__ import annotations

import re
import time
from collections.abc import Callable, Iterator

import pytest
from ros2_cli_support import GraphProbe, Ros2Process, run_discovering

pytestmark = pytest.mark.timeout(240)

SIM = "/pa10/pa10_sim"
CONTROLLER = "/pa10/pa10_controller"


@pytest.fixture(scope="module")
def small_graph(ros2: str, ros_env: dict[str, str],
                tmp_path_factory: pytest.TempPathFactory) -> Iterator[dict[str, Ros2Process]]:
    """One small graph for the module's tests (each only reads it or sets a law parameter): a
    graph costs several seconds of start-up here. The sim runs until it is stopped (duration 0)."""
    logs = tmp_path_factory.mktemp("small_graph")
    controller = Ros2Process(ros2, ros_env, ["run", "pa10_controllers", "pa10_controller_node",
                                             "--ros-args", "-r", "__ns:=/pa10", "-p", "controller:=PD"], logs, "controller")
    sim = Ros2Process(ros2, ros_env, ["run", "pa10_sim", "pa10_sim_node",
                                      "--ros-args", "-r", "__ns:=/pa10", "-p", "platform:=false"], logs, "sim")
    probe = GraphProbe()
    try:
        for name, process in ((CONTROLLER, controller), (SIM, sim)):
            assert probe.wait_for_node(name, 45.0, lambda p=process: p.running), (
                f"{name} did not appear:\n{process.output()[-3000:]}")
        yield {"sim": sim, "controller": controller}
    finally:
        probe.close()
        for process in (sim, controller):
            if process.running:
                process.interrupt(timeout=5.0)
            process.kill()


def test_node_and_topic_list(ros2: str, ros_env: dict[str, str], small_graph: dict[str, Ros2Process]) -> None:
    nodes = run_discovering(ros2, ros_env, "node", "list", until=lambda out: {SIM, CONTROLLER} <= set(out.split()))
    assert nodes.returncode == 0, nodes.stderr
    assert {SIM, CONTROLLER} <= set(nodes.stdout.split())
    expected = ("/pa10/joint_states [sensor_msgs/msg/JointState]", "/pa10/command [sensor_msgs/msg/JointState]")
    topics = run_discovering(ros2, ros_env, "topic", "list", "-t", until=lambda out: all(e in out for e in expected))
    assert topics.returncode == 0, topics.stderr
    assert all(e in topics.stdout for e in expected), topics.stdout


def test_topic_hz_of_the_joint_states(start: Callable[..., Ros2Process], small_graph: dict[str, Ros2Process]) -> None:
    hz = start("hz", "topic", "hz", "/pa10/joint_states")
    deadline = time.monotonic() + 40.0
    rates: list[float] = []
    while time.monotonic() < deadline and hz.running and len(rates) < 3:
        time.sleep(0.5)
        rates = [float(r) for r in re.findall(r"average rate: ([0-9.]+)", hz.output())]
    status = hz.interrupt(timeout=20.0)
    assert len(rates) >= 3, f"`ros2 topic hz` printed no rates:\n{hz.output()[-3000:]}"
    assert all(rate > 0.0 for rate in rates)  # lockstep runs as fast as the loop answers: no number
    assert status is not None
    assert small_graph["sim"].running and small_graph["controller"].running


def test_param_set_of_the_controller_accepted_and_refused(ros2: str, ros_env: dict[str, str],
                                                          small_graph: dict[str, Ros2Process]) -> None:
    def answered(out: str) -> bool:
        return "Node not found" not in out

    accepted = run_discovering(ros2, ros_env, "param", "set", CONTROLLER, "controller", "grv_PD", until=answered)
    assert accepted.returncode == 0, accepted.stderr
    assert "Set parameter successful" in accepted.stdout
    refused = run_discovering(ros2, ros_env, "param", "set", CONTROLLER, "controller", "NOT_A_LAW", until=answered)
    text = refused.stdout + refused.stderr
    assert "Setting parameter failed" in text, text
    assert "NOT_A_LAW" in text and "grv_PD" in text and "PD" in text  # the valid names are listed
    # range refusals of the schema and the law left untouched after a refusal: through the same
    # parameter callbacks in tests/pa10_controllers/test_node.py (each `ros2 param` call here costs
    # ~5 s of discovery, so the real tool is asked the two answers a user sees)
    assert small_graph["sim"].running and small_graph["controller"].running
