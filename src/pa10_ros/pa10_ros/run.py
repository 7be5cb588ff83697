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

import signal
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from types import FrameType
from typing import Any

import rclpy
import yaml
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

from .executor import LeanExecutor

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_BAD_PARAMETERS = 2
# spin granularity of the run loop: how soon a node's ``finished`` is noticed (s)
SPIN_TIMEOUT_S = 0.1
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
    for flag, path in zip(tokens, tokens[1:]):
        if flag != "--params-file":
            continue
        try:
            document = yaml.safe_load(Path(path).read_text())
        except (OSError, yaml.YAMLError) as error:
            return f"cannot use params file {path}: {_one_line(error)}"
        if not isinstance(document, dict):
            return f"cannot use params file {path}: not a YAML mapping of node names"
    return None


def run_node(node_factory: Callable[[], Node], args: Sequence[str] | None = None, *,
             name: str | None = None) -> int:
    """Run one node to its end (module docstring); returns the exit status. ``name`` names the
    node in a start-up refusal (default: the factory's name)."""
    label = name or getattr(node_factory, "__name__", "node")
    received: list[int] = []

    def note(signum: int, _frame: FrameType | None) -> None:
        # rclpy's own handler (installed by rclpy.init, chaining to this one) shuts the context
        # down, which ends the spin with ExternalShutdownException; here only the reason is kept
        received.append(signum)

    previous = {sig: signal.signal(sig, note) for sig in _SIGNALS}
    node: Any = None
    stop_message = ""
    try:
        problem = _params_file_problem(sys.argv if args is None else args)
        if problem:
            print(f"{label}: {problem}", file=sys.stderr)
            return EXIT_BAD_PARAMETERS
        try:
            rclpy.init(args=list(args) if args is not None else None)
        except _RCL_ERRORS as error:
            print(f"{label}: bad ROS arguments or params file: {_one_line(error)}", file=sys.stderr)
            return EXIT_BAD_PARAMETERS
        executor = LeanExecutor()  # before the node: a signal from now on finds a whole executor
        try:
            node = node_factory()
        except _STARTUP_ERRORS as error:
            if received or not rclpy.ok():  # stopped while starting: not a configuration problem
                return EXIT_OK
            print(f"{label}: {_one_line(error)}", file=sys.stderr)
            return EXIT_FAILED if isinstance(error, OSError) else EXIT_BAD_PARAMETERS
        code, stop_message = _spin(executor, node, received)
        return code
    except KeyboardInterrupt:  # a signal before rclpy's handlers were in place
        return EXIT_OK
    finally:
        if node is not None:
            logger = node.get_logger()
            node.destroy_node()
            if stop_message:  # after destroy_node: nothing is published to /rosout any more
                logger.info(stop_message)
        rclpy.try_shutdown()
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def _spin(executor: LeanExecutor, node: Any, received: list[int]) -> tuple[int, str]:
    """Spin until the node finished or the context is shut down: (exit status, stop message)."""
    try:
        executor.add_node(node)
        while rclpy.ok() and not getattr(node, "finished", False):
            executor.spin_once(timeout_sec=SPIN_TIMEOUT_S)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:
        if not (received or not rclpy.ok()):
            raise  # a real failure of the node: its traceback is the information
        # the context went down under the executor (a signal between two calls): a stop
    if getattr(node, "finished", False) and not received:
        if hasattr(node, "before_exit"):
            node.before_exit()
        return int(getattr(node, "exit_code", EXIT_OK)), ""
    reason = ", ".join(_SIGNALS.get(s, str(s)) for s in dict.fromkeys(received)) or "external shutdown (launch)"
    summary = node.stop_summary() if hasattr(node, "stop_summary") else ""
    return EXIT_OK, f"stopped by {reason}" + (f"; {summary}" if summary else "")
