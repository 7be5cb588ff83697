"""``run_node``: the one ``main()`` of every node.

Constructs the node, spins it on a ``LeanExecutor`` until it is finished (a node with a true
``finished`` attribute, e.g. the sim at the end of its run; its ``exit_code`` is the status) or
stopped, and cleans up. Exit status:

- 0 on SIGINT (Ctrl-C), SIGTERM and ``ExternalShutdownException`` (``ros2 launch``'s shutdown), the
  reason logged at INFO;
- 2 for a bad params file or a bad parameter at start-up (``SchemaError``, rclpy's parameter
  exceptions, a refused value, a params file rcl cannot parse) and for a library refusing its
  configuration (a ``ValueError``, e.g. an unknown trajectory name): ONE line on stderr, no traceback;
- 1 when the node cannot start for lack of a resource (an ``OSError``, e.g. a UDP port taken): one
  line; otherwise the node's ``exit_code`` when it finished by itself.

A node may define ``before_exit()`` (called once it finished by itself, e.g. to wait until its
readers acknowledged the last messages) and ``stop_summary() -> str`` (appended to the log line).
"""
from __future__ import annotations

import gc
import itertools
import signal
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from types import FrameType
from typing import Any

import rclpy
import rclpy.logging
import yaml
from rclpy.duration import Duration
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

from pa10_graph import YAML_LOADER

from .dds import fast_dds, use_lab_profiles
from .executor import LeanExecutor

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_BAD_PARAMETERS = 2
# spin granularity of the run loop: how soon a node's ``finished`` is noticed (s)
SPIN_TIMEOUT_S = 0.1
# composition: after the finishing node, how long the others may drain their queues (s, wall)
SETTLE_QUIET_S = 0.3
SETTLE_TIMEOUT_S = 5.0
_SIGNALS: dict[int, str] = {int(signal.SIGINT): "SIGINT (Ctrl-C)", int(signal.SIGTERM): "SIGTERM"}


def _one_line(error: BaseException) -> str:
    return " ".join(str(error).split()) or type(error).__name__


def _rcl_errors() -> tuple[type[BaseException], ...]:
    try:
        from rclpy._rclpy_pybind11 import RCLError, RCLInvalidROSArgsError
        return (RCLError, RCLInvalidROSArgsError)
    except ImportError:  # pragma: no cover - rclpy layout changed
        return ()


_RCL_ERRORS = _rcl_errors()
_STARTUP_ERRORS: tuple[type[BaseException], ...] = (ParameterException, ValueError, OSError, *_RCL_ERRORS)


def _params_file_problem(args: Sequence[str]) -> str | None:
    """Why a ``--params-file`` among the ROS arguments cannot be used (missing, unreadable, not a
    YAML mapping), checked before rcl parses it (rcl logs its own multi-line error); None if fine."""
    tokens = list(args)
    for flag, path in itertools.pairwise(tokens):
        if flag != "--params-file":
            continue
        try:
            document = yaml.load(Path(path).read_text(), Loader=YAML_LOADER)
        except (OSError, yaml.YAMLError) as error:
            return f"cannot use params file {path}: {_one_line(error)}"
        if not isinstance(document, dict):
            return f"cannot use params file {path}: not a YAML mapping of node names"
    return None


def run_node(node_factory: Callable[[], Node], args: Sequence[str] | None = None, *,
             name: str | None = None) -> int:
    """Run one node to its end (module docstring); returns the exit status. ``name`` names the
    node in a start-up refusal (default: the factory's name)."""
    return run_nodes([node_factory], args, name=str(name or getattr(node_factory, "__name__", "node")))


