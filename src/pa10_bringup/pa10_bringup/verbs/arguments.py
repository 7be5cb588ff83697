"""Argument types and checks shared by the verbs (argparse-level only: no heavy imports).

Every refusal is one line: an argparse type raises ArgumentTypeError (argparse prints
``pa10 VERB: error: argument --x: ...`` and exits 2), a check returns the message or None.
"""
from __future__ import annotations

import argparse
import math
import os
import re
from pathlib import Path

# A Dask scheduler address: [scheme://]host:port (scheme of distributed's comm backends).
_CLUSTER = re.compile(r"^(?:(?:tcp|tls|ucx|ws|wss)://)?(?:\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9][A-Za-z0-9.-]*):(\d{1,5})$")


def _number(text: str, kind: type) -> float | int:
    try:
        return kind(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not {'an integer' if kind is int else 'a number'}: {text!r}") from None


def positive_float(text: str) -> float:
    value = float(_number(text, float))
    if not (value > 0 and math.isfinite(value)):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text}")
    return value


def positive_int(text: str) -> int:
    value = int(_number(text, int))
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {text}")
    return value


MAX_DURATION_S = 1e6  # 11.6 days of simulated time: beyond it a run is a typo, not an experiment


def duration(text: str) -> float:
    """A run's duration [s]: finite, > 0 and a whole number of 2 ms control periods, so the
    launcher, the sim node and the in-process lab count the same steps (pa10_graph.stamps)."""
    from pa10_graph.stamps import PERIOD_NS, seconds_to_ns

    value = positive_float(text)
    if value > MAX_DURATION_S:
        raise argparse.ArgumentTypeError(f"must be at most {MAX_DURATION_S:g} s, got {text}")
    ns = seconds_to_ns(value)
    if ns % PERIOD_NS:
        below = ns // PERIOD_NS * PERIOD_NS
        raise argparse.ArgumentTypeError(
            f"{text} s is not a whole number of {PERIOD_NS / 1e6:g} ms control periods; "
            f"use {below / 1e9:g} or {(below + PERIOD_NS) / 1e9:g}")
    return value


def experiment_seed(text: str) -> int:
    """An experiment's seed: an integer in pa10_graph.seeds' range (the sensors get seed + 1)."""
    from pa10_graph.seeds import EXPERIMENT_SEED_MAX, SEED_MIN

    value = int(_number(text, int))
    if not SEED_MIN <= value <= EXPERIMENT_SEED_MAX:
        raise argparse.ArgumentTypeError(f"must be an integer in [{SEED_MIN}, {EXPERIMENT_SEED_MAX}], got {text}")
    return value


def ros_domain_id(text: str) -> int:
    """A ROS domain id: 0..232 (the DDS port formula's range on Linux)."""
    from ..domains import DOMAIN_MAX

    value = int(_number(text, int))
    if not 0 <= value <= DOMAIN_MAX:
        raise argparse.ArgumentTypeError(f"must be an integer in [0, {DOMAIN_MAX}], got {text}")
    return value


def _nearest_existing(path: Path) -> Path:
    path = path.absolute()
    while not path.exists() and path != path.parent:
        path = path.parent
    return path


def writable_directory(path: str | os.PathLike[str], option: str) -> str | None:
    """None if `path` is (or can be created as) a writable directory, else the one-line reason.
    (Root passes every permission check: a path under a file is what root cannot create.)"""
    path = Path(path)
    if path.exists() and not path.is_dir():
        return f"{option} {path}: cannot create it: it is a file, not a directory"
    base = _nearest_existing(path)
    if not base.is_dir():
        return f"{option} {path}: cannot create it: {base} is a file, not a directory"
    if not os.access(base, os.W_OK | os.X_OK):
        return f"{option} {path}: cannot create it: {base} is not writable"
    return None


def writable_file(path: str | os.PathLike[str], option: str) -> str | None:
    """None if the file (or bag directory) `path` can be created in its directory, else why."""
    path = Path(path)
    if path.is_dir() and option == "--output":
        return f"{option} {path}: is a directory"
    if path.exists() and not os.access(path, os.W_OK):
        return f"{option} {path}: not writable"
    parent = path.absolute().parent
    base = _nearest_existing(parent)
    if not base.is_dir():
        return f"{option} {path}: cannot create it: {base} is a file, not a directory"
    if base != parent and option == "--output":
        return f"{option} {path}: cannot create it: directory {parent} does not exist"
    if not os.access(base, os.W_OK | os.X_OK):
        return f"{option} {path}: cannot create it: {base} is not writable"
    return None


def cluster_address(text: str) -> str:
    """A Dask scheduler address, e.g. tcp://scheduler:8786 (checked here, not by a traceback)."""
    match = _CLUSTER.match(text.strip())
    if not match or not 0 < int(match.group(1)) < 65536:
        raise argparse.ArgumentTypeError(f"not a Dask scheduler address (tcp://host:port): {text!r}")
    return text.strip()
