"""BagWriter -> read_bag round trips: rosbags decodes what we write, metadata.yaml matches."""
import json
import sysconfig
from pathlib import Path

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader

from pa10_bags import BagError, BagWriter, QosProfile, read_bag, schema
from pa10_bags.reader import _decode_joint_states_vectorised

pytestmark = pytest.mark.parallel

NAMES = ("S1", "S2", "E1", "E2", "W1", "W2")
CONFIG = {"controller": "PD", "platform": "zero", "arm": "sine", "seed": 3,
          "parameters": {"/pa10_controller": {"law": "PD"}}}


def write_small_bag(path, n=50, config=CONFIG):
    with BagWriter(path) as bag:
        if config is not None:
            bag.write_config(config, log_time_ns=0)
        for k in range(n):
            ns = k * 2_000_000
            bag.write_message("/pa10/joint_states", schema.joint_state(
                ns, NAMES, np.full(6, 0.1 * k), np.full(6, -k), np.arange(6.0) + k), ns + 7, ns)
            bag.write_message("/pa10/gravity_estimate",
                              schema.vector3_stamped(ns, (0.0, 0.1 * k, -9.81), "base"), ns + 9, ns)
    return Path(path)


def test_rosbags_decodes_what_we_write(tmp_path):
    path = write_small_bag(tmp_path / "run")
    with AnyReader([path]) as reader:
        decoded = [(c.topic, t, reader.deserialize(raw, c.msgtype))
                   for c, t, raw in reader.messages()]
    joint_states = [m for topic, _, m in decoded if topic == "/pa10/joint_states"]
    assert len(joint_states) == 50
    assert list(joint_states[7].name) == list(NAMES)
    np.testing.assert_array_equal(joint_states[7].effort, np.arange(6.0) + 7)
    assert joint_states[7].header.stamp.nanosec == 14_000_000
    log_times = [t for topic, t, _ in decoded if topic == "/pa10/joint_states"]
    assert log_times[:2] == [7, 2_000_007]  # log_time kept apart from the header stamp


def test_metadata_yaml_is_rosbag2_v9_and_matches_counts(tmp_path):
    path = write_small_bag(tmp_path / "run")
    info = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["version"] == 9 and info["storage_identifier"] == "mcap"
    assert info["relative_file_paths"] == ["run_0.mcap"] and (path / "run_0.mcap").exists()
    counts = {t["topic_metadata"]["name"]: t["message_count"] for t in info["topics_with_message_count"]}
    assert counts == {"/experiment/config": 1, "/pa10/joint_states": 50, "/pa10/gravity_estimate": 50}
    assert info["message_count"] == 101
    assert info["duration"]["nanoseconds"] == 49 * 2_000_000 + 9  # log times 0 .. 98 ms + 9 ns
    topic = next(t["topic_metadata"] for t in info["topics_with_message_count"]
                 if t["topic_metadata"]["name"] == "/pa10/joint_states")
    assert topic["offered_qos_profiles"][0]["reliability"] == "reliable"
    assert topic["type_description_hash"].startswith("RIHS01_")
    assert json.loads(info["custom_data"]["pa10.config"]) == CONFIG


def test_mcap_file_has_ros2_profile_schemas_and_summary(tmp_path):
    path = write_small_bag(tmp_path / "run")
    with open(path / "run_0.mcap", "rb") as stream:
        reader = make_reader(stream)
        header = reader.get_header()
        summary = reader.get_summary()
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
    assert header.profile == "ros2"
    assert summary is not None and summary.statistics.message_count == 101
    assert summary.chunk_indexes, "chunked, with an index"
    schema_js = next(s for s in summary.schemas.values() if s.name == "sensor_msgs/msg/JointState")
    text = schema_js.data.decode()
    assert schema_js.encoding == "ros2msg"
    assert text.startswith("std_msgs/Header header\n")
    assert "=" * 80 + "\nMSG: std_msgs/Header\n" in text
    assert "=" * 80 + "\nMSG: builtin_interfaces/Time\n" in text
    channel = next(c for c in summary.channels.values() if c.topic == "/pa10/joint_states")
    assert channel.message_encoding == "cdr"
    assert yaml.safe_load(channel.metadata["offered_qos_profiles"])[0]["depth"] == 10
    assert "rosbag2" in metadata and "serialized_metadata" in metadata["rosbag2"]


