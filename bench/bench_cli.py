"""Benchmark of the `pa10` command as a whole process (issue 10 item 5): `pa10 --help` (target
< 0.3 s) and `pa10 analyze` of a 60 s bag (target < 1.5 s), next to `python -c pass` (the
interpreter's own start-up, the floor) in the same run.

Each command is a fresh process (imports included, as a user meets it); the time is the wall time
of the whole process, best and median of REPEAT runs. The bag: the 60 s synthetic bag of
bench_pa10_bags.py (180 001 messages, 500 Hz, 6 topics).
"""
from __future__ import annotations

import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from common import write_table

from pa10_metrics.synthetic import synthetic_run, write_synthetic_bag

DURATION_S = 60.0
REPEAT = 5
PA10 = str(Path(sys.executable).with_name("pa10"))


def wall_s(command: list[str], repeat: int = REPEAT) -> tuple[float, float]:
    """(min, median) wall time [s] of `command` run as a fresh process `repeat` times."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        subprocess.run(command, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        times.append(time.perf_counter() - start)
    return min(times), statistics.median(times)


def main() -> None:
    root = Path(tempfile.mkdtemp(prefix="bench_cli_"))
    try:
        bag = root / "bag60"
        write_synthetic_bag(bag, synthetic_run(DURATION_S, seed=1),
                            {"controller": "PD", "platform": "sin_r2p0", "arm": "sine", "seed": 1,
                             "duration": DURATION_S})
        floor = wall_s([sys.executable, "-c", "pass"])
        help_ = wall_s([PA10, "--help"])
        analyze = wall_s([PA10, "analyze", str(bag)])
        rows = [
            ["floor: `python -c pass`", f"{floor[0]:.3f}", f"{floor[1]:.3f}", "", ""],
            ["`pa10 --help`", f"{help_[0]:.3f}", f"{help_[1]:.3f}", f"{help_[0] - floor[0]:.3f}",
             "< 0.3 s: " + ("yes" if help_[0] < 0.3 else "no")],
            ["`pa10 analyze` of a 60 s bag (180 001 messages)", f"{analyze[0]:.3f}", f"{analyze[1]:.3f}",
             f"{analyze[0] - floor[0]:.3f}", "< 1.5 s: " + ("yes" if analyze[0] < 1.5 else "no")],
        ]
        write_table("cli", "pa10 command: whole-process wall time (seconds)",
                    ["what", "min s", "median s", "min minus floor s", "target (min)"], rows,
                    notes=f"{REPEAT} fresh processes each, in one run (min resists the shared machine's "
                          f"noise; load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores at the end). "
                          f"Every verb imports what it uses when it runs: `--help` only argparse and the "
                          f"verb table; `analyze` the bag reader (rosbags, mcap), numpy and scipy's "
                          f"sosfilt kernel (not scipy.signal), no pinocchio, rclpy, matplotlib or dask.")
    finally:
        shutil.rmtree(root, ignore_errors=True)


if __name__ == "__main__":
    main()
