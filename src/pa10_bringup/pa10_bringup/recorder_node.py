"""The recorder node (`pa10 bag record`): every topic of the graph, serialized, into a BagWriter.

Subscriptions are raw (the CDR bytes go to the bag untouched), reliable, keep_last with a deep
queue (data file: 1000 = 2 s at 500 Hz), so a recorder that falls behind for a moment drops
nothing. Each message is written with log_time = receive time (wall clock, ns since the epoch)
and publish_time = its header stamp (sim time) when it has one. Messages received are counted
per topic and reported at the end.

`record()` runs the node until SIGINT/SIGTERM, a message count or a wall duration, and ALWAYS
finalises the bag (MCAP summary and metadata.yaml) on the way out; a failed write (a full disk)
ends it with one BagError naming the cause (`pa10 bag record` prints it as one line, exit 1).

Without a configuration of its own (`config`), the recorder subscribes /experiment/config latched
(reliable, transient_local) and makes the first configuration received the bag's: what
`pa10 bag play` publishes, so that a replayed experiment recorded again still describes itself.
The ready and status files are written atomically (pa10_bags.write_text_atomically).
"""
from __future__ import annotations

import faulthandler
import importlib
import json
import signal
import sys
import threading
import time
from collections.abc import Mapping
from pathlib import Path

import rclpy
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from pa10_bags import (
    BagError,
    BagWriter,
    QosProfile,
    config_topic,
    graph_topics,
    load_settings,
    write_text_atomically,
)
from pa10_bags.schema import check_msgtype, deserialize, has_leading_stamp, leading_stamp_ns
from pa10_ros import LeanExecutor

# Infrastructure topics that `ros2 bag record -a` also leaves out by default.
_NOT_RECORDED = ("/rosout", "/parameter_events")


def message_class(msgtype: str):
    """The rclpy message class of "pkg/msg/Type" (BagError when its package is not installed)."""
    package, kind, name = msgtype.split("/")
    try:
        return getattr(importlib.import_module(f"{package}.{kind}"), name)
    except (ImportError, AttributeError):
        raise BagError(f"message type {msgtype} is not installed (no Python module {package}.{kind})"
                       ) from None


def _qos_from_rclpy(profile) -> QosProfile:
    """The bag's QosProfile of a publisher's rclpy QoS as discovery reports it: rmw's names
    of the policies (IntEnums with overlapping values, hence one table per policy). DDS
    discovery does not carry the history: it reads "unknown", depth 0, as rosbag2 records it."""
    def name(policy) -> str:
        return str(policy.name).lower()

    return QosProfile(history=name(HistoryPolicy(profile.history)), depth=int(profile.depth),
                      reliability=name(ReliabilityPolicy(profile.reliability)),
                      durability=name(DurabilityPolicy(profile.durability)))


