"""`ros2 launch pa10_bringup lab.launch.py|arm.launch.py`: the graph `pa10 experiment` runs, from the
same description (pa10_bringup.graph), ends by itself with exit status 0, every node exiting
cleanly, and records a complete bag, message for message the bag of `pa10 experiment`."""
from __future__ import annotations

import subprocess
from pathlib import Path

import pytest
from ros2_cli_support import TRACEBACK

from pa10_bags import read_bag
from pa10_bags.schema import deserialize, leading_stamp_ns
from pa10_bringup.graph import expected_counts, lab_graph
from pa10_bringup.orchestrator import run_graph_experiment
from pa10_lab.lab import CLOCK_EVERY, EMULATOR_LEAD_PERIODS, ExperimentConfig, run_in_process
from pa10_metrics.run import analyze_run, run_data_from_bag

pytestmark = pytest.mark.timeout(600)

CONFIG = ExperimentConfig(controller="grv_frc_PD_s_acc", arm="sine", platform="sin_r0p2", duration_s=3.0, seed=3)
ARGS = {"controller": CONFIG.controller, "arm": CONFIG.arm, "platform": CONFIG.platform,
        "duration": str(CONFIG.duration_s), "seed": str(CONFIG.seed)}
STAMPED = ("/pa10/joint_states", "/pa10/command", "/pa10/reference", "/pa10/gravity_estimate", "/base/imu",
           "/platform/motion", "/platform/state")
LEADING = ("/base/imu", "/platform/motion")  # the platform side leads the arm (the emulator's lead)
LAUNCH_TIMEOUT_S = 400.0


def ros2_launch(ros2: str, env: dict[str, str], launch_file: str, **arguments: str) -> subprocess.CompletedProcess:
    """`ros2 launch pa10_bringup LAUNCH_FILE name:=value ...` to its end (bounded)."""
    return subprocess.run([ros2, "launch", "pa10_bringup", launch_file, *(f"{k}:={v}" for k, v in arguments.items())],
                          env=env, capture_output=True, text=True, timeout=LAUNCH_TIMEOUT_S, check=False)


def assert_clean(result: subprocess.CompletedProcess) -> None:
    output = result.stdout + result.stderr
    assert result.returncode == 0, output[-5000:]
    assert not TRACEBACK.search(output), output[-5000:]
    assert "process has died" not in output, output[-5000:]
    started = output.count("process started with pid")
    assert started and output.count("process has finished cleanly") == started, output[-5000:]


def assert_complete(bag: Path, config: ExperimentConfig) -> None:
    counts = read_bag(bag).message_counts
    for topic, count in expected_counts(config).items():
        lead = EMULATOR_LEAD_PERIODS if topic in LEADING else 0
        assert counts.get(topic) == count + lead, f"{topic}: {counts.get(topic)} recorded, {count + lead} expected"
    assert counts["/clock"] == config.steps // CLOCK_EVERY + 1
    assert counts["/platform/state"] > 0


def messages(bag: Path) -> dict[str, object]:
    """Every recorded topic's messages: stamped topics by header stamp, the others in order."""
    data = read_bag(bag)
    out: dict[str, object] = {}
    for topic in data.message_counts:
        raw = list(data.raw(topic))
        out[topic] = {leading_stamp_ns(m): bytes(m) for m in raw} if topic in STAMPED else [bytes(m) for m in raw]
    return out


@pytest.fixture(scope="module")
def launched(ros2: str, ros_env: dict[str, str], tmp_path_factory: pytest.TempPathFactory) -> Path:
    bag = tmp_path_factory.mktemp("launch") / "lab"
    result = ros2_launch(ros2, ros_env, "lab.launch.py", **ARGS, bag=str(bag))
    assert_clean(result)
    return bag


def test_lab_launch_ends_by_itself_with_status_0_and_a_complete_bag(launched: Path) -> None:
    assert_complete(launched, CONFIG)
    bag = read_bag(launched)
    assert bag.config["controller"] == CONFIG.controller and bag.config["seed"] == CONFIG.seed
    (description,) = list(bag.raw("/robot_description"))
    assert "<robot " in deserialize(description, "std_msgs/msg/String").data
    # the params files are those `pa10 experiment` writes, one per node
    logs = launched.parent / f"{launched.name}.logs"
    assert {p.name for p in logs.glob("*.params.yaml")} == {f"{n.name}.params.yaml" for n in lab_graph(CONFIG)}


def test_a_launch_run_records_what_pa10_experiment_records(launched: Path, tmp_path: Path) -> None:
    outcome = run_graph_experiment(CONFIG, tmp_path / "experiment", log=lambda *_: None)
    assert outcome.ok, outcome.problems
    ours, theirs = messages(launched), messages(outcome.bag)
    assert set(ours) == set(theirs)
    end_ns = round(CONFIG.duration_s * 1e9)
    for topic in ours:
        if topic == "/experiment/config":
            continue
        mine, other = ours[topic], theirs[topic]
        if topic == "/platform/state":
            # the platform's readback of its cycle at the very end of the run (t = duration) reaches
            # the bridge over UDP while the graph shuts down: recorded or not by a race of the last
            # milliseconds; every readback before it must be the same
            assert isinstance(mine, dict) and isinstance(other, dict)
            mine = {k: v for k, v in mine.items() if k < end_ns}
            other = {k: v for k, v in other.items() if k < end_ns}
        assert mine == other, f"{topic} differs between ros2 launch and pa10 experiment"


def test_a_composed_launch_gives_the_numbers_of_the_campaign(ros2: str, ros_env: dict[str, str],
                                                             tmp_path: Path) -> None:
    config = ExperimentConfig(controller="grv_frc_PD_s_acc", arm="sine", platform="sin_r0p2", duration_s=1.5, seed=3)
    bag = tmp_path / "composed"
    result = ros2_launch(ros2, ros_env, "lab.launch.py", **{**ARGS, "duration": "1.5"}, compose="all", bag=str(bag))
    assert_clean(result)
    assert "pa10_lab" in result.stdout  # one process: pa10_composed
    assert_complete(bag, config)
    graph, campaign = analyze_run(run_data_from_bag(bag)), analyze_run(run_in_process(config))
    for g, c in zip(graph, campaign):
        assert c.wmise == pytest.approx(g.wmise, rel=1e-9)


def test_the_arm_side_alone_on_a_fixed_base(ros2: str, ros_env: dict[str, str], tmp_path: Path) -> None:
    bag = tmp_path / "arm"
    result = ros2_launch(ros2, ros_env, "arm.launch.py", controller="PD", arm="sine", duration="1.0",
                         compose="arm", bag=str(bag))
    assert_clean(result)
    counts = read_bag(bag).message_counts
    steps = round(1.0 / 0.002)
    assert counts["/pa10/joint_states"] == counts["/pa10/command"] == steps + 1
    assert counts.get("/platform/motion", 0) == 0 and counts.get("/base/imu", 0) == 0
    assert counts["/pa10/markers"] == steps // 20 + 1 and counts["/robot_description"] == 1
