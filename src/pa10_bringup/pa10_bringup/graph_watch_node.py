"""The graph watch of `pa10 experiment` (issue 14 item 1): who publishes the run's topics.

    python -m pa10_bringup.graph_watch_node --out FILE [--period S] TOPIC...

Polls `get_publishers_info_by_topic` of every TOPIC every `--period` seconds until SIGINT or
SIGTERM and writes, atomically, each time something new appears and at the end, the JSON
{topic: [{"node": "/ns/name", "gid": hex, "pid16": n, "processes": [...]}, ...]}: every publisher
endpoint seen during the run (an endpoint that came and went included). `pid16` is the low 16
bits of the publishing process id where the RMW's endpoint gid carries it (Fast DDS: gid bytes
4-5), else null; `processes` the processes of this host it may be (looked up when first seen). The orchestrator compares the file with the graph it started and names any intruder.
"""
from __future__ import annotations

import argparse
import json
import signal
import sys
import threading
from pathlib import Path
from typing import Any

import rclpy
from rclpy.node import Node

from pa10_bags import write_text_atomically

FASTDDS_VENDOR = bytes((0x01, 0x0F))
UNKNOWN = "_NODE_NAME_UNKNOWN_"  # rmw's name of an endpoint whose node is not discovered yet


def host_processes(pid16: int) -> list[str]:
    """Processes of this host whose pid ends in `pid16`: "pid N" and the file its command line
    names that says which run it belongs to: a node's params file (BAG.logs/NODE.params.yaml of
    another run) or a composed process's composition file (BAG.logs/PROCESS.composition.yaml)."""
    found = []
    for entry in Path("/proc").iterdir():
        if not (entry.name.isdigit() and int(entry.name) & 0xFFFF == pid16):
            continue
        try:
            argv = (entry / "cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        named = ""
        if b"--params-file" in argv[:-1]:
            named = ", params " + argv[argv.index(b"--params-file") + 1].decode(errors="replace")
        else:  # a composed process: `pa10_composed FILE` (the first argument that is a YAML file)
            files = [arg for arg in argv[1:] if arg.endswith(b".yaml")]
            named = ", composition " + files[0].decode(errors="replace") if files else ""
        found.append(f"pid {entry.name}{named}")
    return found


def _endpoint(info: Any) -> dict[str, Any]:
    gid = bytes(getattr(info, "endpoint_gid", b""))
    namespace = info.node_namespace.rstrip("/")
    pid16 = int.from_bytes(gid[4:6], "little") if gid[:2] == FASTDDS_VENDOR else None
    return {"node": f"{namespace}/{info.node_name}", "gid": gid.hex(), "pid16": pid16,
            "processes": [] if pid16 is None else host_processes(pid16)}


def watch(out: Path, topics: list[str], period_s: float, stop: threading.Event) -> dict[str, list[dict[str, Any]]]:
    context = rclpy.Context()
    rclpy.init(args=[], context=context, signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    seen: dict[str, dict[str, dict[str, Any]]] = {topic: {} for topic in topics}
    try:
        node = Node("pa10_graph_watch", context=context, start_parameter_services=False, enable_rosout=False)
        changed = True
        while True:
            for topic in topics:
                for info in node.get_publishers_info_by_topic(topic):
                    endpoint = _endpoint(info)
                    key = endpoint["gid"] or endpoint["node"]
                    known = seen[topic].get(key)
                    # an endpoint may be discovered before its node's name: keep the name once known
                    if known is None or (UNKNOWN in known["node"] and UNKNOWN not in endpoint["node"]):
                        seen[topic][key] = endpoint
                        changed = True
            if changed or stop.is_set():
                write_text_atomically(out, json.dumps({t: list(v.values()) for t, v in seen.items()}))
                changed = False
            if stop.is_set():
                break
            stop.wait(period_s)
        node.destroy_node()
    finally:
        if context.ok():
            rclpy.shutdown(context=context)
    return {t: list(v.values()) for t, v in seen.items()}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="pa10_graph_watch", description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--period", type=float, default=0.25)
    parser.add_argument("topics", nargs="+")
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    stop = threading.Event()
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda *_: stop.set())
    try:
        watch(args.out, args.topics, args.period, stop)
    except OSError as error:
        print(f"pa10_graph_watch: {args.out}: {error.strerror or error}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
