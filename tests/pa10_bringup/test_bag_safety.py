"""Every --overwrite of the project goes through pa10_bags.remove_bag: nothing that is not ours is
deleted, a damaged bag is never overwritten, logs stay without --overwrite, and bad paths or a
full disk give one clear line and a non-zero exit, never a traceback (issue 14 items 2, 4, 5, 8)."""
import hashlib
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from pa10_bags import BagWriter, logs_dir, schema
from pa10_bringup.cli import main
from pa10_bringup.orchestrator import run_graph_experiment
from pa10_lab import ExperimentError
from pa10_lab.lab import ExperimentConfig

NAMES = ("S1", "S2", "E1", "E2", "W1", "W2")


def tree(path):
    return {str(p.relative_to(path)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(path.rglob("*")) if p.is_file()}


def write_bag(path, n=50):
    with BagWriter(path, chunk_size=2048) as bag:
        for k in range(n):
            bag.write_message("/pa10/joint_states", schema.joint_state(
                k * 2_000_000, NAMES, np.full(6, float(k))), k * 2_000_000)
    return path


def damaged_bag(path):
    write_bag(path)
    os.remove(path / "metadata.yaml")
    return path


def one_line_error(capsys):
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    return err


@pytest.mark.parametrize("make, message", [
    (lambda p: (p.mkdir(), (p / "thesis.tex").write_text("years of work")), "not a bag directory"),
    (lambda p: p.write_text("a file"), "it is a file"),
    (damaged_bag, "the bag is damaged"),
])
def test_experiment_overwrite_refuses_what_is_not_an_intact_bag(tmp_path, capsys, make, message):
    target = tmp_path / "target"
    make(target)
    before = tree(tmp_path)
    assert main(["experiment", "--bag", str(target), "--overwrite", "--duration", "0.1"]) == 2
    assert message in one_line_error(capsys)
    assert tree(tmp_path) == before


def test_experiment_overwrite_refuses_the_working_directory(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "notes.txt").write_text("mine")
    assert main(["experiment", "--bag", ".", "--overwrite", "--duration", "0.1"]) == 2
    one_line_error(capsys)
    assert (tmp_path / "notes.txt").read_text() == "mine"


def test_experiment_never_removes_logs_without_overwrite(tmp_path):
    bag = tmp_path / "run"
    logs = logs_dir(bag)
    logs.mkdir()
    (logs / "pa10_sim.log").write_text("the log of an earlier run")
    with pytest.raises(ExperimentError, match=r"run.logs exists; .*--overwrite"):
        run_graph_experiment(ExperimentConfig(duration_s=0.1), bag)
    assert (logs / "pa10_sim.log").read_text() == "the log of an earlier run"
    (logs / "my_notes.md").write_text("mine")
    with pytest.raises(ExperimentError, match="not a log directory"):
        run_graph_experiment(ExperimentConfig(duration_s=0.1), bag, overwrite=True)
    assert (logs / "my_notes.md").exists() and (logs / "pa10_sim.log").exists()


def test_experiment_unwritable_bag_path_is_one_line(tmp_path, capsys):
    (tmp_path / "a_file").write_text("x")
    assert main(["experiment", "--bag", str(tmp_path / "a_file" / "bag"), "--duration", "0.1"]) == 2
    assert "cannot create" in one_line_error(capsys)


CAMPAIGN = ["campaign", "--controllers", "PD", "--platforms", "zero", "--arms", "sine",
            "--duration", "0.1", "--no-progress", "--no-plots"]


def test_campaign_refuses_a_non_empty_out_without_overwrite(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / "results.csv").write_text("the results of an earlier campaign")
    assert main([*CAMPAIGN, "--out", str(out)]) == 2
    assert "is not empty" in one_line_error(capsys)
    assert (out / "results.csv").read_text() == "the results of an earlier campaign"
    (tmp_path / "a_file").write_text("x")
    assert main([*CAMPAIGN, "--out", str(tmp_path / "a_file")]) == 2
    assert "it is a file" in one_line_error(capsys)


def test_campaign_overwrite_never_replaces_a_damaged_or_foreign_bag(tmp_path, capsys):
    out = tmp_path / "out"
    name = ExperimentConfig(controller="PD", platform="zero", arm="sine", duration_s=0.1).name
    damaged_bag(out / "bags" / name)
    (out / "mine.txt").write_text("mine")
    before = tree(tmp_path)
    assert main([*CAMPAIGN, "--out", str(out), "--bags", "--overwrite"]) == 2
    assert "the bag is damaged" in one_line_error(capsys)
    assert tree(tmp_path) == before  # refused before any run


def test_campaign_overwrite_replaces_its_own_results_and_keeps_other_files(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / "results.csv").write_text("old")
    (out / "mine.txt").write_text("mine")
    assert main([*CAMPAIGN, "--out", str(out), "--bags", "--overwrite"]) == 0
    assert (out / "results.csv").read_text().startswith("controller,")
    assert (out / "mine.txt").read_text() == "mine"
    assert main([*CAMPAIGN, "--out", str(out), "--bags", "--overwrite"]) == 0  # its own bags: replaced


def test_bag_record_overwrite_refuses_a_damaged_bag(tmp_path, capsys):
    bag = damaged_bag(tmp_path / "bag")
    before = tree(tmp_path)
    assert main(["bag", "record", str(bag), "--overwrite", "--duration", "0.1"]) == 1
    assert "the bag is damaged" in one_line_error(capsys)
    assert tree(tmp_path) == before


def test_a_full_disk_in_the_recorder_is_named_in_its_log(tmp_path):
    """The recorder on a 64 kB tmpfs (root only; skipped elsewhere): exit 1 and one line with
    the cause (the launcher shows the log's tail: not just `recorder died`)."""
    small = tmp_path / "small"
    small.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(small)],
                      capture_output=True).returncode != 0:
        pytest.skip("cannot mount a tmpfs here (not root)")
    try:
        ready = tmp_path / "ready"
        recorder = subprocess.Popen(
            [sys.executable, "-m", "pa10_bringup.cli", "bag", "record", str(small / "bag"),
             "--topics", "/pa10/joint_states", "--ready-file", str(ready)],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            deadline = time.monotonic() + 60
            while not ready.exists():
                assert recorder.poll() is None, recorder.communicate()
                assert time.monotonic() < deadline
                time.sleep(0.05)
            assert json.loads(ready.read_text())["unmatched"] == []
            publish_joint_states(600)
        finally:
            recorder.send_signal(signal.SIGINT)
            out, err = recorder.communicate(timeout=60)
        assert recorder.returncode == 1, (out, err)
        lines = [line for line in err.splitlines() if line.startswith("pa10 bag: error")]
        assert len(lines) == 1 and "No space left on device (ENOSPC)" in lines[0], err
        assert "Traceback" not in err
    finally:
        subprocess.run(["umount", str(small)], check=True)


def publish_joint_states(n):
    import rclpy
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState

    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node("full_disk_publisher", context=context)
    try:
        publisher = node.create_publisher(JointState, "/pa10/joint_states", QoSProfile(
            history=HistoryPolicy.KEEP_LAST, depth=n, reliability=ReliabilityPolicy.RELIABLE))
        deadline = time.monotonic() + 30
        while publisher.get_subscription_count() < 1:
            assert time.monotonic() < deadline
            time.sleep(0.05)
        for k in range(n):  # ~600 B each with random efforts: far more than 64 kB
            msg = JointState(name=list(NAMES), position=list(np.random.rand(6)),
                             velocity=list(np.random.rand(6)), effort=list(np.random.rand(6)))
            msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(k * 2_000_000, 1_000_000_000)
            publisher.publish(msg)
            time.sleep(0.001)
        time.sleep(0.5)
    finally:
        node.destroy_node()
        rclpy.shutdown(context=context)


def test_demo_refuses_to_overwrite_a_damaged_bag_in_one_line(tmp_path, capsys):
    name = ExperimentConfig(controller="grv_frc_PD", arm="sine", platform="sin_r0p2", duration_s=0.1).name
    damaged_bag(tmp_path / name)
    before = tree(tmp_path)
    assert main(["demo", "--out", str(tmp_path), "--duration", "0.1"]) == 2
    assert "the bag is damaged" in one_line_error(capsys)
    assert tree(tmp_path) == before


def test_bag_record_unwritable_path_is_one_line(tmp_path, capsys):
    (tmp_path / "a_file").write_text("x")
    assert main(["bag", "record", str(tmp_path / "a_file" / "bag"), "--duration", "0.1"]) == 1
    assert "cannot create it" in one_line_error(capsys)
