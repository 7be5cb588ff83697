"""The UDP packet format between ``cuesim_bridge_node`` and the platform (``cuesim_emulator``).

One datagram = one packet of exactly 68 bytes, little-endian (``struct`` format ``<4sBBHIq6d``):

| offset | size | field      | type    | meaning |
|-------:|-----:|------------|---------|---------|
| 0      | 4    | magic      | bytes   | b"CSIM" |
| 4      | 1    | version    | uint8   | 1 |
| 5      | 1    | type       | uint8   | 1 = COMMAND (bridge -> platform: desired pose), 2 = MEASURED (platform -> bridge: measured pose) |
| 6      | 2    | reserved   | uint16  | 0 |
| 8      | 4    | sequence   | uint32  | sender's packet counter (wraps) |
| 12     | 8    | stamp_ns   | int64   | sim time the pose belongs to, ns, >= 0 |
| 20     | 48   | pose       | 6 x f64 | x, y, z [m], roll, pitch, yaw [rad] of the platform centre |

Anything else (other size, magic, version, type, reserved != 0, negative stamp, non-finite pose)
is malformed: ``decode_*`` raise ``ProtocolError`` saying which field was wrong.
"""
from __future__ import annotations

import math
import struct
from typing import NamedTuple

import numpy as np

from .errors import ProtocolError

MAGIC = b"CSIM"
VERSION = 1
TYPE_COMMAND = 1
TYPE_MEASURED = 2
_TYPE_NAMES = {TYPE_COMMAND: "COMMAND", TYPE_MEASURED: "MEASURED"}
_FORMAT = struct.Struct("<4sBBHIq6d")
PACKET_SIZE = _FORMAT.size  # 68


class Packet(NamedTuple):
    """A decoded packet: type (TYPE_*), sequence (uint32), stamp_ns (int), pose (6,) float array."""

    type: int
    sequence: int
    stamp_ns: int
    pose: np.ndarray


def _encode(packet_type: int, sequence: int, stamp_ns: int, pose) -> bytes:
    values = [float(v) for v in pose]
    if len(values) != 6:
        raise ProtocolError(f"pose must have 6 values, got {len(values)}")
    if not all(math.isfinite(v) for v in values):
        raise ProtocolError(f"pose must be finite, got {values}")
    if not 0 <= int(sequence) <= 0xFFFFFFFF:
        raise ProtocolError(f"sequence must be a uint32, got {sequence}")
    if not 0 <= int(stamp_ns) < 2 ** 63:
        raise ProtocolError(f"stamp_ns must be a non-negative int64, got {stamp_ns}")
    return _FORMAT.pack(MAGIC, VERSION, packet_type, 0, int(sequence), int(stamp_ns), *values)


def encode_command(sequence: int, stamp_ns: int, pose) -> bytes:
    """COMMAND packet: the desired platform pose for sim time stamp_ns."""
    return _encode(TYPE_COMMAND, sequence, stamp_ns, pose)


def encode_measured(sequence: int, stamp_ns: int, pose) -> bytes:
    """MEASURED packet: the platform pose measured at sim time stamp_ns."""
    return _encode(TYPE_MEASURED, sequence, stamp_ns, pose)


def decode_packet(data: bytes, expected_type: int | None = None) -> Packet:
    """Decode one datagram; ProtocolError names the first malformed field."""
    if len(data) != PACKET_SIZE:
        raise ProtocolError(f"packet size must be {PACKET_SIZE} bytes, got {len(data)}")
    magic, version, packet_type, reserved, sequence, stamp_ns, *values = _FORMAT.unpack(data)
    if magic != MAGIC:
        raise ProtocolError(f"bad magic {magic!r}, expected {MAGIC!r}")
    if version != VERSION:
        raise ProtocolError(f"unsupported version {version}, expected {VERSION}")
    if packet_type not in _TYPE_NAMES:
        raise ProtocolError(f"unknown packet type {packet_type}, expected one of {sorted(_TYPE_NAMES)}")
    if expected_type is not None and packet_type != expected_type:
        raise ProtocolError(f"packet type {_TYPE_NAMES[packet_type]}, expected {_TYPE_NAMES[expected_type]}")
    if reserved != 0:
        raise ProtocolError(f"reserved field must be 0, got {reserved}")
    if stamp_ns < 0:
        raise ProtocolError(f"stamp_ns must be >= 0, got {stamp_ns}")
    pose = np.array(values)
    if not np.all(np.isfinite(pose)):
        raise ProtocolError(f"pose must be finite, got {pose.tolist()}")
    return Packet(packet_type, sequence, stamp_ns, pose)


def decode_command(data: bytes) -> Packet:
    """Decode a COMMAND packet (any other type is malformed here)."""
    return decode_packet(data, TYPE_COMMAND)


def decode_measured(data: bytes) -> Packet:
    """Decode a MEASURED packet (any other type is malformed here)."""
    return decode_packet(data, TYPE_MEASURED)