def test_type_hash_equals_the_installed_ros_definition():
    share = Path(sysconfig.get_paths()["data"]) / "share"
    for msgtype in ("sensor_msgs/msg/JointState", "sensor_msgs/msg/Imu",
                    "trajectory_msgs/msg/MultiDOFJointTrajectory", "rosgraph_msgs/msg/Clock"):
        package, _, name = msgtype.split("/")
        description = json.loads((share / package / "msg" / f"{name}.json").read_text())
        expected = next(h["hash_string"] for h in description["type_hashes"] if h["type_name"] == msgtype)
        assert schema.message_definition(msgtype)[1] == expected


def test_read_bag_typed_series_and_config(tmp_path):
    bag = read_bag(write_small_bag(tmp_path / "run"))
    assert bag.config == CONFIG
    assert bag.message_counts["/pa10/joint_states"] == 50
    js = bag.joint_states("/pa10/joint_states")
    assert js.names == NAMES and js.position.shape == (50, 6)
    np.testing.assert_allclose(js.stamp_s, np.arange(50) * 0.002)
    np.testing.assert_allclose(js.velocity[:, 0], -np.arange(50))
    g = bag.vector3_stamped("/pa10/gravity_estimate")
    assert g.frame_id == "base"
    np.testing.assert_allclose(g.vector[10], [0.0, 1.0, -9.81])


def test_vectorised_imu_and_vector3_decoding_equal_rosbags(tmp_path):
    with BagWriter(tmp_path / "imu") as bag:
        for k in range(30):
            ns = k * 2_000_000
            bag.write_message("/base/imu", schema.imu(
                ns, (0.1 * k, -0.2, 9.81 + k), (0.0, 0.01 * k, 0.0, 1.0),
                linear_acceleration_covariance=np.full(9, 1e-4)), ns)
            bag.write_message("/g", schema.vector3_stamped(ns, (k, -k, 9.81), "pa10_base_link"), ns)
    read = read_bag(tmp_path / "imu")
    imu, g = read.imu("/base/imu"), read.vector3_stamped("/g")
    for k, (raw_imu, raw_g) in enumerate(zip(read.raw("/base/imu"), read.raw("/g"))):
        msg = schema.deserialize(raw_imu, "sensor_msgs/msg/Imu")
        acc = msg.linear_acceleration
        np.testing.assert_array_equal(imu.linear_acceleration[k], [acc.x, acc.y, acc.z])
        q = msg.orientation
        np.testing.assert_array_equal(imu.orientation_xyzw[k], [q.x, q.y, q.z, q.w])
        v = schema.deserialize(raw_g, "geometry_msgs/msg/Vector3Stamped").vector
        np.testing.assert_array_equal(g.vector[k], [v.x, v.y, v.z])
    assert imu.frame_id == "platform" and g.frame_id == "pa10_base_link"
    np.testing.assert_array_equal(imu.stamp_ns, np.arange(30) * 2_000_000)


def test_vectorised_joint_state_decoding_equals_rosbags(tmp_path):
    bag = read_bag(write_small_bag(tmp_path / "run"))
    raws = bag.raw("/pa10/joint_states")
    fast = _decode_joint_states_vectorised("/pa10/joint_states", raws)
    assert fast is not None
    for k, raw in enumerate(raws):
        msg = schema.deserialize(raw, "sensor_msgs/msg/JointState")
        np.testing.assert_array_equal(fast.position[k], msg.position)
        np.testing.assert_array_equal(fast.effort[k], msg.effort)
        assert fast.stamp_ns[k] == msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec


def test_joint_states_of_varying_layout_fall_back_to_rosbags(tmp_path):
    with BagWriter(tmp_path / "ragged") as bag:
        bag.write_message("/pa10/reference", schema.joint_state(0, NAMES, np.zeros(6)), 0)
        bag.write_message("/pa10/reference", schema.joint_state(2_000_000, NAMES, np.ones(6), np.ones(6)), 1)
        bag.write_message("/pa10/joint_states", schema.joint_state(0, NAMES, np.zeros(6)), 0)
        bag.write_message("/pa10/joint_states", schema.joint_state(2_000_000, NAMES[:5], np.ones(5)), 1)
    read = read_bag(tmp_path / "ragged")
    with pytest.raises(BagError, match="velocity arrays are ragged"):
        read.joint_states("/pa10/reference")
    with pytest.raises(BagError, match="message 1 has joints"):
        read.joint_states("/pa10/joint_states")


def test_exception_inside_the_context_still_yields_a_valid_bag(tmp_path):
    path = tmp_path / "crashed"
    with pytest.raises(RuntimeError, match="controller crashed"):
        with BagWriter(path) as bag:
            bag.write_config(CONFIG, 0)
            for k in range(20):
                bag.write_message("/pa10/joint_states", schema.joint_state(
                    k * 2_000_000, NAMES, np.zeros(6)), k * 2_000_000)
            raise RuntimeError("controller crashed")
    read = read_bag(path)
    assert read.message_counts["/pa10/joint_states"] == 20
    assert read.config == CONFIG


