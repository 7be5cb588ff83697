"""Foxglove reads our bags: every message of every topic decodes whole with Foxglove's own
libraries (tools/foxglove/check_bag.mjs: @mcap/core, @mcap/support, @foxglove/rosmsg,
@foxglove/rosmsg2-serialization), to the same values as our reader, and the markers carry what
Foxglove's 3D panel draws. Both writers: the recorder of a graph run and the campaign's bags.

Needs Node.js and the tool's packages (`make foxglove`: npm ci, versions pinned in
tools/foxglove/package-lock.json; `.ci/run` does it): skipped, saying which is missing, without.
"""
from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from pa10_bags import config_topic, read_bag
from pa10_graph import TOPICS
from pa10_lab.lab import ExperimentConfig, run_in_process
from pa10_metrics.run import write_run_bag

TOOL = Path(__file__).resolve().parents[2] / "tools" / "foxglove"
NODE = shutil.which("node")


def _missing() -> str | None:
    if NODE is None:
        return "node (Node.js) is not on PATH: the Foxglove check runs Foxglove's JavaScript libraries"
    if not (TOOL / "node_modules" / "@foxglove" / "rosmsg2-serialization").is_dir():
        return "tools/foxglove/node_modules is missing: `make foxglove` installs Foxglove's libraries (npm ci)"
    return None


pytestmark = pytest.mark.skipif(_missing() is not None, reason=_missing() or "")


def foxglove_check(bag: Path, *values: str) -> tuple[int, dict[str, Any], str]:
    args = [str(NODE), str(TOOL / "check_bag.mjs"), str(bag)]
    for topic in values:
        args += ["--values", topic]
    done = subprocess.run(args, capture_output=True, text=True, timeout=120)
    return done.returncode, (json.loads(done.stdout) if done.stdout else {}), done.stderr


def assert_foxglove_reads(bag: Path) -> dict[str, Any]:
    """Every topic of the bag decodes whole in Foxglove, with our reader's counts and the graph
    table's types; JointState values equal ours to the last bit. Returns Foxglove's topics."""
    rc, report, stderr = foxglove_check(bag, "/pa10/joint_states", "/pa10/reference")
    ours = read_bag(bag)
    assert rc == 0, (stderr, {t: e["first_error"] for t, e in report.get("topics", {}).items()})
    topics = report["topics"]
    assert {t: e["count"] for t, e in topics.items()} == dict(ours.message_counts)
    types = {t.name: t.type for t in TOPICS} | {config_topic(): "std_msgs/msg/String"}
    for topic, entry in topics.items():
        assert (entry["schema_encoding"], entry["message_encoding"]) == ("ros2msg", "cdr"), topic
        assert entry["schema"] == types[topic], topic
        assert entry["errors"] == entry["trailing_bytes"] == 0, (topic, entry["first_error"])
    for topic in ("/pa10/joint_states", "/pa10/reference"):
        series = ours.joint_states(topic)
        for field in ("position", "velocity"):
            np.testing.assert_array_equal(np.array(topics[topic]["values"][field]), getattr(series, field))
    return topics


def test_foxglove_decodes_a_graph_bag_and_draws_its_markers(isolated_pair):
    run = isolated_pair.runs[0]
    assert run.ok, run.stderr[-2000:]
    topics = assert_foxglove_reads(run.bag)
    markers = topics["/pa10/markers"]["summary"]
    assert markers["arrays"] == topics["/pa10/joint_states"]["count"] // 20 + 1
    assert markers["frame_ids"] == ["world"]          # the frame the README tells a Foxglove user to pick
    assert sorted(markers["types"]) == [1, 2, 3]      # CUBE (platform), SPHERE (joints), CYLINDER (links)
    assert markers["bad"] == []                       # finite poses, unit quaternions, sizes and colours shown
    urdf = topics["/robot_description"]["summary"]
    assert urdf["first_chars"].startswith("<?xml") and urdf["length"] > 1000


