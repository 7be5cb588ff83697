"""LeanExecutor: every message, timer, service and coroutine callback is served, in order, as by
rclpy's SingleThreadedExecutor (one rclpy context per test, cleaned up)."""
import time

import pytest
import rclpy
import rclpy.node
from rcl_interfaces.srv import GetParameters
from rclpy.parameter import Parameter
from std_msgs.msg import Int32

from pa10_ros import LeanExecutor, spin
from pa10_ros.executor import MAX_FIRST_PASSES

pytestmark = pytest.mark.timeout(60)


def pair(context):
    sender = rclpy.create_node("sender", context=context)
    receiver = rclpy.create_node("receiver", context=context)
    publisher = sender.create_publisher(Int32, "numbers", 1000)
    got = []
    receiver.create_subscription(Int32, "numbers", lambda m: got.append(m.data), 1000)
    return sender, receiver, publisher, got


def test_every_queued_message_is_delivered_in_order_and_drained_per_wake(context, spin_until):
    sender, receiver, publisher, got = pair(context)
    executor = LeanExecutor(context=context)
    executor.add_node(receiver)
    assert spin_until(executor, lambda: publisher.get_subscription_count() == 1)
    for i in range(200):
        publisher.publish(Int32(data=i))
    time.sleep(0.2)  # all 200 queued before the next wait
    assert spin_until(executor, lambda: len(got) == 200)
    assert got == list(range(200))
    assert executor.messages_taken >= 190  # the fast path took them (a stock pass may take a few)
    for node in (sender, receiver):
        node.destroy_node()


def test_a_stock_pass_that_ran_a_callback_does_not_call_for_another_at_once(context, spin_until):
    # a stream of messages, each spin_once finding one ready: the stock pass, which takes one of
    # them when it runs, must still come only once per housekeeping period
    sender, receiver, publisher, got = pair(context)
    sender.create_timer(0.001, lambda: publisher.publish(Int32(data=len(got))))
    executor = LeanExecutor(context=context, housekeeping_period_s=0.05)
    executor.add_node(receiver)
    executor.add_node(sender)
    assert spin_until(executor, lambda: len(got) > 0)
    passes, start = executor.housekeeping_passes, time.monotonic()
    while time.monotonic() - start < 0.5:
        executor.spin_once(timeout_sec=0.01)
    assert len(got) > 50
    assert executor.housekeeping_passes - passes <= 0.5 / 0.05 + 2
    for node in (sender, receiver):
        node.destroy_node()


class _LoopNode(rclpy.node.Node):
    serve_first = True  # as pa10_sim's and pa10_controller's nodes


def test_the_arm_loop_is_served_first_and_its_answer_taken_in_the_same_pass(context, spin_until):
    """serve_first nodes (sim, controller) before the others in one executor; a reply their
    callback publishes to another serve_first node is taken in the same spin_once; the passes are
    bounded, so a chain that never ends cannot starve the other nodes."""
    other = rclpy.create_node("platform_side", context=context)
    controller = _LoopNode("controller", context=context)
    sim = _LoopNode("sim", context=context)
    order: list[str] = []
    state_out = sim.create_publisher(Int32, "state", 1000)
    command_out = controller.create_publisher(Int32, "command", 1000)
    other.create_subscription(Int32, "state", lambda m: order.append(f"other {m.data}"), 1000)
    controller.create_subscription(Int32, "state", lambda m: (order.append(f"controller {m.data}"),
                                                              command_out.publish(m)), 1000)
    chain = {"on": False}

    def on_command(m):
        order.append(f"sim {m.data}")
        if chain["on"]:  # lockstep: the sim steps on the command and sends the next state at once
            state_out.publish(Int32(data=m.data + 1))

    sim.create_subscription(Int32, "command", on_command, 1000)
    # one stock pass (the first spin_once's), then none: a stock pass serves one ready callback in
    # the stock executor's own order, once per housekeeping period
    executor = LeanExecutor(context=context, housekeeping_period_s=60.0)
    for node in (other, controller, sim):  # the other node first in node order, as composed
        executor.add_node(node)
    assert spin_until(executor, lambda: state_out.get_subscription_count() == 2 and
                      command_out.get_subscription_count() == 1)
    executor.spin_once(timeout_sec=0.01)  # the first spin_once's stock pass, over with
    passes = executor.housekeeping_passes
    state_out.publish(Int32(data=0))
    time.sleep(0.1)
    executor.spin_once(timeout_sec=1.0)
    assert order == ["controller 0", "sim 0", "other 0"]
    order.clear()
    chain["on"] = True
    state_out.publish(Int32(data=10))
    time.sleep(0.1)
    executor.spin_once(timeout_sec=1.0)
    served = [entry for entry in order if not entry.startswith("other")]
    # MAX_FIRST_PASSES passes over the loop's subscriptions (in either node order: one served
    # pair fewer when the sim's comes first), then the other node, not starved
    assert served[:2] == ["controller 10", "sim 10"]
    assert 2 * MAX_FIRST_PASSES - 1 <= len(served) <= 2 * MAX_FIRST_PASSES
    assert order[:len(served)] == served and order[len(served)] == "other 10"
    assert executor.housekeeping_passes == passes
    for node in (other, controller, sim):
        node.destroy_node()