def test_writer_refuses_bad_use(tmp_path):
    path = tmp_path / "bag"
    with BagWriter(path) as bag:
        with pytest.raises(BagError, match="absolute"):
            bag.add_topic("relative", "std_msgs/msg/String")
        with pytest.raises(BagError, match="unknown message type"):
            bag.add_topic("/x", "no_pkg/msg/Nothing")
        with pytest.raises(BagError, match="not registered"):
            bag.write("/y", b"\x00\x01\x00\x00", 0)
        bag.add_topic("/x", "std_msgs/msg/String")
        with pytest.raises(BagError, match="already has type"):
            bag.add_topic("/x", "std_msgs/msg/Bool")
        with pytest.raises(BagError, match="negative time"):
            bag.write_message("/x", schema.string("a"), -1)
        with pytest.raises(BagError, match="not JSON-serializable"):
            bag.write_config({"x": object()}, 0)
        bag.write_config({"x": 1}, 0)
        with pytest.raises(BagError, match="written already"):
            bag.write_config({"x": 2}, 0)
    with pytest.raises(BagError, match="is closed"):
        bag.write_message("/x", schema.string("late"), 0)
    with pytest.raises(BagError, match="exists already"):
        BagWriter(path)
    BagWriter(path, overwrite=True).close()  # replacing a bag is allowed
    (tmp_path / "notabag").mkdir()
    (tmp_path / "notabag" / "precious.txt").write_text("x")
    with pytest.raises(BagError, match="not a bag directory"):
        BagWriter(tmp_path / "notabag", overwrite=True)
    with pytest.raises(BagError, match="compression"):
        BagWriter(tmp_path / "c", compression="gzip")


def test_qos_profile_validation():
    with pytest.raises(BagError, match="reliability 'sometimes'"):
        QosProfile(reliability="sometimes")
    assert QosProfile.default().depth == 10


def test_builders_refuse_wrong_sizes():
    with pytest.raises(BagError, match="effort has 2 values for 6 names"):
        schema.joint_state(0, NAMES, np.zeros(6), (), (1.0, 2.0))
    with pytest.raises(BagError, match="vector must have 3 values"):
        schema.vector3_stamped(0, (1.0, 2.0))
    with pytest.raises(BagError, match="stamp must be >= 0"):
        schema.clock(-5)


def test_offered_qos_reads_back_what_was_recorded_in_every_metadata_form(tmp_path):
    latched = QosProfile(history="unknown", depth=0, reliability="reliable", durability="transient_local")
    with BagWriter(tmp_path / "bag") as writer:
        writer.add_topic("/robot_description", "std_msgs/msg/String", latched)
        writer.write_message("/robot_description", schema.string("<robot/>"), 1)
        writer.add_topic("/plain", "std_msgs/msg/String")
    bag = read_bag(tmp_path / "bag")
    assert bag.offered_qos("/robot_description") == [latched]
    assert bag.offered_qos("/plain") == [QosProfile.default()]
    assert bag.offered_qos("/not_in_the_bag") == []
    # bags before rosbag2 version 9 store the rmw numbers, some a YAML string
    meta = bag.metadata["topics_with_message_count"][0]["topic_metadata"]
    meta["offered_qos_profiles"] = yaml.safe_dump([{"history": 1, "depth": 5, "reliability": 2, "durability": 1}])
    assert bag.offered_qos(meta["name"]) == [QosProfile("keep_last", 5, "best_effort", "transient_local")]
    meta["offered_qos_profiles"] = [{"history": "keep_last", "depth": 1, "reliability": "sometimes"}]
    with pytest.raises(BagError, match="offered_qos_profiles are not QoS profiles.*sometimes"):
        bag.offered_qos(meta["name"])


@pytest.mark.parametrize(("offers", "expected"), [
    ((), ("reliable", "volatile")),
    ((("reliable", "volatile"),), ("reliable", "volatile")),
    ((("reliable", "transient_local"),), ("reliable", "transient_local")),
    ((("best_effort", "volatile"), ("best_effort", "transient_local")), ("best_effort", "volatile")),
    ((("reliable", "transient_local"), ("best_effort", "transient_local")), ("reliable", "transient_local")),
])
def test_a_topic_replays_with_the_policies_all_its_recorded_publishers_offered(offers, expected):
    profiles = [QosProfile(reliability=r, durability=d) for r, d in offers]
    assert schema.replay_policies(profiles) == expected
