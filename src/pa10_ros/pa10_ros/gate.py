"""``StartupGate``: a node's first messages held until their subscribers have matched.

A reliable DDS writer delivers a message only to the readers it has MATCHED when it writes it.
Graph discovery (what ``ros2 topic info`` shows, what ``Node.count_subscribers`` counts, what the
sim's start-up wait sees) and the writer's own match are separate events: the second can follow
the first by milliseconds. In a lockstep graph the platform side publishes its first samples
within a millisecond of t = 0 (the emulator ten of them at once), so a reader matched a moment
later misses them for good: the controller then answers those states with the safe command and
the recorder misses messages (the start-up race of the CI run of 2026-12-16: 11 of 751 IMU
samples lost to the controller).

The gate takes the node's ``startup_subscribers`` parameter (``TOPIC=COUNT`` entries, the graph
description's counts from the one topic table) and holds every message published on a gated
topic, in order, until each gated publisher's MATCHED subscription count
(``Publisher.get_subscription_count``, the writer's own view; in a composed process plus the
process's own subscriptions it delivers to in memory: ``pa10_ros.intra.matched_subscriptions``)
reaches its COUNT; then it sends
them and stays open for the rest of the run (a subscriber that leaves later never blocks the
node). An empty list (``ros2 run`` with the defaults) means no gate. A wall-clock timer checks the
counts every ``CHECK_PERIOD_S``; after ``OPEN_TIMEOUT_S`` the gate opens anyway with one warning
naming the topics still short of their subscribers.
"""
from __future__ import annotations

import copy
import time
from collections.abc import Sequence
from typing import Any

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.publisher import Publisher

from pa10_graph import STARTUP_GATE_TIMEOUT_S, parse_subscriber_counts

from .intra import matched_subscriptions

CHECK_PERIOD_S = 0.002   # how often a closed gate looks at the matched counts (wall)
OPEN_TIMEOUT_S = STARTUP_GATE_TIMEOUT_S  # a gate still closed after this long (wall) opens with a warning


class StartupGate:
    """See the module docstring. ``publish(publisher, msg)`` replaces ``publisher.publish(msg)``."""

    def __init__(self, node: Node, entries: Sequence[str], publishers: Sequence[Publisher]) -> None:
        """``entries``: TOPIC=COUNT with absolute topic names; ``publishers``: the node's publishers
        the entries may name. pa10_graph.SchemaError for a malformed entry or a topic the node does
        not publish."""
        by_topic = {p.topic_name: p for p in publishers}
        counts = parse_subscriber_counts(entries, known=tuple(by_topic))
        self._node = node
        self._required = [(by_topic[name], count) for name, count in counts if count > 0]
        self._held: list[tuple[Publisher, Any]] = []
        self._gated = {id(p) for p, _ in self._required}
        self.open = not self._required
        self._started_s = time.monotonic()
        self._timer = None
        if not self.open:
            self._timer = node.create_timer(CHECK_PERIOD_S, self._check, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def publish(self, publisher: Publisher, msg: Any) -> None:
        """Publish now, or hold a copy (nodes refill their message objects) until the gate opens."""
        if self.open or id(publisher) not in self._gated:
            publisher.publish(msg)
            return
        if self._matched():
            self._open()
            publisher.publish(msg)
            return
        self._held.append((publisher, copy.deepcopy(msg)))

    def short(self) -> list[str]:
        """The gated topics still short of their subscribers: 'TOPIC (matched/required)'."""
        return [f"{p.topic_name} ({matched_subscriptions(p)}/{count})" for p, count in self._required
                if matched_subscriptions(p) < count]

    def _matched(self) -> bool:
        return all(matched_subscriptions(p) >= count for p, count in self._required)

    def _check(self) -> None:
        if self.open:
            return
        if self._matched():
            self._open()
        elif time.monotonic() - self._started_s > OPEN_TIMEOUT_S:
            self._node.get_logger().warning(f"subscribers not matched within {OPEN_TIMEOUT_S:.0f} s: "
                                            f"{', '.join(self.short())}; publishing anyway")
            self._open()

    def _open(self) -> None:
        self.open = True
        held, self._held = self._held, []
        for publisher, msg in held:
            publisher.publish(msg)
        if self._timer is not None:
            self._node.destroy_timer(self._timer)
            self._timer = None
