"""``LeanExecutor``: rclpy's single-threaded executor with a fast path for the graph's 500 Hz topics.

Why: every node of the lab answers a message each 2 ms cycle, and rclpy's ``SingleThreadedExecutor``
spends most of a node's CPU on itself, not on the callback: per ``spin_once`` it gathers every entity
of its nodes into a new wait set through Python context managers, creates a timeout ``Timer``, and
hands each ready callback over through a generator, a ``Task`` and a coroutine. Measured by
bench/bench_pa10_ros.py (one JointState per 2 ms into a node with three subscriptions, three
publishers and a timer): CPU per message with the stock executor, with this one, and with a bare
wait-and-take loop (the floor), side by side.

How: ``spin_once`` waits once on every subscription and timer of its nodes (plain, synchronous
callbacks) and on the executor's and nodes' guard conditions. Every message queued on a ready
subscription is then taken and its callback called directly, in queue order (the queue is drained,
not one message per wait); ready timers are called the same way. Everything else (services such as
the parameter services, clients, waitables such as the QoS event handlers, coroutine callbacks,
pending tasks) is left to one ``SingleThreadedExecutor.spin_once(0)`` pass every
``housekeeping_period_s`` of wall time (and at once when a node guard condition fires), so
``ros2 param`` answers within that period.

Nodes that close the arm loop (a class attribute ``serve_first = True``: the sim and the
controller) are served first when several nodes share the executor (composition): on every wake
their subscriptions are drained before any other node's, and again until none of them takes a
message, so a state the sim publishes is answered, and the controller's command reaches the sim,
in one pass, ahead of the platform side's callbacks (which run ahead of the arm, EMULATOR_LEAD
periods, and can wait). The passes are bounded (``MAX_FIRST_PASSES``): a lockstep chain of
state, command, next state cannot starve the others.

With ``intra_process=True`` (a composed process whose participant ignores its own endpoints:
``pa10_ros.intra``) the executor links its nodes' publishers to their local subscriptions whenever
its nodes or their entities change, and serves the in-memory queue after the DDS-ready entities
of every pass (at most ``intra.MAX_SERVED_PER_PASS`` messages, then a wait of zero).

Callbacks run in the spinning thread, one at a time (a single-threaded executor: callback groups
have nothing to arbitrate); an exception in a callback propagates out of ``spin_once`` as with
rclpy's executors. This module uses rclpy's wait-set binding and the executor's guard conditions
(``rclpy.impl.implementation_singleton``, ``Executor._guard``), as ``rclpy.wait_for_message`` does;
rclpy is pinned in constraints.txt and the behaviour is covered by tests/pa10_ros.
"""
from __future__ import annotations

import inspect
import time

from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.subscription import Subscription
from rclpy.utilities import timeout_sec_to_nsec

from .intra import IntraProcess

# Messages taken from one subscription per wait at most, so that one flooded topic cannot starve
# the others (and the services) forever.
MAX_TAKEN_PER_WAIT = 1000
# Passes over the serve-first subscriptions per wake, at most (each pass drains all of them).
MAX_FIRST_PASSES = 4


def _synchronous(entity) -> bool:
    return not inspect.iscoroutinefunction(entity.callback)


class _Entities:
    """What the fast path waits on for one set of nodes, and a wait set of that size (reused)."""

    def __init__(self, key, nodes, own_guards, context):
        self.key = key
        # the arm loop's nodes first (serve_first: the module docstring), the others in node order
        ordered = [node for node in nodes if getattr(node, "serve_first", False)]
        ordered += [node for node in nodes if node not in ordered]
        # (a node alone has nothing to go before, and no answer of another node to take)
        self.first = [s for node in ordered if getattr(node, "serve_first", False)
                      for s in node.subscriptions if _synchronous(s)] if len(nodes) > 1 else []
        self.subscriptions = [s for node in ordered for s in node.subscriptions if _synchronous(s)]
        self.timers = [t for node in nodes for t in node.timers if _synchronous(t)]
        self.guards = [g for node in nodes for g in node.guards]
        self.subscription_handles = [s.handle for s in self.subscriptions]
        self.timer_handles = [t.handle for t in self.timers]
        self.guard_handles = [g.handle for g in (*self.guards, *own_guards)]
        self.handles = [*self.subscription_handles, *self.timer_handles, *self.guard_handles, context.handle]
        with context.handle:
            self.wait_set = _rclpy.WaitSet(len(self.subscriptions), len(self.guard_handles), len(self.timers),
                                           0, 0, 0, context.handle)


