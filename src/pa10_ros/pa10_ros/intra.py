"""Intra-process delivery: the messages between nodes of one composed process skip DDS.

Why: in a composed process (``run_nodes``) every 500 Hz message still went through Fast DDS to
the readers of its own process: the publish's local delivery, the reader's wake-up and the take,
60-160 us per message on these VMs (bench/results/graph.md), most of a 2 ms cycle. ROS 2's C++
composition (rclcpp's intra-process communication) hands such messages over in memory and
publishes to DDS only for readers outside the process; rclpy has no such path. This is it, for
the lab's composed processes:

- the process's participant does not match its own endpoints at all (Fast DDS's
  ``fastdds.ignore_local_endpoints``, set by the composed profile of ``pa10_ros.dds``): a local
  reader never receives a local writer's sample twice, and a writer's matched-reader count
  (``Publisher.get_subscription_count``) counts the readers of other processes only;
- every publish of the process goes through ``IntraProcess.publish`` (``install`` hooks
  ``Publisher.publish`` for the process: a node publishes from its constructor too, before any
  executor saw it): the message (its CDR bytes) is queued for each subscription of the
  executor's nodes of the same topic and type whose QoS DDS would match, then published to DDS
  only if a reader outside the process is matched (the recorder, ``ros2 topic echo``), as
  rclcpp does;
- the executor (``LeanExecutor``) serves the queue in publish order, the arm loop's
  subscriptions first (``serve_first``), a raw subscription with the bytes, any other with the
  message deserialized from them: a new object (the publishers refill theirs), one per publish,
  which that publish's non-raw subscriptions in the process share, as rclcpp hands its
  subscriptions one const message (the lab's callbacks read their messages, never write them).

Measured (bench/bench_intra.py, side by side with the DDS path): 1.16-1.24x less CPU in the
composed processes of ``--compose arm`` and ``all``, none for ``sides``, while every 500 Hz topic
had a reader in another process (the recorder) and each publish still went to DDS once. Since
`pa10 experiment --compose all` records in its own process, nothing goes to DDS there unless a
reader of another process (``ros2 topic echo``) is matched (bench/results/intra.md).

A latched (transient_local) publisher keeps its last ``depth`` messages for a local subscription
linked later, as DDS keeps them for a late reader. Readers and writers of other processes are
untouched: they discover and match this process's endpoints as before.
"""
from __future__ import annotations

from collections import deque
from collections.abc import Callable, Iterable
from typing import Any

from rclpy.publisher import Publisher
from rclpy.qos import DurabilityPolicy, QoSCompatibility, qos_check_compatible
from rclpy.serialization import deserialize_message, serialize_message
from rclpy.subscription import Subscription

# Messages served from the queue per executor pass at most: a lockstep chain (state, command,
# next state, ...) that never waits on DDS must still let timers, DDS and the services in.
MAX_SERVED_PER_PASS = 64


def _topic(entity: Any) -> str:
    return str(entity.topic_name)


def _compatible(publisher: Publisher, subscription: Subscription) -> bool:
    """DDS would match them: the same type and compatible QoS (a warning is still a match)."""
    if publisher.msg_type is not subscription.msg_type:
        return False
    compatibility, _reason = qos_check_compatible(publisher.qos_profile, subscription.qos_profile)
    return compatibility != QoSCompatibility.ERROR


