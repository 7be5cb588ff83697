"""Suite-wide settings.

Tests that start DDS participants isolate themselves: one ROS_DOMAIN_ID per test run (derived
from the process id, so two runs on one machine do not hear each other) and discovery restricted
to this host. Set here, at import time, before any test module imports rclpy.

`isolated_pair`: a shared pair of whole-graph runs, two `pa10 experiment` processes started
together, one configuration and one seed, each isolated (a ROS domain of its own, the default):
the first a process per node, the second `--compose all` (one process). tests/pa10_bringup/
test_isolation checks that both pass in domains of their own; test_graph that they recorded
identical data (determinism across processes, domains and layouts) and uses the first as the
reference of the other composed layouts and the campaign; tests/ros2_cli/test_launch that `ros2
launch` of the README records the first one's messages. One pair serves all: a graph run costs
~8-15 s of start-up here, and two graphs of a process per node at once (18 processes on 2 cores)
were the suite's slowest fixture (52 s).
"""
from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

os.environ.setdefault("ROS_DOMAIN_ID", str(10 + os.getpid() % 90))
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")

# (imported after the environment above: neither imports rclpy, but a later import may)
from pa10_bags import read_bag
from pa10_lab.lab import ExperimentConfig


def pytest_configure(config: pytest.Config) -> None:
    # here, not in pytest.ini: `colcon test` runs a package's tests with its setup.cfg's settings
    config.addinivalue_line(
        "markers", "parallel: pure computation (no DDS participant, no process, no socket, no wall-clock timing): "
        "`make test` runs these on every core (pytest-xdist), then the others one at a time, as the graph and "
        "process tests measure timing and share the machine (tests/test_markers.py keeps the mark honest)")


# A test marked parallel may start no DDS participant (tests/test_markers.py checks its source):
# while it runs, the RMW implementation is one that does not exist, and rcl ends any process it
# starts that loads rclpy at once (exit 102, naming it), so a test that would start a node or a
# graph there fails loudly instead of sharing the machine with the others.
NO_DDS_RMW = "no_dds_in_a_parallel_test"


@pytest.fixture(autouse=True)
def _no_dds_in_a_parallel_test(request: pytest.FixtureRequest, monkeypatch: pytest.MonkeyPatch) -> None:
    if request.node.get_closest_marker("parallel") is not None:
        monkeypatch.setenv("RMW_IMPLEMENTATION", NO_DDS_RMW)


PAIR_CONFIG = ExperimentConfig(controller="grv_frc_PD_s_acc", arm="sine", platform="sin_r0p2", duration_s=1.5, seed=3)


@dataclass(frozen=True)
class GraphRun:
    """One `pa10 experiment` process of the pair: exit status, output, its bag and the counts."""

    returncode: int
    stdout: str
    stderr: str
    bag: Path

    @property
    def ok(self) -> bool:
        return self.returncode == 0 and "result: OK" in self.stdout

    @property
    def counts(self) -> dict[str, int]:
        return dict(read_bag(self.bag).message_counts)


@dataclass(frozen=True)
class Pair:
    config: ExperimentConfig
    runs: tuple[GraphRun, GraphRun]


@pytest.fixture(scope="session")
def isolated_pair(tmp_path_factory: pytest.TempPathFactory) -> Pair:
    out = tmp_path_factory.mktemp("pair")
    c = PAIR_CONFIG
    args = ["experiment", "--controller", c.controller, "--arm", c.arm, "--platform", c.platform,
            "--duration", str(c.duration_s), "--seed", str(c.seed)]
    layouts = {1: [], 2: ["--compose", "all"]}
    procs = [subprocess.Popen([sys.executable, "-m", "pa10_bringup.cli", *args, "--bag", str(out / f"run{i}"),
                               *layouts[i]], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for i in (1, 2)]
    outputs = [p.communicate(timeout=300) for p in procs]
    runs = tuple(GraphRun(p.returncode, o, e, out / f"run{i}") for i, (p, (o, e)) in enumerate(zip(procs, outputs), 1))
    assert len(runs) == 2
    return Pair(c, (runs[0], runs[1]))