class RecorderNode(Node):
    """Subscribes `topics` (name -> type; default: the graph contract) and writes them to `writer`.

    discover=True also subscribes every topic that appears later (except /rosout and
    /parameter_events), checked every `discovery_period_s`.
    """

    def __init__(self, writer: BagWriter, topics: Mapping[str, str] | None = None, *,
                 discover: bool = False, discovery_period_s: float = 0.5,
                 config_from_topic: bool = True, **node_kwargs):
        super().__init__("pa10_recorder", **node_kwargs)
        self._writer = writer
        depth = int(load_settings()["recorder"]["queue_depth"])
        self._qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                               reliability=ReliabilityPolicy.RELIABLE,
                               durability=DurabilityPolicy.VOLATILE)
        self.received: dict[str, int] = {}
        self._recorded = {}
        self._unregistered: dict[str, str] = {}  # topic -> type: subscribed, not yet in the bag
        self._latched = set(load_settings()["recorder"].get("latched_topics", ()))
        wanted = dict(graph_topics() if topics is None else topics)
        for topic, msgtype in wanted.items():
            if topic != config_topic():
                self.subscribe(topic, msgtype)
        if config_from_topic or config_topic() in wanted:
            self._subscribe_config()
        if discover:
            self.create_timer(discovery_period_s, self._discover)

    def subscribe(self, topic: str, msgtype: str) -> None:
        """Record `topic` of `msgtype` ("pkg/msg/Type") from now on."""
        if topic in self._recorded:
            return
        check_msgtype(msgtype)
        offered = self._offered(topic)
        if offered:
            self._writer.add_topic(topic, msgtype, offered)
        else:
            # As rosbag2 records a topic once it has publishers, with the QoS they offer: the
            # bag's topic is registered at its first message, when its publishers are known (a
            # latched /robot_description must replay transient_local), or when the bag closes.
            self._unregistered[topic] = msgtype
        # like rosbag2: match best-effort-only publishers (a reliable reader would get nothing)
        # and latched (transient_local-only) publishers
        qos = QoSProfile(history=self._qos.history, depth=self._qos.depth,
                         reliability=self._qos.reliability, durability=self._qos.durability)
        if offered and all(q.reliability == "best_effort" for q in offered):
            qos.reliability = ReliabilityPolicy.BEST_EFFORT
        if (offered and all(q.durability == "transient_local" for q in offered)) or topic in self._latched:
            qos.durability = DurabilityPolicy.TRANSIENT_LOCAL
        stamped = has_leading_stamp(msgtype)
        self.received[topic] = 0

        def on_message(data: bytes, topic=topic, stamped=stamped) -> None:
            log_time_ns = time.time_ns()
            if topic in self._unregistered:
                self._register(topic)
            self._writer.write(topic, data, log_time_ns,
                               leading_stamp_ns(data) if stamped else log_time_ns)
            self.received[topic] += 1

        self._recorded[topic] = self.create_subscription(
            message_class(msgtype), topic, on_message, qos, raw=True)

    def _offered(self, topic: str) -> list[QosProfile]:
        """The QoS that the publishers of `topic` known to the graph offer (none: [])."""
        return [_qos_from_rclpy(info.qos_profile) for info in self.get_publishers_info_by_topic(topic)]

    def _register(self, topic: str) -> None:
        msgtype = self._unregistered.pop(topic)
        self._writer.add_topic(topic, msgtype, self._offered(topic) or None)

    def finish(self) -> None:
        """Register in the bag every subscribed topic that received nothing (with the QoS of its
        publishers if there are any now, else the data file's default profile): the bag lists
        every topic it was asked for. Called before the bag is closed; nothing on a bag that is
        closed or cut short by a failed write (the error of that write stands)."""
        if not self._writer.writable:
            return
        for topic in list(self._unregistered):
            self._register(topic)

    def _subscribe_config(self) -> None:
        """The experiment's configuration, latched (transient_local) on the config topic by
        `pa10 bag play` (and any node that describes the experiment): the first one received
        becomes the bag's configuration (message + metadata custom_data); any later, different
        one is kept as a message on the topic, with a warning."""
        topic = config_topic()
        # the publishers keep one message (data file: config_qos); this queue is the recorder's
        # deep one, so that two configurations arriving at once are both recorded
        qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=self._qos.depth,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self._recorded[topic] = None  # not discovered again

        def on_config(data: bytes) -> None:
            log_time_ns = time.time_ns()
            self.received[topic] = self.received.get(topic, 0) + 1
            text = deserialize(data, "std_msgs/msg/String").data
            try:
                config = json.loads(text)
            except json.JSONDecodeError:
                config = None
            if self._writer.has_config:
                if config != self._writer.config:
                    self.get_logger().warning(f"a second, different configuration on {topic}: kept "
                                              "as a message; the bag's configuration is the first")
                    self._writer.write(topic, data, log_time_ns)
                return
            if not isinstance(config, dict):
                self.get_logger().warning(f"{topic}: not a JSON object, kept as a message only")
                self._writer.add_topic(topic, "std_msgs/msg/String")
                self._writer.write(topic, data, log_time_ns)
                return
            self._writer.write_config(config, log_time_ns)
            self.get_logger().info(f"configuration received on {topic}")

        self._recorded[topic] = self.create_subscription(
            message_class("std_msgs/msg/String"), topic, on_config, qos, raw=True)

    def _discover(self) -> None:
        for topic, types in self.get_topic_names_and_types():
            if topic in self._recorded or topic in _NOT_RECORDED or len(types) != 1:
                continue
            try:
                self.subscribe(topic, types[0])
            except BagError as error:
                self.get_logger().warning(f"not recording {topic}: {error}")

    def publisher_count(self, topic: str) -> int:
        """Publishers matched by the subscription of `topic` (0 if it is not recorded)."""
        subscription = self._recorded.get(topic)
        return 0 if subscription is None else subscription.get_publisher_count()

    @property
    def total_received(self) -> int:
        return sum(self.received.values())

    def stop_summary(self) -> str:
        return f"{self.total_received} messages recorded"


