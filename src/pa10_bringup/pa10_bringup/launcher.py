"""A small process launcher: every node of the graph in its own OS process, stopped cleanly.

The `ros2 launch` tool is not installable from the package registries here, so `pa10 experiment`
starts the nodes itself, exactly as `ros2 run` would: the console-script entry point of each node,
with `--ros-args` for its namespace, name, parameters (a params file) and remappings.
"""
from __future__ import annotations

import functools
import os
import signal
import subprocess
import sys
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from cuesim_bridge.config import free_udp_ports as free_udp_ports  # re-exported: the launchers' ports

from .graph import GraphProcess, write_composition_file


def _die_with_the_launcher() -> None:
    """In the child, before exec: get SIGTERM when the launcher dies, even by SIGKILL (Linux), so
    no node outlives the experiment that started it."""
    try:
        import ctypes

        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass  # not Linux: the launcher's own stop_all still ends every node it started


def _child_setup(nice: int, fifo_priority: int) -> None:
    _die_with_the_launcher()
    if nice:
        os.nice(nice)  # raising niceness needs no privilege
    if fifo_priority:
        try:  # before the process starts its DDS threads: they inherit it
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(fifo_priority))
        except (PermissionError, AttributeError, OSError):
            pass  # not permitted here (no CAP_SYS_NICE / rtprio limit): the normal scheduler


def _runs_fifo(pid: int) -> bool:
    try:
        return os.sched_getscheduler(pid) == os.SCHED_FIFO
    except (OSError, AttributeError):
        return False


@dataclass
class NodeSpec:
    """One node process: ``entry_point`` is ``module:function`` of its console script."""

    name: str
    entry_point: str
    namespace: str = "/"
    parameters: dict = field(default_factory=dict)
    remappings: dict = field(default_factory=dict)
    extra_args: list = field(default_factory=list)  # plain arguments before --ros-args (non-ROS CLIs)
    ros: bool = True
    # Scheduling niceness added to the process: the launcher gives the processes off the control
    # loop's critical path (recorder, platform side) a lower priority than the sim and controller.
    nice: int = 0
    # Real-time (SCHED_FIFO) priority for the processes of a wall-clock control loop, where the
    # system permits it (root, CAP_SYS_NICE or an rtprio limit); 0: the normal scheduler.
    fifo_priority: int = 0

    def command(self, params_file: Path | None) -> list[str]:
        module, function = self.entry_point.split(":")
        # the same function the console script calls; sys.argv carries the ROS arguments
        code = f"import sys; from {module} import {function} as main; sys.exit(main())"
        cmd = [sys.executable, "-c", code, *map(str, self.extra_args)]
        if self.ros:
            cmd += ["--ros-args", "-r", f"__node:={self.name}", "-r", f"__ns:={self.namespace}"]
            for source, target in self.remappings.items():
                cmd += ["-r", f"{source}:={target}"]
            if params_file is not None:
                cmd += ["--params-file", str(params_file)]
        return cmd

    @property
    def fully_qualified_name(self) -> str:
        return (self.namespace.rstrip("/") + "/" + self.name) if self.namespace != "/" else "/" + self.name


COMPOSED_ENTRY_POINT = "pa10_bringup.composed_node:main"


def process_spec(process: GraphProcess, log_dir: Path, recorder: Mapping[str, str] | None = None) -> NodeSpec:
    """The NodeSpec of one process of the graph description: a node's console-script function
    with its ROS arguments, or `pa10_composed` with a composition file (written into ``log_dir``
    with the nodes' params files) that records the graph itself when ``recorder`` is given
    (``composition_document``)."""
    if not process.composed:
        node = process.nodes[0]
        return NodeSpec(node.name, node.spec.entry_point, node.namespace, dict(node.parameters),
                        dict(node.remappings), nice=node.nice, fifo_priority=node.fifo_priority)
    path = write_composition_file(process, Path(log_dir), recorder)
    return NodeSpec(process.name, COMPOSED_ENTRY_POINT, extra_args=[str(path)], ros=False, nice=process.nice,
                    fifo_priority=process.fifo_priority)


