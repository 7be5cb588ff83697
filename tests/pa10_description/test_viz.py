"""The viz node's policy (pa10_description.viz.MarkerSchedule) and its message helpers."""
from __future__ import annotations

import pytest

from pa10_description import arm_markers
from pa10_description.viz import IDENTITY_POSE, Frame, MarkerSchedule

EVERY = 40_000_000  # 25 Hz
Q = (0.1, 0.2, 0.3, 0.4, 0.5, 0.6)
POSE = (0.0, 0.0, 0.1, 0.0, 0.0, 0.0, 1.0)


def test_only_stamps_on_the_marker_grid_are_drawn():
    schedule = MarkerSchedule(EVERY)
    assert schedule.wants(0) and schedule.wants(2 * EVERY)
    assert not schedule.wants(2_000_000) and not schedule.wants(EVERY + 2_000_000)


def test_a_state_and_its_motion_pair_by_stamp_in_either_order():
    schedule = MarkerSchedule(EVERY)
    assert schedule.on_state(0, Q) == []
    assert schedule.on_motion(0, POSE) == [Frame(0, Q, POSE)]
    assert schedule.on_motion(EVERY, POSE) == []
    assert schedule.on_state(EVERY, Q) == [Frame(EVERY, Q, POSE)]
    assert schedule.on_motion(2 * EVERY, POSE) == [] and schedule.on_state(3 * EVERY, Q) == []  # no partner yet


def test_a_fixed_base_draws_each_state_at_once_on_the_identity_pose():
    schedule = MarkerSchedule(EVERY, platform=False)
    assert schedule.on_state(0, Q) == [Frame(0, Q, IDENTITY_POSE)]
    assert schedule.on_motion(0, POSE) == []


def test_unpaired_messages_are_bounded_oldest_first():
    schedule = MarkerSchedule(EVERY, max_pending=2)
    for k in range(4):
        schedule.on_state(k * EVERY, Q)
    assert schedule.dropped == 2
    assert schedule.on_motion(0, POSE) == []          # dropped
    assert schedule.on_motion(3 * EVERY, POSE) == [Frame(3 * EVERY, Q, POSE)]


def test_bad_settings_are_refused():
    with pytest.raises(ValueError, match="every_ns"):
        MarkerSchedule(0)
    with pytest.raises(ValueError, match="max_pending"):
        MarkerSchedule(EVERY, max_pending=0)


def _marker_array_message(specs, stamp_ns):
    """The MarkerArray of the specs built field by field with rclpy's classes (the reference)."""
    from visualization_msgs.msg import Marker, MarkerArray

    array = MarkerArray()
    for spec in specs:
        marker = Marker()
        marker.header.stamp.sec, marker.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
        marker.header.frame_id, marker.ns, marker.id, marker.type = spec.frame_id, spec.ns, spec.id, spec.type
        marker.action = Marker.ADD
        p, o, s, c = marker.pose.position, marker.pose.orientation, marker.scale, marker.color
        p.x, p.y, p.z = spec.position
        o.x, o.y, o.z, o.w = spec.orientation
        s.x, s.y, s.z = spec.scale
        c.r, c.g, c.b, c.a = spec.color
        array.markers.append(marker)
    return array


def test_the_serialized_marker_array_is_the_message_of_the_specs_of_one_frame():
    from rclpy.serialization import deserialize_message, serialize_message
    from sensor_msgs.msg import JointState
    from visualization_msgs.msg import MarkerArray

    from pa10_description.viz_node import serialize_marker_array
    from pa10_graph.cdr import leading_stamp_ns

    for q, stamp_ns in ((Q, 1_234_000_000), ([x + 0.3 for x in Q], 1_274_000_000)):
        specs = arm_markers(q, POSE)
        data = serialize_marker_array(specs, stamp_ns)
        theirs = serialize_message(_marker_array_message(specs, stamp_ns))
        # what rclpy (and RViz) reads: the same message (colours float32 on both sides)
        assert deserialize_message(data, MarkerArray) == deserialize_message(theirs, MarkerArray)
        assert len(data) == len(theirs) and all(a == b for a, b in zip(data, theirs) if a)  # rclpy's bytes
        first = deserialize_message(data, MarkerArray).markers[0]
        assert first.header.frame_id == "world" and first.color.a == pytest.approx(specs[0].color[3])
    state = JointState()
    state.header.stamp.sec, state.header.stamp.nanosec = 3, 40_000_000
    assert leading_stamp_ns(serialize_message(state)) == 3_040_000_000


def test_the_marker_writer_gives_the_bytes_of_serialize_marker_array_frame_after_frame():
    from pa10_description.geometry import MarkerSpec
    from pa10_description.viz_node import MarkerArrayWriter, serialize_marker_array

    writer = MarkerArrayWriter()
    frames = [(arm_markers([x + 0.1 * k for x in Q], POSE), 1_234_000_000 + 40_000_000 * k) for k in range(4)]
    # a resized marker is written in place; another layout (a marker fewer, one recoloured)
    # rebuilds the template, then the first one again
    specs, stamp_ns = frames[0]
    resized = MarkerSpec(**{**specs[0].__dict__, "scale": (2.0, 2.0, 0.05)})
    recoloured = MarkerSpec(**{**specs[0].__dict__, "color": (1.0, 0.0, 0.0, 1.0)})
    frames += [([resized, *specs[1:]], 4_000_000_000), ([recoloured, *specs[1:-1]], 5_000_000_000), frames[1]]
    for specs, stamp_ns in frames:
        assert writer.serialize(specs, stamp_ns) == serialize_marker_array(specs, stamp_ns)


def test_the_viz_node_drops_bytes_that_are_no_stamped_message_and_goes_on():
    import rclpy
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState

    from pa10_description.viz_node import VizNode

    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        node = VizNode(context=context)
        for junk in (b"", b"\x00\x01\x00", b"\x00\x00" + bytes(20)):   # empty, cut, big-endian
            node._on_state(junk)
            node._on_motion(junk)
        state = JointState(name=["S1", "S2", "E1", "E2", "W1", "W2"], position=[0.0] * 6)
        node._on_state(serialize_message(state))   # a valid state after them is still taken:
        assert list(node.schedule._states) == [0]    # it waits for its platform pose
        assert node.published == 0 and node.schedule.dropped == 0
        node.destroy_node()
    finally:
        rclpy.shutdown(context=context)
