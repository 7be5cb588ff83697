"""Bag benchmark: analysing a 60 s bag of the graph (target < 2 s) next to a bare rosbags read of
the same bag, and bag writing throughput (per-message BagWriter vs the batched run writer).

The bag: 60 s at 500 Hz of /clock, /base/imu, /pa10/joint_states, /pa10/reference, /pa10/command,
/pa10/gravity_estimate (180 001 messages), synthetic but shaped like a run (pa10_metrics/synthetic.py).
"""
from __future__ import annotations

import shutil
import statistics
import tempfile
import time
from pathlib import Path

from common import write_table
from rosbags.highlevel import AnyReader

from pa10_metrics.run import analyze_run, run_data_from_bag, write_run_bag
from pa10_metrics.synthetic import synthetic_run, write_synthetic_bag

DURATION_S = 60.0
REPEAT = 3
ANALYSED = ("/pa10/joint_states", "/pa10/command", "/pa10/reference", "/base/imu")


def timed(fn, repeat=REPEAT):
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - start)
    return min(times), statistics.median(times), result


def bare_rosbags_read(path: Path) -> int:
    """Baseline: rosbags reads and deserializes every message of the analysed topics."""
    count = 0
    with AnyReader([path]) as reader:
        connections = [c for c in reader.connections if c.topic in ANALYSED]
        for connection, _, data in reader.messages(connections=connections):
            reader.deserialize(data, connection.msgtype)
            count += 1
    return count


def bare_rosbags_iterate(path: Path) -> int:
    """Floor: rosbags reads the analysed topics' raw messages, no deserialization."""
    with AnyReader([path]) as reader:
        connections = [c for c in reader.connections if c.topic in ANALYSED]
        return sum(1 for _ in reader.messages(connections=connections))


def main() -> None:
    root = Path(tempfile.mkdtemp(prefix="bench_bags_"))
    try:
        config = {"controller": "PD", "platform": "sin_r2p0", "arm": "sine", "seed": 1,
                  "duration": DURATION_S}
        run = synthetic_run(DURATION_S, seed=1, name="bench", config=config)
        bag = root / "bag60"
        start = time.perf_counter()
        write_synthetic_bag(bag, run, config)
        per_message_write_s = time.perf_counter() - start
        messages = 6 * run.state_stamp_s.size + 1
        size_mb = sum(p.stat().st_size for p in bag.iterdir()) / 1e6

        batched_write_s, _, _ = timed(lambda: write_run_bag(root / "batched", run, overwrite=True), 1)

        iterate_min, iterate_med, n_iter = timed(lambda: bare_rosbags_iterate(bag))
        read_min, read_med, n_read = timed(lambda: bare_rosbags_read(bag))
        analyse_min, analyse_med, rows = timed(
            lambda: analyze_run(run_data_from_bag(str(bag), sensors=False)))
        sensors_min, sensors_med, _ = timed(lambda: analyze_run(run_data_from_bag(str(bag))))
        assert n_iter == n_read == 4 * run.state_stamp_s.size and len(rows) == 6
        metrics_min, metrics_med, _ = timed(lambda: analyze_run(run))

        table = [
            ["floor: rosbags AnyReader, iterate raw messages (4 topics, 120 000 msgs)",
             f"{iterate_min:.3f}", f"{iterate_med:.3f}", ""],
            ["baseline: rosbags AnyReader, read + deserialize (4 topics)",
             f"{read_min:.3f}", f"{read_med:.3f}", "1.00x"],
            ["target: analyze 60 s bag (read_bag + decode + WMISE/WMCNR, 6 joints; < 2 s)",
             f"{analyse_min:.3f}", f"{analyse_med:.3f}", f"{read_min / analyse_min:.2f}x faster"],
            ["same, also decoding /base/imu and /pa10/gravity_estimate (what --plots reads)",
             f"{sensors_min:.3f}", f"{sensors_med:.3f}", f"{read_min / sensors_min:.2f}x faster"],
            ["analyze_run on in-memory arrays (metrics only)", f"{metrics_min:.3f}",
             f"{metrics_med:.3f}", ""],
            [f"write bag, per message (BagWriter.write_message, {messages} msgs, {size_mb:.1f} MB)",
             f"{per_message_write_s:.3f}", "", f"{messages / per_message_write_s:,.0f} msg/s"],
            ["write bag, batched JointState (pa10_metrics.run.write_run_bag, same run)",
             f"{batched_write_s:.3f}", "", f"{messages / batched_write_s:,.0f} msg/s"],
        ]
        write_table("pa10_bags", "pa10_bags and pa10_metrics: bags and offline analysis (seconds)",
                    ["what", "min s", "median s", "vs baseline / throughput"], table,
                    notes=f"{REPEAT} repeats (writes: 1). 60 s bag, 500 Hz, 6 topics, zstd chunks "
                          f"of 1 MiB. The analysis reads only the topics it needs and decodes "
                          f"JointState in one vectorised pass (checked against rosbags).")
    finally:
        shutil.rmtree(root, ignore_errors=True)


if __name__ == "__main__":
    main()
