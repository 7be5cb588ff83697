"""Bad bags are refused with a BagError naming the bag and the problem."""
import os

import numpy as np
import pytest
from mcap.reader import make_reader

from pa10_bags import BagError, BagWriter, read_bag, schema

pytestmark = pytest.mark.parallel

NAMES = ("S1", "S2", "E1", "E2", "W1", "W2")


def write_bag(path, n=400, stamps_ns=None):
    stamps_ns = [k * 2_000_000 for k in range(n)] if stamps_ns is None else stamps_ns
    # small chunks: the file has many of them, so damage can hit one in the middle
    with BagWriter(path, chunk_size=4096) as bag:
        for k, ns in enumerate(stamps_ns):
            bag.write_message("/pa10/joint_states", schema.joint_state(
                ns, NAMES, np.full(6, float(k))), k)
    return path


def mcap_file(path):
    return next(path.glob("*.mcap"))


def test_missing_directory_and_not_a_directory(tmp_path):
    with pytest.raises(BagError, match=r"nowhere: no such file"):
        read_bag(tmp_path / "nowhere")
    (tmp_path / "file.mcap").write_bytes(b"x")
    with pytest.raises(BagError, match="not a bag directory"):
        read_bag(tmp_path / "file.mcap")


def test_missing_metadata_points_to_recover(tmp_path):
    path = write_bag(tmp_path / "bag")
    os.remove(path / "metadata.yaml")
    with pytest.raises(BagError, match=r"bag .*bag: no metadata.yaml; the recording was interrupted: "
                                       r"`pa10 bag recover"):
        read_bag(path)


def test_garbled_metadata(tmp_path):
    path = write_bag(tmp_path / "bag")
    (path / "metadata.yaml").write_text("just: text\n")
    with pytest.raises(BagError, match="metadata.yaml is not rosbag2 metadata"):
        read_bag(path)


def test_truncated_mcap_is_refused(tmp_path):
    path = write_bag(tmp_path / "bag")
    data = mcap_file(path).read_bytes()
    mcap_file(path).write_bytes(data[: len(data) // 2])
    with pytest.raises(BagError, match=r"bag .*bag: truncated or corrupt"):
        read_bag(path)


def test_corrupt_chunk_is_refused(tmp_path):
    path = write_bag(tmp_path / "bag")
    with open(mcap_file(path), "rb") as stream:
        chunks = make_reader(stream).get_summary().chunk_indexes
    chunk = chunks[len(chunks) // 2]
    data = bytearray(mcap_file(path).read_bytes())
    end = chunk.chunk_start_offset + chunk.chunk_length
    data[end - 40:end - 8] = bytes(32)  # zero a stretch of the chunk's compressed messages
    mcap_file(path).write_bytes(bytes(data))
    with pytest.raises(BagError, match="truncated or corrupt"):
        read_bag(path)


def test_counts_disagreeing_with_metadata_are_refused(tmp_path):
    path = write_bag(tmp_path / "bag")
    text = (path / "metadata.yaml").read_text().replace("message_count: 400", "message_count: 500")
    (path / "metadata.yaml").write_text(text)
    with pytest.raises(BagError, match="lists 500 messages on /pa10/joint_states, the MCAP file holds 400"):
        read_bag(path)


def test_missing_topic_names_the_topics_present(tmp_path):
    bag = read_bag(write_bag(tmp_path / "bag"))
    with pytest.raises(BagError, match=r"missing topic /pa10/command \(topics with messages: "
                                       r"/pa10/joint_states\)"):
        bag.joint_states("/pa10/command")


def test_wrong_type_is_refused(tmp_path):
    bag = read_bag(write_bag(tmp_path / "bag"))
    with pytest.raises(BagError, match="has type sensor_msgs/msg/JointState, expected sensor_msgs/msg/Imu"):
        bag.imu("/pa10/joint_states")


def test_no_configuration(tmp_path):
    bag = read_bag(write_bag(tmp_path / "bag"))
    assert not bag.has_config
    with pytest.raises(BagError, match="no configuration"):
        _ = bag.config


def test_non_monotonic_stamps(tmp_path):
    stamps = [0, 2_000_000, 4_000_000, 3_000_000, 6_000_000]
    bag = read_bag(write_bag(tmp_path / "bag", stamps_ns=stamps))
    with pytest.raises(BagError, match=r"non-monotonic stamps on /pa10/joint_states: message 3 is "
                                       r"stamped 0.003000 s after 0.004000 s"):
        bag.joint_states("/pa10/joint_states")


def test_reading_only_topics_the_bag_lacks_reads_nothing(tmp_path):
    from pa10_bags import BagWriter, read_bag, schema

    with BagWriter(tmp_path / "bag") as bag:
        bag.write_message("/pa10/joint_states", schema.joint_state(0, ["S1"], [0.0], [0.0], [0.0]), 0, 0)
    only = read_bag(tmp_path / "bag", topics=["/base/imu"])   # used to fail as "truncated or corrupt"
    assert only.message_counts.get("/base/imu", 0) == 0
    assert read_bag(tmp_path / "bag").message_counts["/pa10/joint_states"] == 1
