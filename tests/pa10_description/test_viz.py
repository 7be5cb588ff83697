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


def test_a_marker_array_message_holds_the_specs_of_one_frame():
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState

    from pa10_description.viz_node import leading_stamp_ns, marker_array

    specs = arm_markers(Q, POSE)
    array = marker_array(specs, 1_234_000_000)
    assert [(m.id, m.type) for m in array.markers] == [(s.id, s.type) for s in specs]
    first = array.markers[0]
    assert first.header.frame_id == "world" and (first.header.stamp.sec, first.header.stamp.nanosec) == (1, 234_000_000)
    assert first.pose.position.z == pytest.approx(specs[0].position[2]) and first.color.a == specs[0].color[3]
    state = JointState()
    state.header.stamp.sec, state.header.stamp.nanosec = 3, 40_000_000
    assert leading_stamp_ns(serialize_message(state)) == 3_040_000_000


def test_a_refilled_marker_array_serializes_as_a_new_one():
    from rclpy.serialization import deserialize_message, serialize_message
    from visualization_msgs.msg import MarkerArray

    from pa10_description.viz_node import marker_array

    reused = marker_array(arm_markers(Q, POSE), 1_000_000_000)
    later_q = [q + 0.3 for q in Q]
    refilled = marker_array(arm_markers(later_q, POSE), 1_040_000_000, reused)
    assert refilled is reused
    # compared as what a reader gets: CDR's alignment padding is not zeroed, so the bytes of two
    # serializations of one message may differ there (seen in CI)
    fresh = marker_array(arm_markers(later_q, POSE), 1_040_000_000)
    assert deserialize_message(serialize_message(refilled), MarkerArray) == deserialize_message(
        serialize_message(fresh), MarkerArray)