class ComposedRecorder:
    """The recorder inside a composed process (``pa10_composed``, `pa10 experiment --compose
    all`): the same RecorderNode on the process's executor, so that the graph's messages reach the
    bag in memory (pa10_ros.intra) instead of through DDS to a recorder process, where each one
    costs its publisher ~60 us more (bench/results/recorder_hop.md).

    It does what ``record()`` does for a recorder process, for the files of the same names: the
    bag opened (``path``, a new one) with the experiment's configuration (``config_json``) first;
    the ready file written as soon as its subscriptions exist (the nodes it records are built
    after it, in this process: nothing to wait for); ``close()`` finishes the bag and writes the
    status file (the counts received). Not rewritten during the run, as a recorder process does:
    the orchestrator reads it once this process has ended, and each write (an fsync) would fall on
    the arm loop's thread. Built before the process's
    other nodes, so that it hears their first messages; closed after them, whatever ended the
    process (``pa10_bringup.composed_node``)."""

    def __init__(self, path: str, config_json: str, ready_file: str, status_file: str) -> None:
        self.path, self.ready_file, self.status_file = path, ready_file, status_file
        self.writer: BagWriter | None = None
        self.node: RecorderNode | None = None
        try:
            self._config = json.loads(Path(config_json).read_text())
        except (OSError, json.JSONDecodeError) as error:
            raise ValueError(f"recorder: cannot read the configuration {config_json}: {error}") from None

    __name__ = "pa10_recorder"  # what a composed process's start-up refusal names it

    def __call__(self) -> RecorderNode:
        """Open the bag and construct the node (inside the process's rclpy context: the
        process's node factory); ValueError naming the bag if it cannot be written."""
        try:
            self.writer = BagWriter(self.path)
            self.writer.write_config(self._config, time.time_ns())
        except BagError as error:
            raise ValueError(str(error)) from None
        self.node = RecorderNode(self.writer, config_from_topic=False, use_global_arguments=False)
        write_text_atomically(self.ready_file, json.dumps({"bag": str(self.path), "unmatched": []}))
        return self.node

    def close(self) -> None:
        """Finish the bag (MCAP summary, metadata.yaml) and write the counts. Idempotent."""
        if self.writer is not None:
            if self.node is not None:
                self.node.finish()
            self.writer.close()
        if self.node is not None:
            write_text_atomically(self.status_file, json.dumps(self.node.received))


# [s] a DDS teardown longer than this dumps every thread's stack to stderr (the recorder's log).
TEARDOWN_REPORT_S = 10.0


def _watch_teardown() -> bool:
    """Should the DDS teardown hang, dump every thread's stack to the process's own stderr after
    TEARDOWN_REPORT_S (faulthandler's watchdog thread needs no GIL); False where there is no real
    stderr to write to (a captured or closed one), which must not replace the error being raised."""
    try:
        faulthandler.dump_traceback_later(TEARDOWN_REPORT_S, exit=False, file=sys.__stderr__)
    except (AttributeError, TypeError, ValueError, OSError):
        return False
    return True


