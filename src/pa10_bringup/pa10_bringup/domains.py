"""Isolation of an experiment (issue 14 item 1): a ROS domain of its own, chosen free.

`pa10 experiment` runs its graph in a ROS domain no other graph on this host uses: it scans the
domains AUTO_DOMAINS, takes the first whose lock file (one per domain, under the user's runtime
directory) it can lock and in which no DDS participant of this host is found (the unicast
discovery ports of the first participants of the domain, 7400 + 250 d + 10 + 2 p, are free), and
holds the lock until the run ends; a crashed run frees it (an flock dies with its process).
Discovery is then limited to this host (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST) unless the
environment sets a range, so no graph of another machine joins either. `--ros-domain-id N`
chooses the domain instead (no isolation: another graph in N is then detected by the end-of-run
check, pa10_bringup.orchestrator).
"""
from __future__ import annotations

import fcntl
import os
import socket
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO

from .errors import BringupError

DOMAIN_MAX = 232  # the highest domain whose DDS ports fit below 65535 (Linux)
# Domains chosen automatically: above tests/conftest.py's 10..99 and the usual 0 .. 101 of
# people's own graphs.
AUTO_DOMAINS = range(120, DOMAIN_MAX + 1)
PROBED_PARTICIPANTS = 8  # participants per domain whose discovery port is probed


class DomainError(BringupError):
    """No free ROS domain, or a domain id out of range."""


def lock_directory() -> Path:
    """Where the per-domain lock files live: $XDG_RUNTIME_DIR/pa10-domains, else /tmp/pa10-domains-UID."""
    runtime = os.environ.get("XDG_RUNTIME_DIR")
    base = Path(runtime) / "pa10-domains" if runtime and Path(runtime).is_dir() else Path(
        f"/tmp/pa10-domains-{os.getuid()}")
    base.mkdir(mode=0o700, parents=True, exist_ok=True)
    return base


def discovery_port(domain_id: int, participant: int) -> int:
    """The DDS (RTPS) unicast metatraffic port of participant `participant` of `domain_id`."""
    return 7400 + 250 * domain_id + 10 + 2 * participant


def domain_in_use(domain_id: int) -> bool:
    """True when a DDS participant of this host holds a discovery port of `domain_id`."""
    for participant in range(PROBED_PARTICIPANTS):
        probe = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            probe.bind(("0.0.0.0", discovery_port(domain_id, participant)))
        except OSError:
            return True
        finally:
            probe.close()
    return False


@dataclass
class DomainLease:
    """The ROS domain of one run; `isolated`: chosen free and locked (released by `release`)."""

    domain_id: int
    isolated: bool
    lock_file: Path | None = None
    _stream: IO[str] | None = field(default=None, repr=False)

    def environment(self, base: dict[str, str] | None = None) -> dict[str, str]:
        """The environment of the run's processes: ROS_DOMAIN_ID, and discovery on this host
        only when isolated (unless `base` sets a range)."""
        env = dict(os.environ if base is None else base)
        env["ROS_DOMAIN_ID"] = str(self.domain_id)
        if self.isolated:
            env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        return env

    def describe(self) -> str:
        if self.isolated:
            return f"ROS domain {self.domain_id} (isolated: chosen free; ROS_DOMAIN_ID={self.domain_id} to join it)"
        return f"ROS domain {self.domain_id} (chosen with --ros-domain-id: not isolated)"

    def release(self) -> None:
        if self._stream is not None:
            self._stream.close()  # drops the flock
            self._stream = None

    def __enter__(self) -> DomainLease:
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()


def acquire_domain(requested: int | None = None) -> DomainLease:
    """The domain of a run: `requested` as it is, or a free one of AUTO_DOMAINS, locked."""
    if requested is not None:
        if isinstance(requested, bool) or not isinstance(requested, int) or not 0 <= requested <= DOMAIN_MAX:
            raise DomainError(f"ROS domain id must be an integer in [0, {DOMAIN_MAX}], got {requested!r}")
        return DomainLease(requested, isolated=False)
    directory = lock_directory()
    count = len(AUTO_DOMAINS)
    start = os.getpid() % count  # concurrent runs start their scans apart
    for offset in range(count):
        domain_id = AUTO_DOMAINS[(start + offset) % count]
        path = directory / f"domain-{domain_id}.lock"
        stream = open(path, "a+")
        try:
            fcntl.flock(stream.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            stream.close()
            continue
        if domain_in_use(domain_id):
            stream.close()
            continue
        stream.seek(0)
        stream.truncate()
        stream.write(f"{os.getpid()}\n")
        stream.flush()
        return DomainLease(domain_id, isolated=True, lock_file=path, _stream=stream)
    raise DomainError(f"no free ROS domain in {AUTO_DOMAINS.start}..{AUTO_DOMAINS.stop - 1} on this host "
                      f"(lock files in {directory}); pass --ros-domain-id N")
