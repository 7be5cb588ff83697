"""Loads ``data/platform.yaml``: the one source of every number of this package (Table 6.1,
section 6.1 link timing, Fig. 6.7 motion-queueing lag model, section 6.2 trajectories)."""
from __future__ import annotations

import functools
import math
import random
import socket
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from pa10_graph import YAML_LOADER

from .errors import CueSimError

DATA_FILE = Path(__file__).with_name("data") / "platform.yaml"
AXES = ("x", "y", "z", "roll", "pitch", "yaw")
NS_PER_S = 1_000_000_000


@functools.lru_cache(maxsize=1)
def load_data() -> dict:
    """The parsed data file (cached; treat as read-only)."""
    with DATA_FILE.open() as handle:
        data = yaml.load(handle, Loader=YAML_LOADER)
    if tuple(data["axes"]) != AXES:
        raise CueSimError(f"{DATA_FILE}: axes must be {AXES}, got {data['axes']}")
    return data


@dataclass(frozen=True)
class LinkTiming:
    """Section 6.1: command period (33 Hz) and the arm control period, seconds."""

    command_period_s: float
    arm_cycle_s: float

    @property
    def command_period_ns(self) -> int:
        return seconds_to_ns(self.command_period_s)

    @classmethod
    def default(cls) -> LinkTiming:
        link = load_data()["link"]
        timing = cls(float(link["command_period_s"]), float(link["arm_cycle_s"]))
        cycles = timing.command_period_s / timing.arm_cycle_s
        if abs(cycles - round(cycles)) > 1e-9:
            raise CueSimError(f"command period {timing.command_period_s} s is not a whole number of arm cycles")
        return timing


@dataclass(frozen=True)
class MotionQueueing:
    """Lag model of the platform's motion queueing (Fig. 6.7, see the data file).

    transport_delay_s: delay of the interpolated command, s (>= one command period, so the
    interpolation never needs a command from the future); natural_frequency_rad_s, damping_ratio:
    the second-order actuator filter (damping_ratio >= 1: no overshoot).
    """

    transport_delay_s: float
    natural_frequency_rad_s: float
    damping_ratio: float

    @classmethod
    def default(cls) -> MotionQueueing:
        mq = load_data()["motion_queueing"]
        return cls(float(mq["transport_delay_s"]), float(mq["natural_frequency_rad_s"]), float(mq["damping_ratio"]))

    def validate(self, command_period_s: float) -> MotionQueueing:
        """Raise CueSimError naming the bad field; returns self."""
        for name in ("transport_delay_s", "natural_frequency_rad_s", "damping_ratio"):
            if not math.isfinite(getattr(self, name)):
                raise CueSimError(f"{name} must be finite, got {getattr(self, name)}")
        if self.transport_delay_s < command_period_s - 1e-12:
            raise CueSimError(f"transport_delay_s must be >= the command period {command_period_s} s, "
                              f"got {self.transport_delay_s}")
        if self.natural_frequency_rad_s <= 0.0:
            raise CueSimError(f"natural_frequency_rad_s must be > 0, got {self.natural_frequency_rad_s}")
        if self.damping_ratio < 1.0:
            raise CueSimError(f"damping_ratio must be >= 1 (no overshoot beyond the envelope), got {self.damping_ratio}")
        return self


def seconds_to_ns(seconds: float) -> int:
    """Seconds -> integer nanoseconds (exact stamp arithmetic; sim stamps are whole ns)."""
    seconds = float(seconds)
    if not math.isfinite(seconds):
        raise CueSimError(f"time must be finite, got {seconds}")
    return int(round(seconds * NS_PER_S))


def as_pose(name: str, value) -> np.ndarray:
    """A finite (6,) float array (x, y, z, roll, pitch, yaw), or CueSimError naming ``name``."""
    array = np.asarray(value, dtype=float)
    if array.shape != (6,):
        raise CueSimError(f"{name} must have shape (6,) (x, y, z, roll, pitch, yaw), got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise CueSimError(f"{name} must be finite, got {array.tolist()}")
    return array


# Default UDP ports: one pair per ROS domain, so graphs in different domains never collide.
BASE_UDP_PORT = 47800
MAX_DOMAIN_ID = 232  # the largest ROS_DOMAIN_ID DDS maps to valid UDP ports on Linux


def udp_ports(domain_id: int) -> tuple[int, int]:
    """(emulator_port, bridge_port) of a ROS domain: 47800 + 2 d and 47801 + 2 d; CueSimError for a
    domain outside 0..232."""
    if isinstance(domain_id, bool) or not isinstance(domain_id, int) or not 0 <= domain_id <= MAX_DOMAIN_ID:
        raise CueSimError(f"ROS_DOMAIN_ID must be an integer in 0..{MAX_DOMAIN_ID}, got {domain_id!r}")
    return BASE_UDP_PORT + 2 * domain_id, BASE_UDP_PORT + 2 * domain_id + 1


def domain_udp_ports(environ: dict[str, str] | None = None) -> tuple[int, int]:
    """``udp_ports`` of the ROS_DOMAIN_ID in ``environ`` (default os.environ; unset or empty = 0)."""
    import os

    text = (os.environ if environ is None else environ).get("ROS_DOMAIN_ID", "").strip() or "0"
    try:
        domain = int(text)
    except ValueError:
        raise CueSimError(f"ROS_DOMAIN_ID must be an integer, got {text!r}") from None
    return udp_ports(domain)


# Where free_udp_ports looks: below the kernel's ephemeral range, which it never hands out on its
# own. A port taken from that range (bind to port 0) is free only at that instant: between the
# launcher's check and the node's bind, any process's outgoing socket (DDS opens many while a
# graph starts) may get it from the kernel (seen in CI: the bridge's bind failed, EADDRINUSE).
PORT_SEARCH_LOW = 20000
EPHEMERAL_RANGE_FILE = "/proc/sys/net/ipv4/ip_local_port_range"


def _ephemeral_low() -> int:
    try:
        with open(EPHEMERAL_RANGE_FILE, encoding="ascii") as stream:
            return int(stream.read().split()[0])
    except (OSError, ValueError, IndexError):
        return 32768  # Linux's default


def free_udp_ports(count: int) -> list[int]:
    """``count`` distinct UDP ports free on 127.0.0.1 now (for the emulator and the bridge), drawn
    at random below the kernel's ephemeral range (PORT_SEARCH_LOW and above), so that no socket
    the kernel numbers itself can take them before the nodes bind; ephemeral ones (port 0) where
    that range leaves no room."""
    low, high = PORT_SEARCH_LOW, _ephemeral_low()
    candidates = random.SystemRandom().sample(range(low, high), min(high - low, 200)) if high - low >= 10 * count else []
    ports: list[int] = []
    for port in candidates:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
            try:
                probe.bind(("127.0.0.1", port))
            except OSError:
                continue  # taken by someone who bound it on purpose
        ports.append(port)
        if len(ports) == count:
            return ports
    sockets = [socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(count)]
    try:
        for s in sockets:
            s.bind(("127.0.0.1", 0))
        return [s.getsockname()[1] for s in sockets]
    finally:
        for s in sockets:
            s.close()