class LeanExecutor(SingleThreadedExecutor):
    """A ``SingleThreadedExecutor`` whose ``spin_once`` serves subscriptions and timers directly.

    housekeeping_period_s: wall seconds between two passes of the stock executor over the
    entities the fast path does not wait on (QoS event handlers); > 0.
    intra_process: deliver the messages between its nodes in memory (``pa10_ros.intra``; only
    where the participant ignores its own endpoints, else every such message arrives twice).
    """

    def __init__(self, *, context=None, housekeeping_period_s: float = 0.05, intra_process: bool = False):
        super().__init__(context=context)  # first: its __del__ expects a whole executor
        if not housekeeping_period_s > 0.0:
            raise ValueError(f"housekeeping_period_s must be > 0 s, got {housekeeping_period_s!r}")
        self.housekeeping_period_s = float(housekeeping_period_s)
        self._next_housekeeping = 0.0
        self.messages_taken = 0  # by the fast path, for tests and diagnostics
        self.housekeeping_passes = 0  # stock passes, likewise
        self._plan: _Entities | None = None
        self.intra = IntraProcess() if intra_process else None
        if self.intra is not None:
            self.intra.install()

    def shutdown(self, timeout_sec: float | None = None) -> bool:
        if self.intra is not None:
            self.intra.uninstall()
        return super().shutdown(timeout_sec)

    def spin_once(self, timeout_sec: float | None = None) -> None:
        """Wait up to ``timeout_sec`` (None: forever) for work, then do all of it that is ready."""
        now = time.monotonic()
        if now >= self._next_housekeeping or self._pending_tasks():
            self._next_housekeeping = now + self.housekeeping_period_s
            self._stock_pass()
        if self._is_shutdown or not self._context.ok():
            return
        timeout_ns = 0 if self.intra is not None and self.intra.pending else timeout_sec_to_nsec(timeout_sec)
        until_housekeeping_ns = max(0, int((self._next_housekeeping - time.monotonic()) * 1e9))
        timeout_ns = until_housekeeping_ns if timeout_ns < 0 else min(timeout_ns, until_housekeeping_ns)
        self._wait_and_serve(timeout_ns)

    def _stock_pass(self) -> None:
        """One pass of the stock executor: QoS events, services, tasks, anything queued."""
        self.housekeeping_passes += 1
        super().spin_once(timeout_sec=0)
        # The stock executor drops its finished tasks only at its next wait: every callback it ran
        # (a message it took) leaves one behind. Dropped here, so that a finished task does not
        # look pending and call for another stock pass at once, which would take the next message
        # and leave another one: measured in a lockstep graph, a stock pass on every spin_once
        # (0.3 ms each) instead of one per housekeeping period.
        with self._tasks_lock:
            self._tasks = [entry for entry in self._tasks if not entry[0].done()]

    def _pending_tasks(self) -> bool:
        """A task (a coroutine callback, a service call's future, create_task) waits to run on."""
        return any(not entry[0].done() for entry in self._tasks)

    def _entities(self) -> _Entities:
        """The wait plan of the current nodes, rebuilt only when an entity was added or removed."""
        nodes = self.get_nodes()
        key = tuple((id(node), len(node._subscriptions), len(node._timers), len(node._services),
                     len(node._clients), len(node._guards), len(node._publishers)) for node in nodes)
        if self._plan is None or self._plan.key != key:
            self._plan = _Entities(key, nodes, (self._guard, self._sigint_gc), self._context)
            if self.intra is not None:
                self.intra.link(nodes)
        return self._plan

    def _wait_and_serve(self, timeout_ns: int) -> None:
        plan = self._entities()
        wait_set = plan.wait_set
        handles = plan.handles
        entered = 0
        try:
            for handle in handles:
                handle.__enter__()
                entered += 1
            wait_set.clear_entities()
            for handle in plan.subscription_handles:
                wait_set.add_subscription(handle)
            for handle in plan.timer_handles:
                wait_set.add_timer(handle)
            for handle in plan.guard_handles:
                wait_set.add_guard_condition(handle)
            wait_set.wait(timeout_ns)
            if self._is_shutdown:
                return
            if not self._context.ok():
                raise ExternalShutdownException()
            ready_timers = wait_set.get_ready_entities("timer")
            ready_subscriptions = wait_set.get_ready_entities("subscription")
            ready_guards = wait_set.get_ready_entities("guard_condition") if plan.guards else ()
        finally:
            for handle in handles[entered - 1::-1] if entered else ():
                handle.__exit__(None, None, None)
        hand_over = False
        for guard in plan.guards:
            if guard.handle.pointer in ready_guards:
                guard._executor_triggered = True  # as the stock executor marks it, to hand it over
                hand_over = True
        # Messages first: one that arrived before a timer fell due is in when the timer runs (a
        # real-time tick sees the answer that made its deadline).
        if ready_subscriptions:
            first = plan.first
            if first and any(sub.handle.pointer in ready_subscriptions for sub in first):
                # the arm loop until it has nothing left: the answer its callbacks published is
                # taken in the same pass (see the module docstring)
                for _ in range(MAX_FIRST_PASSES):
                    if not sum(self._drain(sub) for sub in first):
                        break
            for sub in plan.subscriptions[len(first):]:
                if sub.handle.pointer in ready_subscriptions:
                    self._drain(sub)
        if ready_timers:
            for timer in plan.timers:
                if timer.handle.pointer in ready_timers:
                    with timer.handle:
                        if not timer.handle.is_timer_ready():  # rcl quirk with cancelled timers
                            continue
                        timer.handle.call_timer()
                    timer.callback()
        if self.intra is not None and self.intra.pending:
            self.messages_taken += self.intra.serve()
        if hand_over:
            self._stock_pass()

    def _drain(self, sub) -> int:
        """Take and serve every message queued on ``sub`` (at most MAX_TAKEN_PER_WAIT); how many."""
        message_only = sub._callback_type is Subscription.CallbackType.MessageOnly
        count = 0
        for _ in range(MAX_TAKEN_PER_WAIT):
            with sub.handle:
                taken = sub.handle.take_message(sub.msg_type, sub.raw)
            if taken is None:
                return count
            count += 1
            self.messages_taken += 1
            if message_only:
                sub.callback(taken[0])
            else:
                sub.callback(*taken)
        return count


def spin(node, executor: LeanExecutor | None = None) -> None:
    """``rclpy.spin`` with a ``LeanExecutor``: serve ``node`` until its context shuts down."""
    executor = executor or LeanExecutor(context=node.context)
    executor.add_node(node)
    try:
        while executor.context.ok():
            executor.spin_once()
    finally:
        executor.remove_node(node)