def record(path, topics: Mapping[str, str] | None = None, *, config: Mapping | None = None,
           discover: bool = False, max_messages: int | None = None,
           duration_s: float | None = None, ready_file=None, overwrite: bool = False,
           stop_event: threading.Event | None = None, args=None,
           wait_for_publishers=(), publisher_timeout_s: float = 60.0, status_file=None,
           status_period_s: float = 0.25) -> dict:
    """Record into the bag directory `path` until a stop condition; returns the report dict.

    Stop conditions: SIGINT or SIGTERM (when called from the main thread), `stop_event` set,
    `max_messages` received in total, or `duration_s` of wall time. `config` (the experiment's
    configuration) is stored in the bag first. `ready_file` is created once every subscription
    exists and every topic of `wait_for_publishers` has a matched publisher (so that a launcher
    starts the clock source only when nothing it publishes can be missed), or after
    `publisher_timeout_s` with the missing topics named in the ready file. `status_file`, if
    given, is rewritten every `status_period_s` with the counts received so far (JSON), so a
    launcher can wait until the last messages of a run have arrived before stopping the recorder.
    """
    if max_messages is not None and max_messages <= 0:
        raise BagError(f"max_messages must be > 0, got {max_messages}")
    if duration_s is not None and not duration_s > 0:
        raise BagError(f"duration_s must be > 0 s, got {duration_s}")
    stop = stop_event or threading.Event()
    reason = {"stopped_by": "stop_event"}
    previous_handlers = {}
    if threading.current_thread() is threading.main_thread():
        def on_signal(signum, _frame):
            reason["stopped_by"] = signal.Signals(signum).name
            stop.set()
        for signum in (signal.SIGINT, signal.SIGTERM):
            previous_handlers[signum] = signal.signal(signum, on_signal)
    context = rclpy.Context()
    rclpy.init(args=args, context=context,
               signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    spin_timeout = float(load_settings()["recorder"]["spin_timeout_s"])
    batch_period = float(load_settings()["recorder"].get("batch_period_s", 0.0))
    node = executor = None
    try:
        with BagWriter(path, overwrite=overwrite) as writer:
            if config is not None:
                writer.write_config(config, time.time_ns())
            node = RecorderNode(writer, topics, discover=discover, context=context,
                                config_from_topic=config is None)
            executor = LeanExecutor(context=context)  # drains every queue per wake (pa10_ros.executor)
            executor.add_node(node)
            if ready_file is not None:
                waiting = set(wait_for_publishers)
                give_up = time.monotonic() + publisher_timeout_s
                while waiting and time.monotonic() < give_up and not stop.is_set():
                    executor.spin_once(timeout_sec=spin_timeout)
                    waiting = {t for t in waiting if node.publisher_count(t) == 0}
                # atomic: a launcher that sees the file reads all of it
                write_text_atomically(ready_file, json.dumps({"bag": str(path),
                                                              "unmatched": sorted(waiting)}))
            started = time.monotonic()
            next_status = started
            try:
                while not stop.is_set():
                    executor.spin_once(timeout_sec=spin_timeout)
                    if batch_period > 0.0:
                        stop.wait(batch_period)  # let several cycles' messages queue (data file)
                    if status_file is not None and time.monotonic() >= next_status:
                        write_text_atomically(status_file, json.dumps(node.received))
                        next_status = time.monotonic() + status_period_s
                    if max_messages is not None and node.total_received >= max_messages:
                        reason["stopped_by"] = "max_messages"
                        break
                    if duration_s is not None and time.monotonic() - started >= duration_s:
                        reason["stopped_by"] = "duration"
                        break
            finally:
                received = dict(node.received)
                node.finish()
        # Leaving the `with` wrote the bag whole (metadata.yaml) before any DDS teardown: nothing
        # runs a callback after the loop (one thread, no more spins), and a teardown that hangs
        # (seen once, 2026-12-17: a launch had to SIGKILL the recorder after its SIGINT) loses no message.
        return {"bag": str(path), **reason, "message_counts": received,
                "message_count": sum(received.values())}
    finally:
        watching = _watch_teardown()
        try:
            if executor is not None:
                executor.shutdown()
            if node is not None:
                node.destroy_node()
            if context.ok():
                rclpy.shutdown(context=context)
        finally:
            if watching:
                faulthandler.cancel_dump_traceback_later()
            for signum, handler in previous_handlers.items():
                signal.signal(signum, handler)