def test_foxglove_decodes_a_campaign_bag(tmp_path):
    config = ExperimentConfig(controller="PD", arm="sine", platform="sin_r0p2", duration_s=0.2, seed=1)
    write_run_bag(tmp_path / "run", run_in_process(config))
    topics = assert_foxglove_reads(tmp_path / "run")
    assert config_topic() in topics and "/base/imu" in topics


def test_a_payload_its_schema_does_not_describe_is_reported(tmp_path):
    """The check can fail: a JointState bag whose schema text is rewritten to Vector3Stamped's
    (same header, then three doubles) leaves the joint arrays as bytes after the message."""
    config = ExperimentConfig(controller="PD", arm="sine", platform="zero", duration_s=0.05, seed=1)
    bag = tmp_path / "run"
    write_run_bag(bag, run_in_process(config))
    from mcap.reader import make_reader
    from mcap.writer import Writer

    [source] = sorted(bag.glob("*.mcap"))
    damaged = tmp_path / "damaged.mcap"
    with source.open("rb") as f, damaged.open("wb") as out:
        reader, writer = make_reader(f), Writer(out)
        writer.start(profile="ros2", library="test")
        summary = reader.get_summary()
        assert summary is not None
        vector = next(s for s in summary.schemas.values() if s.name == "geometry_msgs/msg/Vector3Stamped")
        ids = {}
        for schema in summary.schemas.values():
            data = vector.data if schema.name == "sensor_msgs/msg/JointState" else schema.data
            ids[schema.id] = writer.register_schema(schema.name, schema.encoding, data)
        channels = {c.id: writer.register_channel(c.topic, c.message_encoding, ids[c.schema_id], c.metadata)
                    for c in summary.channels.values()}
        for _, channel, message in reader.iter_messages():
            writer.add_message(channels[channel.id], message.log_time, message.data, message.publish_time)
        writer.finish()
    rc, report, _ = foxglove_check(damaged)
    assert rc == 1 and report["broken_topics"] >= 1
    assert "bytes left after the message" in report["topics"]["/pa10/joint_states"]["first_error"]


def test_a_bag_cut_short_is_refused_and_its_recovered_copy_reads_whole(tmp_path):
    """A recorder killed mid-run leaves an MCAP without summary or index: refused in one line that
    names the way out; what `pa10 bag recover` writes from it, Foxglove reads whole."""
    config = ExperimentConfig(controller="PD", arm="sine", platform="sin_r0p2", duration_s=4.0, seed=2)  # chunks of 1 MiB: several
    bag = tmp_path / "cut"
    write_run_bag(bag, run_in_process(config))
    [mcap_file] = sorted(bag.glob("*.mcap"))
    data = mcap_file.read_bytes()
    mcap_file.write_bytes(data[: len(data) * 2 // 3])
    rc, _, stderr = foxglove_check(bag)
    assert rc == 2 and "pa10 bag recover" in stderr and stderr.count("\n") == 1, stderr
    done = subprocess.run([sys.executable, "-m", "pa10_bringup.cli", "bag", "recover", str(bag)],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stdout + done.stderr
    recovered = tmp_path / "cut.recovered"
    rc, report, stderr = foxglove_check(recovered)
    assert rc == 0, (stderr, report)
    assert 0 < report["topics"]["/pa10/joint_states"]["count"] <= config.steps + 1
    assert {t: e["count"] for t, e in report["topics"].items()} == dict(read_bag(recovered).message_counts)


def test_bad_input_is_one_line_and_exit_2(tmp_path):
    (tmp_path / "not.mcap").write_text("# not an MCAP file\n")
    for target, text in ((tmp_path / "absent", "no such file"), (tmp_path / "not.mcap", "not a readable indexed MCAP"),
                         (tmp_path, "not a readable indexed MCAP")):
        rc, _, stderr = foxglove_check(target)
        assert rc == 2 and text in stderr and stderr.count("\n") == 1, stderr