class ProcessGroup:
    """Start node processes, watch them, stop them with SIGINT (then SIGTERM, then SIGKILL)."""

    def __init__(self, specs: list[NodeSpec], log_dir: Path, env: dict | None = None):
        self.specs = specs
        self.log_dir = Path(log_dir)
        self.env = dict(os.environ if env is None else env)
        # every log line reaches its file at once, even from a process that is killed later
        self.env.setdefault("RCUTILS_LOGGING_BUFFERED_STREAM", "0")
        self.env.setdefault("PYTHONUNBUFFERED", "1")
        self.env.setdefault("RCUTILS_COLORIZED_OUTPUT", "0")
        self.processes: dict[str, subprocess.Popen] = {}
        self.fifo_denied: list[str] = []  # nodes that asked for SCHED_FIFO and did not get it
        self._logs = {}

    def start(self, spec: NodeSpec) -> subprocess.Popen:
        self.log_dir.mkdir(parents=True, exist_ok=True)
        params_file = None
        if spec.ros and spec.parameters:
            params_file = self.log_dir / f"{spec.name}.params.yaml"
            params_file.write_text(yaml.safe_dump({spec.fully_qualified_name: {"ros__parameters": spec.parameters}}))
        log = open(self.log_dir / f"{spec.name}.log", "wb")
        self._logs[spec.name] = log
        process = subprocess.Popen(spec.command(params_file), stdout=log, stderr=subprocess.STDOUT, env=self.env,
                                   start_new_session=True,
                                   preexec_fn=functools.partial(_child_setup, spec.nice, spec.fifo_priority))
        self.processes[spec.name] = process
        if spec.fifo_priority and not _runs_fifo(process.pid):
            self.fifo_denied.append(spec.name)
        return process

    def start_all(self) -> None:
        for spec in self.specs:
            self.start(spec)

    def dead(self) -> dict[str, int]:
        """Processes that have exited, with their return codes."""
        return {name: p.returncode for name, p in self.processes.items() if p.poll() is not None}

    def log_tail(self, name: str, lines: int = 15) -> str:
        path = self.log_dir / f"{name}.log"
        if not path.exists():
            return ""
        return "\n".join(path.read_text(errors="replace").splitlines()[-lines:])

    def stop(self, name: str, timeout: float = 10.0) -> int | None:
        """SIGINT (what Ctrl-C sends), then SIGTERM, then SIGKILL; returns the exit code."""
        self._signal(name, signal.SIGINT)
        return self._await(name, timeout)

    def stop_all(self, order: list[str] | list[list[str]] | None = None,
                 timeout: float = 10.0) -> dict[str, int | None]:
        """Stop every process: in ``order`` (names, or waves of names: each wave is signalled at
        once and awaited before the next), else in reverse start order; the exit codes."""
        waves = [[name] if isinstance(name, str) else list(name)
                 for name in (order or list(reversed(list(self.processes))))]
        codes: dict[str, int | None] = {}
        for wave in waves:
            names = [name for name in wave if name in self.processes]
            for name in names:
                self._signal(name, signal.SIGINT)
            for name in names:
                codes[name] = self._await(name, timeout)
        for log in self._logs.values():
            log.close()
        return codes

    def _signal(self, name: str, sig: int) -> None:
        process = self.processes[name]
        if process.poll() is None:
            try:
                process.send_signal(sig)
            except ProcessLookupError:
                pass

    def _await(self, name: str, timeout: float) -> int | None:
        """Wait up to ``timeout`` for a process already sent SIGINT (never a second one: it would
        cut a clean shutdown short), then SIGTERM, then SIGKILL; the exit code."""
        process = self.processes[name]
        for sig, wait in ((None, timeout), (signal.SIGTERM, 3.0), (signal.SIGKILL, 3.0)):
            if process.poll() is not None:
                break
            if sig is not None:
                self._signal(name, sig)
            try:
                process.wait(wait)
            except subprocess.TimeoutExpired:
                continue
        return process.poll()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.stop_all()
        return False


def wait_until(predicate, timeout: float, period: float = 0.05) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(period)
    return bool(predicate())