class IntraProcess:
    """The in-memory links between the publishers and the subscriptions of one process's nodes.

    ``install()`` routes the process's publishes here; ``link(nodes)`` sets the subscriptions
    (the executor calls it whenever its nodes or their entities change); ``serve()`` calls the
    queued callbacks; ``pending`` says whether any wait; ``delivered`` counts those served.
    """

    def __init__(self) -> None:
        # (subscription, CDR bytes, the one message object of that publish for the non-raw ones)
        self._first: deque[tuple[Subscription, bytes, list[Any]]] = deque()
        self._others: deque[tuple[Subscription, bytes, list[Any]]] = deque()
        self._subscriptions: list[tuple[Subscription, bool]] = []  # (subscription, serve first)
        self._publishers: list[Publisher] = []  # of the linked nodes
        self._targets: dict[int, tuple[tuple[Subscription, ...], tuple[Subscription, ...]]] = {}
        self._latched: dict[int, tuple[Publisher, deque[bytes]]] = {}  # id(publisher) -> its last messages
        self._latched_served: set[tuple[int, int]] = set()  # (publisher, subscription) ids
        self.delivered = 0

    def install(self) -> None:
        """Route every ``Publisher.publish`` of this process through this object (one per process)."""
        global _active
        _active = self
        Publisher.publish = _publish  # type: ignore[method-assign,assignment]

    def uninstall(self) -> None:
        global _active
        if _active is self:
            _active = None

    @property
    def pending(self) -> bool:
        return bool(self._first) or bool(self._others)

    def link(self, nodes: Iterable[Any]) -> None:
        """The subscriptions of ``nodes`` are the ones served in memory from now on."""
        nodes = list(nodes)
        self._subscriptions = [(s, len(nodes) > 1 and bool(getattr(node, "serve_first", False)))
                               for node in nodes for s in node.subscriptions]
        self._publishers = [p for node in nodes for p in node.publishers]
        self._targets.clear()
        # what was queued for a subscription that is gone (its node removed) is dropped with it
        present = {id(s) for s, _ in self._subscriptions}
        for queue in (self._first, self._others):
            kept = [item for item in queue if id(item[0]) in present]
            queue.clear()
            queue.extend(kept)
        for publisher, history in self._latched.values():  # a late reader gets what DDS keeps
            first, others = self._targets_of(publisher)
            for subscription in (*first, *others):
                key = (id(publisher), id(subscription))
                if key in self._latched_served:
                    continue
                self._latched_served.add(key)
                if subscription.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL:
                    queue = self._first if subscription in first else self._others
                    queue.extend((subscription, data, [None]) for data in history)

    def subscription_count(self, publisher: Publisher) -> int:
        """The subscriptions of this process's linked nodes that ``publisher`` delivers to."""
        first, others = self._targets_of(publisher)
        return len(first) + len(others)

    def publisher_count(self, subscription: Subscription) -> int:
        """The publishers of this process's linked nodes that deliver to ``subscription``."""
        return sum(1 for p in self._publishers if _topic(p) == _topic(subscription) and _compatible(p, subscription))

    def _targets_of(self, publisher: Publisher) -> tuple[tuple[Subscription, ...], tuple[Subscription, ...]]:
        targets = self._targets.get(id(publisher))
        if targets is None:
            matched = [(s, first) for s, first in self._subscriptions
                       if _topic(s) == _topic(publisher) and _compatible(publisher, s)]
            targets = self._targets[id(publisher)] = (tuple(s for s, first in matched if first),
                                                      tuple(s for s, first in matched if not first))
        return targets

    def publish(self, publisher: Publisher, msg: Any) -> None:
        """Queue ``msg`` (a message or its CDR bytes) for the linked subscriptions; DDS only for
        readers of other processes."""
        first, others = self._targets_of(publisher)
        latched = publisher.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
        if first or others or latched:
            data = msg if isinstance(msg, bytes) else serialize_message(msg)
            if len(data) % 4:
                # what a raw reader gets through DDS: the payload padded with zeros to a multiple
                # of 4 bytes (RTPS aligns serialized data), so a recorder in the process writes
                # the bytes a recorder of another process would
                data = data + bytes(-len(data) % 4)
            shared: list[Any] = [None]
            for subscription in first:
                self._first.append((subscription, data, shared))
            for subscription in others:
                self._others.append((subscription, data, shared))
            if latched:
                entry = self._latched.get(id(publisher))
                if entry is None:
                    entry = self._latched[id(publisher)] = (
                        publisher, deque(maxlen=max(1, publisher.qos_profile.depth)))
                entry[1].append(data)
                self._latched_served.update((id(publisher), id(s)) for s in (*first, *others))
        # DDS: for the readers of other processes only; a latched message always (the writer's
        # history serves a reader that joins later, as the recorder may)
        if latched or publisher.get_subscription_count():
            _dds_publish(publisher, msg)

    def serve(self, limit: int = MAX_SERVED_PER_PASS) -> int:
        """Call the callbacks of up to ``limit`` queued messages, the arm loop's first; how many."""
        served = 0
        while served < limit and (self._first or self._others):
            subscription, data, shared = (self._first or self._others).popleft()
            served += 1
            if subscription.raw:
                message = data
            else:  # (every target of a publish has its type: _compatible)
                if shared[0] is None:
                    shared[0] = deserialize_message(data, subscription.msg_type)
                message = shared[0]
            if subscription._callback_type is Subscription.CallbackType.MessageOnly:
                subscription.callback(message)
            else:  # no DDS sample behind it: the fields a take would fill that exist here
                subscription.callback(message, {"source_timestamp": 0, "received_timestamp": 0})
        self.delivered += served
        return served


_dds_publish: Callable[[Publisher, Any], None] = Publisher.publish
_active: IntraProcess | None = None


def matched_subscriptions(publisher: Publisher) -> int:
    """The readers ``publisher`` delivers to, as DDS would count them in a process without
    intra-process delivery: the matched ones of other processes (``get_subscription_count``; the
    composed profile hides this process's own from DDS) plus this process's linked subscriptions.
    What a start-up wait counts (pa10_ros.StartupGate, the sim's wait for its subscribers)."""
    in_memory = _active.subscription_count(publisher) if _active is not None else 0
    return publisher.get_subscription_count() + in_memory


def matched_publishers(subscription: Subscription) -> int:
    """The publishers that deliver to ``subscription``, counted as ``matched_subscriptions``
    counts readers: those of other processes matched by DDS plus this process's linked ones."""
    in_memory = _active.publisher_count(subscription) if _active is not None else 0
    return subscription.get_publisher_count() + in_memory


def _publish(publisher: Publisher, msg: Any) -> None:
    """``Publisher.publish`` of a process with intra-process delivery (``IntraProcess.install``)."""
    if _active is None:
        _dds_publish(publisher, msg)
    else:
        _active.publish(publisher, msg)
