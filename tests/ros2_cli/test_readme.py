"""Every step of the root README's "On a ROS 2 machine" section, run as written (one bash session,
from the repository root, with this run's ROS domain): the session fixture `readme_run` of
conftest.py runs them; test_launch.py checks the bags of their launches further."""
from __future__ import annotations

import re

import pytest
from ros2_cli_support import ROOT, TRACEBACK, ReadmeRun, readme_steps

from pa10_bags import read_bag
from pa10_lab.lab import ExperimentConfig

pytestmark = pytest.mark.timeout(1200)


def test_the_section_is_found_and_uses_the_launch_files():
    steps = readme_steps()
    assert "ros2 launch pa10_bringup lab.launch.py" in steps and ". .venv/setup.sh" in steps
    assert "arm.launch.py" in steps and "compose:=all" in steps


def test_every_step_of_the_readme_runs_as_written(readme_run: ReadmeRun):
    output = readme_run.output
    assert readme_run.returncode == 0, output[-6000:]
    assert not TRACEBACK.search(output), output[-6000:]
    # every node of the three launches exits 0: launch says "process has finished cleanly" of each
    started = re.findall(r"\[INFO\] \[([\w-]+)\]: process started with pid \[(\d+)\]", output)
    clean = set(re.findall(r"\[INFO\] \[([\w-]+)\]: process has finished cleanly \[pid (\d+)\]", output))
    unclean = [name for name, pid in started if (name, pid) not in clean]
    assert started and not unclean, "\n".join(
        [f"not finished cleanly: {unclean}"] + [line for line in output.splitlines()
                                                if any(name in line for name in unclean)][-40:])
    config = ExperimentConfig(controller="grv_frc_PD_s_acc", platform="sin_r0p2", duration_s=1.5, seed=3)
    for name in ("ros2_lab", "ros2_composed"):
        counts = read_bag(readme_run.bags / name).message_counts
        assert counts["/pa10/joint_states"] == counts["/pa10/command"] == config.steps + 1, name
        assert counts["/robot_description"] == 1 and counts["/pa10/markers"] == config.steps // 20 + 1, name
    assert (readme_run.bags / "pa10.urdf").read_text().startswith("<?xml")
    assert (readme_run.bags / "ros2_lab.png").stat().st_size > 0


def test_docs_ros2_md_gives_the_same_steps():
    doc = (ROOT / "docs" / "ROS2.md").read_text().split("## On a ROS 2 machine", 1)[1]
    match = re.search(r"```\n(.*?)```", doc, re.S)
    assert match and match.group(1) == readme_steps(), "docs/ROS2.md and README.md differ in the ROS 2 steps"
