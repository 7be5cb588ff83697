"""Replay of a recorded platform motion from an MCAP rosbag2 bag (written here with rosbags)."""
import numpy as np
import pytest

from cuesim_bridge import CueSimError
from cuesim_bridge.replay import RecordedTrajectory, load_bag_trajectory

pytestmark = pytest.mark.parallel

SAMPLES = [(5.0 + 0.03 * k, np.array([0.001 * k, 0.0, -0.002 * k, 0.01 * k, -0.005 * k, 0.002 * k]))
           for k in range(20)]


@pytest.mark.parametrize("topic", ["/platform/state", "/platform/motion"])
def test_bag_round_trip(tmp_path, topic, bag_writer):
    bag = bag_writer(tmp_path / "bag", SAMPLES, topics=(topic,))
    trajectory = load_bag_trajectory(bag)
    np.testing.assert_allclose(trajectory.times_s, 0.03 * np.arange(20), atol=1e-9)
    np.testing.assert_allclose(trajectory.poses, [p for _, p in SAMPLES], atol=1e-12)
    pose, rate, acc = trajectory.sample(0.045)     # half way between samples 1 and 2
    np.testing.assert_allclose(pose, 1.5 * SAMPLES[1][1], atol=1e-12)
    np.testing.assert_allclose(rate, SAMPLES[1][1] / 0.03, atol=1e-9)
    assert not acc.any()
    np.testing.assert_allclose(trajectory.sample(100.0)[0], SAMPLES[-1][1], atol=1e-12)   # holds


def test_motion_is_preferred_and_topic_can_be_chosen(tmp_path, bag_writer):
    bag = bag_writer(tmp_path / "bag", SAMPLES, topics=("/platform/state", "/platform/motion"))
    assert load_bag_trajectory(bag).name.endswith("/platform/motion")
    assert load_bag_trajectory(bag, "/platform/state").name.endswith("/platform/state")


def test_bad_bags_raise(tmp_path, bag_writer):
    with pytest.raises(CueSimError, match="does not exist"):
        load_bag_trajectory(tmp_path / "missing")
    bag = bag_writer(tmp_path / "bag", SAMPLES, topics=("/platform/state",))
    with pytest.raises(CueSimError, match="no /platform/motion"):
        load_bag_trajectory(bag, "/platform/motion")
    with pytest.raises(CueSimError, match="replay topic"):
        load_bag_trajectory(bag, "/pa10/joint_states")
    (tmp_path / "junk").mkdir()
    (tmp_path / "junk" / "metadata.yaml").write_text("not: a bag\n")
    with pytest.raises(CueSimError, match="cannot read"):
        load_bag_trajectory(tmp_path / "junk")


def test_recorded_trajectory_validates():
    with pytest.raises(CueSimError, match="increasing"):
        RecordedTrajectory("x", [0.0, 0.0], np.zeros((2, 6)))
    with pytest.raises(CueSimError, match="finite"):
        RecordedTrajectory("x", [0.0, 1.0], [[0.0] * 6, [float("nan")] * 6])
    with pytest.raises(CueSimError, match="poses"):
        RecordedTrajectory("x", [0.0, 1.0], np.zeros((2, 5)))