def run_nodes(node_factories: Sequence[Callable[[], Node]], args: Sequence[str] | None = None, *,
              name: str = "nodes") -> int:
    """Run several nodes in this one process on ONE ``LeanExecutor`` (composition), constructed in
    order, until one of them is finished (its ``exit_code`` is the status; the others are then
    stopped) or a signal or an external shutdown stops them all; exit status and logging as for
    one node (module docstring)."""
    label = name
    received: list[int] = []

    def note(signum: int, _frame: FrameType | None) -> None:
        # rclpy's own handler (installed by rclpy.init, chaining to this one) shuts the context
        # down, which ends the spin with ExternalShutdownException; here only the reason is kept
        received.append(signum)

    previous = {sig: signal.signal(sig, note) for sig in _SIGNALS}
    nodes: list[Any] = []
    stop_messages: list[str] = []
    executor: LeanExecutor | None = None
    try:
        problem = _params_file_problem(sys.argv if args is None else args)
        if problem:
            print(f"{label}: {problem}", file=sys.stderr)
            return EXIT_BAD_PARAMETERS
        # before the first participant: Fast DDS reads its profiles then. Several nodes: their
        # messages to each other in memory, if this process's participant ignores its own
        # endpoints (the composed profile, pa10_ros.intra)
        composed = len(node_factories) > 1
        intra_process = use_lab_profiles(composed=composed) and composed and fast_dds()
        try:
            rclpy.init(args=list(args) if args is not None else None)
        except _RCL_ERRORS as error:
            print(f"{label}: bad ROS arguments or params file: {_one_line(error)}", file=sys.stderr)
            return EXIT_BAD_PARAMETERS
        executor = LeanExecutor(intra_process=intra_process)  # before the node: a signal from now on finds a whole executor
        for factory in node_factories:
            try:
                node = factory()
            except (KeyboardInterrupt, ExternalShutdownException):
                _stopped_while_starting(label, received)
                return EXIT_OK
            except _STARTUP_ERRORS as error:
                if received or not rclpy.ok():  # stopped while starting: not a configuration problem
                    _stopped_while_starting(label, received)
                    return EXIT_OK
                who = label if len(node_factories) == 1 else f"{label}: {getattr(factory, '__name__', 'node')}"
                print(f"{who}: {_one_line(error)}", file=sys.stderr)
                return EXIT_FAILED if isinstance(error, OSError) else EXIT_BAD_PARAMETERS
            nodes.append(node)
            executor.add_node(node)
        _freeze_startup_objects()
        code, stop_messages = _spin(executor, nodes, received)
        return code
    except KeyboardInterrupt:  # a signal before rclpy's handlers were in place
        return EXIT_OK
    finally:
        loggers = [node.get_logger() for node in nodes]
        for node in reversed(nodes):
            node.destroy_node()
        for logger, message in zip(loggers, stop_messages):
            if message:  # after destroy_node: nothing is published to /rosout any more
                logger.info(message)
        if executor is not None and executor.intra is not None and loggers:
            loggers[0].info(f"{label}: {executor.intra.delivered} messages delivered in memory "
                            "between its nodes (pa10_ros.intra)")
        rclpy.try_shutdown()
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def _reason(received: list[int]) -> str:
    return ", ".join(_SIGNALS.get(s, str(s)) for s in dict.fromkeys(received)) or "external shutdown (launch)"


def _stopped_while_starting(label: str, received: list[int]) -> None:
    """A stop before every node was built (a signal during a node's constructor) still says why,
    on the process's log, as a stop of a running node does."""
    rclpy.logging.get_logger(label).info(f"stopped by {_reason(received)} while starting")


def _settle(executor: LeanExecutor, others: list[Any], done: Any) -> None:
    """Composition: once ``done`` finished, let the other nodes of the process answer what is
    still queued for them (until nothing arrives for SETTLE_QUIET_S, at most SETTLE_TIMEOUT_S), then
    wait until their readers acknowledged everything they published: as separate processes
    they would have gone on running until stopped, so a recorder misses none of their messages."""
    try:
        executor.remove_node(done)
        deadline, quiet_since, taken = time.monotonic() + SETTLE_TIMEOUT_S, time.monotonic(), executor.messages_taken
        while rclpy.ok() and time.monotonic() < deadline and time.monotonic() - quiet_since < SETTLE_QUIET_S:
            executor.spin_once(timeout_sec=SETTLE_QUIET_S / 4)
            if executor.messages_taken != taken:
                quiet_since, taken = time.monotonic(), executor.messages_taken
        timeout = Duration(nanoseconds=int(SETTLE_TIMEOUT_S * 1e9))
        for node in others:
            for publisher in node.publishers:
                publisher.wait_for_all_acked(timeout)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass


def _freeze_startup_objects() -> None:
    """Put every object that exists before the first cycle (modules, the nodes, the plant's and
    the laws' tables) out of the cyclic garbage collector's reach (``gc.freeze``; cheap: no
    collection), so that a collection during the run walks only what the run allocated. Why: a
    full collection walks every tracked object; of the start-up heap (~140 000 objects: the
    lab's modules, before any node) it takes ~70 ms on the 2.0 GHz CI machine, 35 cycles of the
    2 ms loop lost at once in real time, and ~0 ms frozen. The collector's thresholds called none
    during 10 s and 40 s `--compose all` runs here (the three of a composed process fall in its
    imports), so this guards long runs, at no cost. Cycles the run itself creates are still
    collected; start-up objects that become garbage later stay (the process ends with the run)."""
    gc.freeze()


def _spin(executor: LeanExecutor, nodes: list[Any], received: list[int]) -> tuple[int, list[str]]:
    """Spin until a node finished or the context is shut down: (exit status, stop message per node)."""

    def finished() -> Any:
        return next((node for node in nodes if getattr(node, "finished", False)), None)

    try:
        while rclpy.ok() and finished() is None:
            executor.spin_once(timeout_sec=SPIN_TIMEOUT_S)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:
        if not (received or not rclpy.ok()):
            raise  # a real failure of the node: its traceback is the information
        # the context went down under the executor (a signal between two calls): a stop
    done = finished()
    if done is not None and not received:
        if hasattr(done, "before_exit"):
            done.before_exit()
        if len(nodes) > 1:
            _settle(executor, [node for node in nodes if node is not done], done)
        others = "" if len(nodes) == 1 else f"stopped: {done.get_name()} finished"
        return int(getattr(done, "exit_code", EXIT_OK)), [
            "" if node is done else others + (f"; {node.stop_summary()}" if hasattr(node, "stop_summary") else "")
            for node in nodes]
    reason = _reason(received)
    messages = []
    for node in nodes:
        summary = node.stop_summary() if hasattr(node, "stop_summary") else ""
        messages.append(f"stopped by {reason}" + (f"; {summary}" if summary else ""))
    return EXIT_OK, messages
