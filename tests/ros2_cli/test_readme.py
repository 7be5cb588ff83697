"""Every step of the root README's "On a ROS 2 machine" section, run as written (one bash session,
from the repository root), with this run's ROS domain (tests/conftest.py)."""
from __future__ import annotations

import os
import re
import subprocess
from pathlib import Path

import pytest

from pa10_bags import read_bag
from pa10_lab.lab import ExperimentConfig

ROOT = Path(__file__).resolve().parents[2]
SHARED_CLI = ROOT.parent / "shared" / "ros2-cli"

pytestmark = pytest.mark.timeout(1200)


def readme_steps() -> str:
    """The first code block of the README's "On a ROS 2 machine" section."""
    text = (ROOT / "README.md").read_text()
    section = text.split("### On a ROS 2 machine", 1)[1]
    match = re.search(r"```\n(.*?)```", section, re.S)
    assert match, "README: no code block in the 'On a ROS 2 machine' section"
    return match.group(1)


def test_the_section_is_found_and_uses_the_launch_files():
    steps = readme_steps()
    assert "ros2 launch pa10_bringup lab.launch.py" in steps and ". .venv/setup.sh" in steps


def test_every_step_of_the_readme_runs_as_written(ros_env: dict[str, str]):
    lines = [line for line in readme_steps().splitlines() if line.strip() and not line.lstrip().startswith("#")]
    if not SHARED_CLI.is_dir():
        # a checkout without ../shared beside it (a git worktree elsewhere): the install step is
        # the one that cannot run as written; it is only needed where no ros2 is installed
        if not (ROOT / ".venv" / "bin" / "ros2").exists():
            pytest.skip(f"the README's steps use ../shared/ros2-cli, not here ({SHARED_CLI}), and .venv has no ros2")
        lines = [line for line in lines if "../shared/ros2-cli/install.sh" not in line]
    env = {k: v for k, v in os.environ.items() if k not in ("VIRTUAL_ENV", "AMENT_PREFIX_PATH")}
    env["ROS_DOMAIN_ID"] = ros_env["ROS_DOMAIN_ID"]
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    script = "set -euo pipefail\n" + "".join(f"echo '+ {line}'\n{line}\n" for line in lines)
    result = subprocess.run(["bash", "-c", script], cwd=ROOT, env=env, capture_output=True, text=True,
                            timeout=1100, check=False)
    output = result.stdout + result.stderr
    assert result.returncode == 0, output[-6000:]
    assert "Traceback" not in output, output[-6000:]
    config = ExperimentConfig(controller="grv_frc_PD_s_acc", platform="sin_r0p2", duration_s=3.0, seed=1)
    for name in ("ros2_lab", "ros2_arm"):
        counts = read_bag(ROOT / "bags" / name).message_counts
        assert counts["/pa10/joint_states"] == counts["/pa10/command"] == config.steps + 1, name
        assert counts["/robot_description"] == 1 and counts["/pa10/markers"] == config.steps // 20 + 1, name
    assert (ROOT / "bags" / "pa10.urdf").read_text().startswith("<?xml")
    assert (ROOT / "bags" / "ros2_lab.png").stat().st_size > 0


def test_docs_ros2_md_gives_the_same_steps():
    doc = (ROOT / "docs" / "ROS2.md").read_text().split("## On a ROS 2 machine", 1)[1]
    match = re.search(r"```\n(.*?)```", doc, re.S)
    assert match and match.group(1) == readme_steps(), "docs/ROS2.md and README.md differ in the ROS 2 steps"
