"""`pa10 bag info|play|recover|record`: the `ros2 bag` stand-ins for this project's bags.

    pa10 bag info BAG [--json]
    pa10 bag play BAG [--rate R] [--clock] [--loop] [--topics T ...] [--by-stamp] [--delay S]
                      [--wait-for-subscribers N] [--wait-for-all-acked MS]
                                                   (the configuration is published latched)
    pa10 bag recover BAG [--out DIR] [--overwrite]     (writes BAG.recovered, never BAG)
    pa10 bag record BAG [--topics T ...] [--all] [--config-json FILE] [--max-messages N]
                        [--duration S] [--ready-file FILE] [--overwrite]
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def register(bag: argparse.ArgumentParser) -> None:
    bag.description, bag.formatter_class = __doc__, argparse.RawDescriptionHelpFormatter
    commands = bag.add_subparsers(dest="bag_command", metavar="BAG_COMMAND", required=True)

    info = commands.add_parser("info", help="topics, counts, duration and configuration of a bag")
    info.add_argument("bag", metavar="BAG")
    info.add_argument("--json", action="store_true", help="machine-readable output")
    info.set_defaults(func=run_info)

    play = commands.add_parser("play", help="publish a bag's messages at their recorded timing")
    play.add_argument("bag", metavar="BAG")
    play.add_argument("--rate", type=float, default=1.0, help="playback speed factor (default 1.0)")
    play.add_argument("--clock", action="store_true",
                      help="publish /clock with the bag's sim time (the recorded /clock is skipped)")
    play.add_argument("--clock-rate", type=float, default=100.0,
                      help="/clock messages per second of bag time with --clock (default 100 Hz)")
    play.add_argument("--loop", action="store_true", help="start again at the end, until Ctrl-C")
    play.add_argument("--topics", nargs="+", metavar="TOPIC",
                      help="play only these topics (the configuration is always published, latched)")
    play.add_argument("--by-stamp", action="store_true",
                      help="time messages by their header stamp (sim time), not by receive time")
    play.add_argument("--delay", type=float, default=0.5,
                      help="seconds to wait for subscribers before playing (default 0.5)")
    play.add_argument("--wait-for-subscribers", type=int, default=0, metavar="N",
                      help="first wait (up to 60 s) until every topic has N subscribers, e.g. 1 for "
                           "a `pa10 bag record` started beside it")
    play.add_argument("--wait-for-all-acked", type=int, default=10000, metavar="MS",
                      help="before exiting, wait up to MS ms until every subscriber has acknowledged "
                           "every message (reliable delivery of the last ones; 0 = no limit; "
                           "default 10000, as `ros2 bag play --wait-for-all-acked`)")
    play.set_defaults(func=run_play)

    recover = commands.add_parser("recover", help="save what can be saved of a damaged or cut-short "
                                                  "bag into a new bag (BAG is only read)")
    recover.add_argument("bag", metavar="BAG")
    recover.add_argument("--out", metavar="DIR", help="the new bag (default BAG.recovered)")
    recover.add_argument("--overwrite", action="store_true",
                         help="replace an existing (intact) bag at --out once the new one is complete")
    recover.set_defaults(func=run_recover)

    render = commands.add_parser("render", help="draw a run headless: a strip of frames or a GIF")
    render.add_argument("bag", metavar="BAG")
    render.add_argument("--out", required=True, type=Path, metavar="FILE",
                        help="output: .png/.svg/.pdf (strip of frames) or .gif (animation)")
    render.add_argument("--frames", type=int, default=8, help="frames in a strip (default 8)")
    render.add_argument("--fps", type=float, default=10.0, help="GIF frames per second of run time (default 10)")
    render.set_defaults(func=run_render)

    record = commands.add_parser("record", help="record the graph's topics into a new bag")
    record.add_argument("bag", metavar="BAG")
    record.add_argument("--topics", nargs="+", metavar="TOPIC",
                        help="topics to record, TOPIC or TOPIC:pkg/msg/Type (default: every topic "
                             "of the graph contract)")
    record.add_argument("--all", action="store_true",
                        help="also record every topic that appears (not /rosout, /parameter_events)")
    record.add_argument("--config-json", type=Path, metavar="FILE",
                        help="the experiment's configuration (JSON object) to store in the bag "
                             "(default: the one latched on /experiment/config, e.g. by pa10 bag play)")
    record.add_argument("--max-messages", type=int, help="stop after this many messages in total")
    record.add_argument("--duration", type=float, help="stop after this many wall seconds")
    record.add_argument("--wait-for-publishers", nargs="+", default=(), metavar="TOPIC",
                        help="write the ready file only once these topics have a publisher")
    record.add_argument("--status-file", type=Path, metavar="FILE",
                        help="rewrite FILE with the counts received so far (JSON), four times a second")
    record.add_argument("--ready-file", type=Path,
                        help="created once every subscription exists")
    record.add_argument("--overwrite", action="store_true", help="replace an existing bag")
    record.set_defaults(func=run_record)


def _fail(message: str) -> int:
    print(f"pa10 bag: error: {message}", file=sys.stderr)
    return 1


# --- info ---

def bag_info(path) -> dict:
    """What `pa10 bag info` prints, as a dict (the bag is fully decoded by rosbags to check it)."""
    from pa10_bags import load_metadata, read_bag

    path = Path(path)
    metadata = load_metadata(path)
    bag = read_bag(path)
    topics = []
    for entry in metadata["topics_with_message_count"]:
        meta = entry["topic_metadata"]
        qos = (meta.get("offered_qos_profiles") or [{}])[0]
        topics.append({"name": meta["name"], "type": meta["type"],
                       "message_count": int(entry["message_count"]),
                       "reliability": qos.get("reliability", "?"), "durability": qos.get("durability", "?"),
                       "depth": qos.get("depth", "?"),
                       "stamp_gaps": stamp_gaps(bag, meta["name"])})
    size = sum(p.stat().st_size for p in path.iterdir() if p.is_file())
    return {"path": str(path), "version": metadata["version"],
            "storage": metadata["storage_identifier"], "ros_distro": metadata.get("ros_distro"),
            "size_bytes": size, "duration_s": bag.duration_s,
            "start_ns": bag.start_time_ns, "message_count": int(metadata["message_count"]),
            "topics": topics, "config": bag.config if bag.has_config else None}


def stamp_gaps(bag, topic: str) -> int | None:
    """Steps between consecutive header stamps longer than 1.5 median steps (dropped messages
    of a periodic topic); None for a topic without stamps or with fewer than 3 messages."""
    import numpy as np

    from pa10_bags.schema import has_leading_stamp, leading_stamp_ns

    if not bag.has_topic(topic) or not has_leading_stamp(bag.topic_types[topic]):
        return None
    steps = np.diff([leading_stamp_ns(data) for data in bag.raw(topic)])
    if steps.size < 2:
        return None
    return int(np.count_nonzero(steps > 1.5 * np.median(steps)))


def run_info(args) -> int:
    from pa10_bags import BagError

    try:
        info = bag_info(args.bag)
    except BagError as error:
        return _fail(str(error))
    if args.json:
        print(json.dumps(info, indent=2))
        return 0
    print(f"Bag:          {info['path']}")
    print(f"Storage:      {info['storage']} (rosbag2 version {info['version']}, "
          f"{info['ros_distro']}), {info['size_bytes'] / 1e6:.2f} MB")
    print(f"Duration:     {info['duration_s']:.3f} s")
    print(f"Start:        {info['start_ns'] * 1e-9:.9f} s")
    print(f"Messages:     {info['message_count']}")
    width = max([len(t["name"]) for t in info["topics"]] + [5])
    print("Topics:")
    for t in info["topics"]:
        gaps = "" if t["stamp_gaps"] is None else f", {t['stamp_gaps']} stamp gaps"
        # depth 0: discovery does not carry a publisher's history (rosbag2 records it so)
        depth = f", depth {t['depth']}" if t["depth"] not in (0, "?") else ""
        print(f"  {t['name']:<{width}}  {t['type']:<45} {t['message_count']:>8}  "
              f"{t['reliability']}, {t['durability']}{depth}{gaps}")
    config = info["config"]
    if config is None:
        print("Config:       none (this bag does not describe its experiment)")
    else:
        summary = {k: config[k] for k in ("controller", "platform", "arm", "seed", "duration")
                   if k in config}
        print(f"Config:       {json.dumps(summary)}")
    return 0


# --- recover ---

def run_recover(args) -> int:
    from pa10_bags import BagError, recover_bag

    try:
        report = recover_bag(args.bag, args.out, overwrite=args.overwrite)
    except BagError as error:
        return _fail(str(error))
    print(f"Recovered {report.message_count} messages from {report.chunks_kept} chunks of "
          f"{report.source} into the new bag {report.path} ({report.source} is unchanged).")
    for topic, count in sorted(report.message_counts.items()):
        print(f"  {topic}: {count}")
    if report.complete:
        print("Nothing was damaged: the new bag holds every message.")
        return 0
    print("Not recovered:")
    if report.header_damaged:
        print("  the MCAP header (magic) was damaged; the records after it were found by scanning")
    for damaged in report.damaged:
        print(f"  {damaged}")
    if report.cut_short:
        print("  the file was cut short (no MCAP footer): what was being written then is lost")
    if report.chunks_damaged:
        print(f"  {report.chunks_damaged} damaged chunks skipped")
    for topic, count in sorted(report.lost_per_topic.items()):
        print(f"  {topic}: {count} messages lost")
    if report.messages_without_channel:
        print(f"  ({report.messages_without_channel} of them intact but without a channel record)")
    unknown = [d for d in report.damaged if "damaged chunk" not in d.reason]
    if unknown or (report.chunks_damaged and not report.lost_per_topic):
        print("  (a damaged range without an index may have held more messages than counted here)")
    return 0


# --- record ---

def _parse_topics(specs) -> dict[str, str] | None:
    from pa10_bags import BagError, graph_topics

    if not specs:
        return None
    known = graph_topics()
    topics = {}
    for spec in specs:
        name, _, msgtype = spec.partition(":")
        if not msgtype:
            if name not in known:
                raise BagError(f"topic {name} is not in the graph contract "
                               f"({', '.join(sorted(known))}): give its type as {name}:pkg/msg/Type")
            msgtype = known[name]
        topics[name] = msgtype
    return topics


def run_record(args) -> int:
    from pa10_bags import BagError

    from ..recorder_node import record  # rclpy only when recording

    try:
        topics = _parse_topics(args.topics)
        config = None
        if args.config_json is not None:
            try:
                config = json.loads(args.config_json.read_text())
            except (OSError, json.JSONDecodeError) as error:
                raise BagError(f"--config-json {args.config_json}: {error}") from None
            if not isinstance(config, dict):
                raise BagError(f"--config-json {args.config_json}: not a JSON object")
        report = record(args.bag, topics, config=config, discover=args.all,
                        max_messages=args.max_messages, duration_s=args.duration,
                        ready_file=args.ready_file, overwrite=args.overwrite,
                        wait_for_publishers=args.wait_for_publishers, status_file=args.status_file)
    except BagError as error:
        return _fail(str(error))
    except OSError as error:  # the ready or status file (a full disk, an unwritable directory)
        return _fail(f"{error.filename or args.bag}: {error.strerror or error}")
    print(json.dumps(report), flush=True)
    return 0


# --- play ---

def run_play(args) -> int:
    from pa10_bags import BagError

    from ..player_node import play  # rclpy only when playing

    if not args.rate > 0:
        return _fail(f"--rate must be > 0, got {args.rate}")
    if not args.clock_rate > 0:
        return _fail(f"--clock-rate must be > 0, got {args.clock_rate}")
    if args.wait_for_all_acked < 0:
        return _fail(f"--wait-for-all-acked must be >= 0 ms, got {args.wait_for_all_acked}")
    try:
        counts = play(args.bag, rate=args.rate, clock=args.clock, clock_rate_hz=args.clock_rate,
                      loop=args.loop, topics=args.topics, by_stamp=args.by_stamp,
                      delay_s=args.delay, min_subscribers=max(0, args.wait_for_subscribers),
                      ack_timeout_s=(args.wait_for_all_acked / 1000.0 if args.wait_for_all_acked
                                     else None))
    except BagError as error:
        return _fail(str(error))
    print(json.dumps({"bag": args.bag, "published": counts}))
    return 0


def run_render(args: argparse.Namespace) -> int:
    from pa10_analysis.bag_render import run_render as render  # matplotlib and the reader: when run

    return render(args)