def test_timers_fire_at_their_period(context):
    node = rclpy.create_node("timed", context=context)
    ticks = []
    node.create_timer(0.01, lambda: ticks.append(time.monotonic()))
    executor = LeanExecutor(context=context)
    executor.add_node(node)
    start = time.monotonic()
    while time.monotonic() - start < 0.5:
        executor.spin_once(timeout_sec=0.1)
    assert 30 <= len(ticks) <= 51
    node.destroy_node()


def test_parameter_services_answer_while_spinning(context, spin_until):
    node = rclpy.create_node("served", context=context,
                             parameter_overrides=[Parameter("gain", value=2.5)],
                             automatically_declare_parameters_from_overrides=True)
    client_node = rclpy.create_node("asker", context=context)
    client = client_node.create_client(GetParameters, "/served/get_parameters")
    executor = LeanExecutor(context=context)
    executor.add_node(node)
    executor.add_node(client_node)
    assert spin_until(executor, client.service_is_ready)
    future = client.call_async(GetParameters.Request(names=["gain"]))
    assert spin_until(executor, future.done, limit_s=5.0)
    assert future.result().values[0].double_value == 2.5
    for n in (node, client_node):
        n.destroy_node()


def test_coroutine_callbacks_are_served_by_the_stock_path(context, spin_until):
    sender, receiver, publisher, _ = pair(context)
    got = []

    async def on_number(msg):
        got.append(msg.data)

    receiver.create_subscription(Int32, "numbers", on_number, 1000)
    executor = LeanExecutor(context=context)
    executor.add_node(receiver)
    assert spin_until(executor, lambda: publisher.get_subscription_count() == 2)
    for i in range(5):
        publisher.publish(Int32(data=i))
    assert spin_until(executor, lambda: len(got) == 5)
    assert got == list(range(5))
    for node in (sender, receiver):
        node.destroy_node()


def test_an_exception_in_a_callback_propagates_out_of_spin_once(context, spin_until):
    sender = rclpy.create_node("sender", context=context)
    receiver = rclpy.create_node("receiver", context=context)
    publisher = sender.create_publisher(Int32, "numbers", 10)

    def fail(msg):
        raise RuntimeError(f"bad number {msg.data}")

    receiver.create_subscription(Int32, "numbers", fail, 10)
    executor = LeanExecutor(context=context)
    executor.add_node(receiver)
    assert spin_until(executor, lambda: publisher.get_subscription_count() == 1)
    publisher.publish(Int32(data=7))
    with pytest.raises(RuntimeError, match="bad number 7"):
        for _ in range(100):
            executor.spin_once(timeout_sec=0.05)
    for node in (sender, receiver):
        node.destroy_node()


def test_spin_returns_when_the_context_shuts_down():
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node("stopper", context=context)
    node.create_timer(0.05, lambda: rclpy.shutdown(context=context))
    spin(node)  # returns: the timer shut the context down
    assert not context.ok()
    node.destroy_node()


def test_a_non_positive_housekeeping_period_is_refused(context):
    with pytest.raises(ValueError, match="housekeeping_period_s"):
        LeanExecutor(context=context, housekeeping_period_s=0.0)
