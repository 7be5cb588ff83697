"""StartupGate: a node's first messages wait for their subscribers' match, then go out in order."""

import pytest
import rclpy
from std_msgs.msg import Int32

from pa10_graph import SchemaError
from pa10_ros import LeanExecutor, StartupGate

pytestmark = pytest.mark.timeout(60)


def test_messages_published_before_the_subscriber_matched_reach_it_in_order(context, spin_until):
    sender = rclpy.create_node("sender", context=context)
    publisher = sender.create_publisher(Int32, "/gated/numbers", 100)
    gate = StartupGate(sender, ["/gated/numbers=1"], [publisher])
    message = Int32()
    for value in range(5):   # one message object refilled, as the nodes do
        message.data = value
        gate.publish(publisher, message)
    assert not gate.open and gate.short() == ["/gated/numbers (0/1)"]
    receiver = rclpy.create_node("receiver", context=context)
    got = []
    receiver.create_subscription(Int32, "/gated/numbers", lambda m: got.append(m.data), 100)
    executor = LeanExecutor(context=context)
    executor.add_node(sender)
    executor.add_node(receiver)
    assert spin_until(executor, lambda: len(got) == 5), got
    assert got == [0, 1, 2, 3, 4] and gate.open
    message.data = 5
    gate.publish(publisher, message)   # open: straight through
    assert spin_until(executor, lambda: len(got) == 6)
    assert got[-1] == 5
    executor.shutdown()


def test_no_entries_means_no_gate_and_ungated_publishers_pass(context):
    node = rclpy.create_node("plain", context=context)
    gated = node.create_publisher(Int32, "/gated/a", 10)
    other = node.create_publisher(Int32, "/gated/b", 10)
    assert StartupGate(node, [], [gated]).open
    gate = StartupGate(node, ["/gated/a=1"], [gated, other])
    gate.publish(other, Int32(data=1))   # not gated: published, nothing held
    assert not gate.open and gate._held == []


@pytest.mark.parametrize(("entry", "message"), [("/gated/a", "is not TOPIC=COUNT"), ("=2", "is not TOPIC=COUNT"),
                                                ("/gated/a=-1", "is not TOPIC=COUNT"),
                                                ("/elsewhere=1", "this node publishes no '/elsewhere'")])
def test_a_bad_entry_is_refused_naming_the_parameter(context, entry, message):
    node = rclpy.create_node("bad", context=context)
    publisher = node.create_publisher(Int32, "/gated/a", 10)
    with pytest.raises(SchemaError, match=message) as error:
        StartupGate(node, [entry], [publisher])
    assert error.value.key == "startup_subscribers"
