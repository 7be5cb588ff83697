"""What a short `pa10 experiment` costs around its run: start-up (processes, imports, compiled
kernels, DDS discovery, the recorder's readiness) and shut-down (stops, the bag's checks, the
summary's metrics), per layout; optionally next to another checkout of the repository.

    python bench/bench_startup.py [--baseline DIR] [--repeats N]

Each repeat runs `pa10 experiment` (0.5 s simulated, lockstep) once per layout and per tree, in
turn (the trees alternate within a repeat, so a change of the machine's load falls on both), with
that tree's own `.venv`. Measured: the wall time of the whole command, the command's own start
(until it writes the first node's parameters file, just before it starts the node processes: its
imports and the graph's description and checks), its "start-up and shut-down" (the summary's: the
wall time outside first-to-last recorded state, counted from after the command's imports) and the
CPU of all its processes (children's user + system). With ``--baseline DIR`` (a clone at an older commit,
`make venv` done there) the table has both trees' medians and their ratio.
"""
from __future__ import annotations

import argparse
import os
import re
import resource
import shutil
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

from common import write_table

HERE = Path(__file__).resolve().parents[1]
LAYOUTS = ("none", "all")
ARGS = ["--controller", "grv_frc_PD_s_acc", "--platform", "sin_r0p2", "--duration", "0.5"]


def one_run(tree: Path, layout: str, bag: Path) -> dict[str, float]:
    env = {**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    env.pop("_ROS_WHEELS_BOOTSTRAP_COMPLETE", None)  # the tree's own venv sets its library path
    env.pop("LD_LIBRARY_PATH", None)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    logs = Path(f"{bag}.logs")
    shutil.rmtree(logs, ignore_errors=True)
    start = time.monotonic()
    with tempfile.TemporaryFile("w+") as stdout, tempfile.TemporaryFile("w+") as stderr:
        process = subprocess.Popen([str(tree / ".venv" / "bin" / "pa10"), "experiment", *ARGS, "--compose", layout,
                                    "--bag", str(bag), "--overwrite"], stdout=stdout, stderr=stderr, text=True, env=env)
        # the command's own start: until it writes its first node's parameters (or its composition)
        # file, just before it starts the node processes (the summary's phases begin after it)
        spawned = None
        while process.poll() is None and time.monotonic() - start < 600:
            if spawned is None and logs.is_dir() and any(f.suffix == ".yaml" for f in logs.iterdir()):
                spawned = time.monotonic() - start
            time.sleep(0.01)
        if process.poll() is None:
            process.kill()
        process.wait()
        wall = time.monotonic() - start
        stdout.seek(0)
        stderr.seek(0)
        out, err = stdout.read(), stderr.read()
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if process.returncode != 0 or "result: OK" not in out or spawned is None:
        raise RuntimeError(f"{tree} {layout}: exit {process.returncode}\n{out[-2000:]}{err[-2000:]}")
    phase = re.search(r"start-up and shut-down ([0-9.]+) s, run ([0-9.]+) s", out)
    assert phase, out
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return {"wall": wall, "spawn": spawned, "around": float(phase.group(1)), "run": float(phase.group(2)), "cpu": cpu}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--baseline", type=Path, help="another checkout with its .venv (an older commit)")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    trees = {"this tree": HERE, **({"baseline": args.baseline.resolve()} if args.baseline else {})}
    results: dict[tuple[str, str], list[dict[str, float]]] = {}
    with tempfile.TemporaryDirectory(prefix="bench_startup_") as tmp:
        for repeat in range(args.repeats):
            for layout in LAYOUTS:
                # alternate which tree goes first, so neither always runs on a warmer machine
                order = list(trees.items())[::(-1 if repeat % 2 else 1)]
                for label, tree in order:
                    run = one_run(tree, layout, Path(tmp) / f"{label.replace(' ', '_')}_{layout}")
                    results.setdefault((label, layout), []).append(run)
                    print(f"{label} {layout} {repeat}: {run}", flush=True)

    def median(label: str, layout: str, key: str) -> float:
        return statistics.median(r[key] for r in results[(label, layout)])

    def cell(label: str, layout: str) -> str:
        runs = results[(label, layout)]
        return (f"{median(label, layout, 'wall'):.1f} s wall ({min(r['wall'] for r in runs):.1f}-"
                f"{max(r['wall'] for r in runs):.1f}); the command's own start {median(label, layout, 'spawn'):.2f} s; "
                f"around the run {median(label, layout, 'around'):.1f} s; CPU {median(label, layout, 'cpu'):.1f} s")

    rows = []
    for layout in LAYOUTS:
        row = [f"`pa10 experiment --compose {layout}`, 0.5 s simulated", cell("this tree", layout)]
        if args.baseline:
            ratio = median("baseline", layout, "wall") / median("this tree", layout, "wall")
            cpu_ratio = median("baseline", layout, "cpu") / median("this tree", layout, "cpu")
            row += [f"{args.baseline.name} ({_commit(args.baseline)})", cell("baseline", layout),
                    f"{ratio:.2f}x less wall, {cpu_ratio:.2f}x less CPU"]
        rows.append(row)
    header = ["measure", "this tree", *(["baseline", "baseline value", "ratio"] if args.baseline else [])]
    load = os.getloadavg()[0]
    write_table("startup", "A short experiment's start-up and shut-down", header, rows,
                notes=f"Medians of {args.repeats} repeats (min-max of the wall time in brackets), the trees alternating "
                      f"within each repeat; load average at the end {load:.1f}. `this tree` is {_commit(HERE)}.")


def _commit(tree: Path) -> str:
    try:
        return subprocess.run(["git", "-C", str(tree), "describe", "--always", "--dirty"], capture_output=True,
                              text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "?"


if __name__ == "__main__":
    main()
