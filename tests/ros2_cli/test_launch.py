"""`ros2 launch pa10_bringup lab.launch.py|arm.launch.py`: the graph `pa10 experiment` runs, from the
same description (pa10_bringup.graph), ends by itself with exit status 0, every node exiting
cleanly, and records a complete bag, message for message the bag of `pa10 experiment` (the
`isolated_pair` of tests/conftest.py: the README launches its configuration and seed).

The launches are the README's own (`readme_run`, conftest.py: its steps run once per session and
test_readme checks that every node of them exited cleanly); the tests here check their bags."""
from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
import yaml
from ros2_cli_support import ReadmeRun

from pa10_bags import read_bag
from pa10_bags.schema import deserialize, leading_stamp_ns
from pa10_bringup.graph import expected_counts, lab_graph
from pa10_lab.config import CLOCK_EVERY, EMULATOR_LEAD_PERIODS
from pa10_lab.lab import ExperimentConfig, run_in_process
from pa10_metrics.run import analyze_run, run_data_from_bag

pytestmark = pytest.mark.timeout(600)

# the README's launches: lab.launch.py as written (bags/ros2_lab) and compose:=all (bags/ros2_composed),
# in the configuration of tests/conftest.py's isolated_pair (two `pa10 experiment` runs)
CONFIG = ExperimentConfig(controller="grv_frc_PD_s_acc", arm="sine", platform="sin_r0p2", duration_s=1.5, seed=3)
STAMPED = ("/pa10/joint_states", "/pa10/command", "/pa10/reference", "/pa10/gravity_estimate", "/base/imu",
           "/platform/motion", "/platform/state")
LEADING = ("/base/imu", "/platform/motion")  # the platform side leads the arm (the emulator's lead)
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
def launched(readme_run: ReadmeRun) -> Path:
    assert readme_run.returncode == 0, readme_run.output[-5000:]
    return readme_run.bags / "ros2_lab"


def test_lab_launch_ends_by_itself_with_status_0_and_a_complete_bag(launched: Path) -> None:
    assert_complete(launched, CONFIG)
    bag = read_bag(launched)
    assert bag.config["controller"] == CONFIG.controller and bag.config["seed"] == CONFIG.seed
    (description,) = list(bag.raw("/robot_description"))
    assert "<robot " in deserialize(description, "std_msgs/msg/String").data
    # the params files are those `pa10 experiment` writes, one per node
    logs = launched.parent / f"{launched.name}.logs"
    assert {p.name for p in logs.glob("*.params.yaml")} == {f"{n.name}.params.yaml" for n in lab_graph(CONFIG)}


def test_a_launch_run_records_what_pa10_experiment_records(launched: Path, isolated_pair: Any) -> None:
    assert isolated_pair.config == CONFIG
    experiment = isolated_pair.runs[0]
    assert experiment.ok, experiment.stdout + experiment.stderr
    ours, theirs = messages(launched), messages(experiment.bag)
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


def test_a_composed_launch_gives_the_numbers_of_the_campaign(readme_run: ReadmeRun) -> None:
    assert readme_run.returncode == 0, readme_run.output[-5000:]
    bag = readme_run.bags / "ros2_composed"
    composition = yaml.safe_load((readme_run.bags / "ros2_composed.logs" / "pa10_lab.composition.yaml").read_text())
    # one process, which records the bag itself (as `pa10 experiment --compose all`)
    assert Path(composition["recorder"]["bag"]).name == bag.name
    received = json.loads((readme_run.bags / "ros2_composed.logs" / "recorder.status.json").read_text())
    assert received["/pa10/joint_states"] == read_bag(bag).message_counts["/pa10/joint_states"]
    assert_complete(bag, CONFIG)
    graph, campaign = analyze_run(run_data_from_bag(bag)), analyze_run(run_in_process(CONFIG))
    for g, c in zip(graph, campaign):
        assert c.wmise == pytest.approx(g.wmise, rel=1e-9)


def test_the_arm_side_alone_on_a_fixed_base(readme_run: ReadmeRun) -> None:
    assert readme_run.returncode == 0, readme_run.output[-5000:]
    counts = read_bag(readme_run.bags / "ros2_arm").message_counts
    steps = round(1.0 / 0.002)
    assert counts["/pa10/joint_states"] == counts["/pa10/command"] == steps + 1
    assert counts.get("/platform/motion", 0) == 0 and counts.get("/base/imu", 0) == 0
    assert counts["/pa10/markers"] == steps // 20 + 1 and counts["/robot_description"] == 1
