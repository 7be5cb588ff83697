"""The two waits of a recorded run, as tiny processes a launch file can sequence with OnProcessExit
(`ros2 launch` has no "wait for a file" action):

    python -m pa10_bringup.waits ready READY_FILE [--timeout S]
        exit 0 once the recorder wrote its ready file (it matched every publisher started before
        the clock source), 1 after the timeout;
    python -m pa10_bringup.waits drained STATUS_FILE [--expected JSON] [--quiet S] [--timeout S]
        exit 0 once the recorder's status file shows every topic at its expected count (lockstep),
        or, without --expected, no count changing for --quiet seconds (real time); 1 on timeout,
        or with --expected when no count changed for --stall seconds short of the counts.

`pa10 experiment` (pa10_bringup.orchestrator) does the same waits in its own process.
Pure: no rclpy.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path

READY_TIMEOUT_S = 60.0
# After the clock source ends the run, how long the recorder may take to receive the last messages
# of the nodes that lag behind the control loop (the base sensors of a law that does not wait for them).
DRAIN_TIMEOUT_S = 30.0
QUIET_S = 1.5
# Lockstep: once the clock source ended the run, every node has published all it will; the counts
# short of the expected ones and unchanged this long will stay short (a state answered with the
# controller's safe command has no /pa10/reference), so the wait ends instead of running out
# DRAIN_TIMEOUT_S. Well above the 2.1-2.2 s a starved recorder took for its last messages
# (measured in real time with SCHED_FIFO, 2026-12-18).
STALL_S = 5.0


def recorded_counts(status: Path) -> dict[str, int]:
    """The recorder's counts so far (topic -> messages), {} while it has written none."""
    try:
        counts = json.loads(Path(status).read_text())
    except (OSError, ValueError):
        return {}
    return counts if isinstance(counts, dict) else {}


def wait_ready(ready: Path, timeout_s: float = READY_TIMEOUT_S, period_s: float = 0.05) -> bool:
    """True once ``ready`` exists, False after ``timeout_s``."""
    deadline = time.monotonic() + timeout_s
    while not Path(ready).exists():
        if time.monotonic() >= deadline:
            return False
        time.sleep(period_s)
    return True


def wait_drained(status: Path, expected: Mapping[str, int] | None, quiet_s: float = QUIET_S,
                 timeout_s: float = DRAIN_TIMEOUT_S, stall_s: float = STALL_S) -> bool:
    """True once every topic of ``expected`` is at its count (or, expected None, once no count
    changed for ``quiet_s``); False after ``timeout_s``, or (expected given) once no count
    changed for ``stall_s`` short of the expected counts."""
    deadline, last, last_change = time.monotonic() + timeout_s, None, time.monotonic()
    while time.monotonic() < deadline:
        counts = recorded_counts(status)
        if expected is not None and counts and all(counts.get(t, 0) >= n for t, n in expected.items()):
            return True
        if counts != last:
            last, last_change = counts, time.monotonic()
        elif time.monotonic() - last_change >= (quiet_s if expected is None else stall_s):
            return expected is None
        time.sleep(0.1)
    return False


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m pa10_bringup.waits", description=__doc__.split("\n\n")[0])
    waits = parser.add_subparsers(dest="wait", required=True)
    ready = waits.add_parser("ready", help="wait for the recorder's ready file")
    ready.add_argument("file", type=Path)
    ready.add_argument("--timeout", type=float, default=READY_TIMEOUT_S)
    drained = waits.add_parser("drained", help="wait until the recorder has every message of the run")
    drained.add_argument("file", type=Path)
    drained.add_argument("--expected", type=json.loads, default=None, help="JSON {topic: count}")
    drained.add_argument("--quiet", type=float, default=QUIET_S)
    drained.add_argument("--timeout", type=float, default=DRAIN_TIMEOUT_S)
    drained.add_argument("--stall", type=float, default=STALL_S)
    args = parser.parse_args(argv)
    try:
        if args.wait == "ready":
            ok = wait_ready(args.file, args.timeout)
            failure = f"the recorder wrote no ready file {args.file} within {args.timeout:g} s"
        else:
            ok = wait_drained(args.file, args.expected, args.quiet, args.timeout, args.stall)
            failure = (f"the recorder's counts in {args.file} stayed short of the expected ones (none changed "
                       f"for {args.stall:g} s, or {args.timeout:g} s passed)" if args.expected else
                       f"the recorder's counts in {args.file} still changing after {args.timeout:g} s")
    except KeyboardInterrupt:
        return 0
    if not ok:
        print(f"pa10_bringup.waits: {failure}", file=sys.stderr)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
