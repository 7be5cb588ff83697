"""scan_mcap: read an MCAP file record by record, whatever state it is in (the base of recover).

The file is walked from its start; every record whose structure checks (its fields span exactly
its length; a chunk's compressed data decompresses to its CRC) is kept. Where a record does not
check (a damaged header, a damaged length field, bytes overwritten, a tail cut short) the scan
looks for the next record whose structure checks on its own (a chunk, a schema, a channel, a
message index, a metadata record, the footer) and reports the bytes in between as damaged.

What comes back: every schema and channel found anywhere (in chunks, in the data section or in
the summary section's copies, so that a chunk whose channel records were lost still has its
channels), the messages of every intact chunk in file order, the metadata records, the byte
ranges that could not be read, and the messages known to be lost per channel (counted from the
message index records that follow a damaged chunk).
"""
from __future__ import annotations

import os
import re
import struct
import zlib
from dataclasses import dataclass, field
from io import BytesIO
from pathlib import Path

import zstandard
from mcap.data_stream import ReadDataStream
from mcap.records import (
    Channel,
    ChunkIndex,
    Message,
    MessageIndex,
    Metadata,
    Schema,
    Statistics,
)

MAGIC = b"\x89MCAP0\r\n"
_HEADER, _FOOTER, _SCHEMA, _CHANNEL, _MESSAGE, _CHUNK = 0x01, 0x02, 0x03, 0x04, 0x05, 0x06
_MESSAGE_INDEX, _CHUNK_INDEX, _STATISTICS, _METADATA, _DATA_END = 0x07, 0x08, 0x0B, 0x0C, 0x0F
_KNOWN = set(range(0x01, 0x10))
# Records whose structure is checked strongly enough to resynchronise on after damage.
_ANCHORS = re.compile(b"[\x02\x03\x04\x06\x07\x08\x0c]")
_COMPRESSIONS = ("", "zstd", "lz4")
_MESSAGE_HEAD = struct.Struct("<HIQQ")


@dataclass(frozen=True)
class DamagedRange:
    """Bytes [start, end) of the file that could not be read, and why."""

    start: int
    end: int
    reason: str

    def __str__(self) -> str:
        return f"bytes {self.start}-{self.end} ({self.end - self.start} B): {self.reason}"


@dataclass
class McapScan:
    """What `scan_mcap` found in one MCAP file."""

    path: Path
    size: int
    header_ok: bool = False
    footer_ok: bool = False
    summary_seen: bool = False
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    messages: list[Message] = field(default_factory=list)
    metadata: list[Metadata] = field(default_factory=list)
    damaged: list[DamagedRange] = field(default_factory=list)
    chunks_kept: int = 0
    chunks_damaged: int = 0
    lost_per_channel: dict[int, int] = field(default_factory=dict)
    summary_message_count: int | None = None

    @property
    def intact(self) -> bool:
        """Header, footer and summary present, nothing damaged."""
        return self.header_ok and self.footer_ok and self.summary_seen and not self.damaged

    def problems(self) -> list[str]:
        """Why the file is not intact (empty when it is)."""
        found: list[str] = []
        found.extend(str(d) for d in self.damaged)
        if not self.footer_ok:
            found.append("no MCAP footer (the recording was cut short)")
        elif not self.summary_seen:
            found.append("no MCAP summary")
        return found


class _Bad(Exception):
    """The bytes at a position are not a record whose structure checks."""


def _parse(kind: type, body: bytes, *args: int) -> object:
    stream = ReadDataStream(BytesIO(body))
    try:
        record = kind.read(stream, *args)  # type: ignore[attr-defined]
    except Exception as error:  # struct.error, UnicodeDecodeError, EndOfFile...
        raise _Bad(f"{kind.__name__}: {type(error).__name__}") from None
    if stream.count != len(body):
        raise _Bad(f"{kind.__name__}: fields do not span the record")
    return record


def _chunk_records(body: bytes) -> tuple[int, int, bytes]:
    """(uncompressed size, crc, decompressed records) of a chunk body; _Bad if it does not check.

    Layout: start u64, end u64, uncompressed_size u64, uncompressed_crc u32,
    compression (u32 length + str), records (u64 length + bytes).
    """
    if len(body) < 40:
        raise _Bad("chunk too short")
    size, crc, name_length = struct.unpack_from("<QII", body, 16)
    if name_length > 8:
        raise _Bad("chunk compression name")
    try:
        compression = body[32:32 + name_length].decode()
    except UnicodeDecodeError:
        raise _Bad("chunk compression name") from None
    if compression not in _COMPRESSIONS:
        raise _Bad("chunk compression name")
    at = 32 + name_length
    if at + 8 > len(body):
        raise _Bad("chunk too short")
    records_length = int(struct.unpack_from("<Q", body, at)[0])
    if at + 8 + records_length != len(body):
        raise _Bad("chunk lengths do not add up")
    return size, crc, body[at + 8:]


def _decompress(compression: str, data: bytes, size: int, crc: int) -> bytes:
    if compression == "zstd":
        out = zstandard.ZstdDecompressor().decompress(data, max_output_size=size)
    elif compression == "lz4":
        import lz4.frame  # type: ignore[import-untyped]  # only for lz4 chunks (not written by this project)

        out = lz4.frame.decompress(data)
    else:
        out = data
    if len(out) != size or (crc != 0 and zlib.crc32(out) != crc):
        raise ValueError("CRC mismatch")
    return out


def _inner_records(data: bytes) -> list[tuple[int, Schema | Channel | Message]]:
    """(offset in the uncompressed chunk, record) of the records of a chunk."""
    records: list[tuple[int, Schema | Channel | Message]] = []
    at = 0
    while at < len(data):
        if at + 9 > len(data):
            raise _Bad("record header cut short inside the chunk")
        opcode = data[at]
        length = int(struct.unpack_from("<Q", data, at + 1)[0])
        body = data[at + 9:at + 9 + length]
        if len(body) != length:
            raise _Bad("record cut short inside the chunk")
        if opcode == _SCHEMA:
            records.append((at, _mcap_record(Schema, body)))
        elif opcode == _CHANNEL:
            records.append((at, _mcap_record(Channel, body)))
        elif opcode == _MESSAGE:  # channel u16, sequence u32, log_time u64, publish_time u64, data
            if length < 22:
                raise _Bad("message record too short")
            channel_id, sequence, log_time, publish_time = _MESSAGE_HEAD.unpack_from(body)
            records.append((at, Message(channel_id=channel_id, sequence=sequence, log_time=log_time,
                                        publish_time=publish_time, data=body[22:])))
        at += 9 + length
    return records


def _mcap_record(kind: type, body: bytes, *args: int) -> Schema | Channel | Message:
    record = _parse(kind, body, *args)
    assert isinstance(record, (Schema, Channel, Message))
    return record


class _Scanner:
    def __init__(self, path: Path, data: bytes):
        self.data = data
        self.scan = McapScan(path, len(data))
        self.last_chunk: int | None = None  # offset of the chunk the next message indexes describe
        self.kept_chunks: set[int] = set()
        self.damaged_chunks: list[int] = []
        self.chunk_indexes: list[ChunkIndex] = []
        self.summary_trusted = False  # its CRC checked: its chunk indexes count the lost messages
        self.message_indexes: dict[int, MessageIndex] = {}  # by file offset
        self.indexes_after: dict[int, list[int]] = {}  # chunk offset -> its message index offsets
        # chunk offset -> {offset of a message in the chunk: (channel id, log time)}
        self.chunk_messages: dict[int, dict[int, tuple[int, int]]] = {}

    def run(self) -> McapScan:
        data, scan = self.data, self.scan
        scan.header_ok = data[:8] == MAGIC
        if not scan.header_ok:
            scan.damaged.append(DamagedRange(0, min(8, len(data)), "the MCAP magic is damaged"))
        pos = 8
        while pos < len(data):
            if pos == len(data) - 8 and data[pos:] == MAGIC and scan.footer_ok:
                break
            try:
                pos = self.record_at(pos, anchored=False)
                continue
            except _Bad as error:
                reason = str(error)
            resume = self.resync(pos + 1)
            if resume is None:
                reason += "; nothing readable after it (cut short)"
            end = len(data) if resume is None else resume
            scan.damaged.append(DamagedRange(pos, end, reason))
            self.last_chunk = None
            pos = end
        self.count_lost()
        return scan

    def count_lost(self) -> None:
        """Messages lost per channel: from the summary's chunk indexes when there are some (their
        message index records name every message of a lost chunk), else from the message index
        records that follow a damaged chunk in the data section."""
        scan = self.scan
        counted: set[int] = set()
        for index in self.chunk_indexes if self.summary_trusted else []:
            start = int(index.chunk_start_offset)
            if start in self.kept_chunks:
                continue
            if not any(d.start <= start < d.end for d in scan.damaged):
                continue
            counted.add(start)
            for offset in index.message_index_offsets.values():
                self._count(self.message_indexes.get(int(offset)))
        for start in self.damaged_chunks:
            if start not in counted:
                for offset in self.indexes_after.get(start, []):
                    self._count(self.message_indexes.get(offset))

    def _count(self, record: MessageIndex | None) -> None:
        if record is not None:
            lost = self.scan.lost_per_channel
            lost[record.channel_id] = lost.get(record.channel_id, 0) + len(record.records)

    def resync(self, start: int) -> int | None:
        for match in _ANCHORS.finditer(self.data, start):
            try:
                self.record_at(match.start(), anchored=True, dry_run=True)
            except _Bad:
                continue
            return match.start()
        return None

    def record_at(self, pos: int, *, anchored: bool, dry_run: bool = False) -> int:
        """Read the record at `pos` and return the position after it; _Bad if it does not check."""
        data, scan = self.data, self.scan
        if pos + 9 > len(data):
            raise _Bad("a record header cut short")
        opcode = data[pos]
        if opcode not in _KNOWN:
            raise _Bad(f"unknown opcode 0x{opcode:02x}")
        length = int(struct.unpack_from("<Q", data, pos + 1)[0])
        end = pos + 9 + length
        if end > len(data):
            raise _Bad(f"record 0x{opcode:02x} of {length} B runs past the end of the file")
        body = data[pos + 9:end]
        if opcode == _CHUNK:
            size, crc, compressed = _chunk_records(body)
            if dry_run:
                return end
            name_length = int(struct.unpack_from("<I", body, 28)[0])
            compression = body[32:32 + name_length].decode()
            try:
                inner = _inner_records(_decompress(compression, compressed, size, crc))
            except (_Bad, ValueError, zstandard.ZstdError, RuntimeError, OSError) as error:
                scan.chunks_damaged += 1
                scan.damaged.append(DamagedRange(pos, end, f"damaged chunk ({error})"))
                self.damaged_chunks.append(pos)
                self.last_chunk = pos
                return end
            scan.chunks_kept += 1
            self.kept_chunks.add(pos)
            self.last_chunk = pos
            self.chunk_messages[pos] = placed = {}
            for offset, item in inner:
                if isinstance(item, Schema):
                    scan.schemas.setdefault(item.id, item)
                elif isinstance(item, Channel):
                    scan.channels.setdefault(item.id, item)
                else:
                    scan.messages.append(item)
                    placed[offset] = (item.channel_id, item.log_time)
            return end
        if opcode == _FOOTER:
            if length != 20 or data[end:end + 8] != MAGIC or end + 8 != len(data):
                raise _Bad("footer")
            if not dry_run:
                scan.footer_ok = True
                summary_start, _, summary_crc = (int(v) for v in struct.unpack_from("<QQI", body))
                # the CRC of the summary section and the footer up to the CRC field (MCAP spec)
                if summary_crc and 0 < summary_start < pos and \
                        zlib.crc32(data[summary_start:pos + 25]) != summary_crc:
                    scan.damaged.append(DamagedRange(summary_start, end, "summary CRC mismatch"))
                else:
                    self.summary_trusted = summary_crc != 0 and 0 < summary_start < pos
            return end
        if opcode == _DATA_END and length == 4 and not dry_run:
            crc = int(struct.unpack_from("<I", body)[0])
            if crc and zlib.crc32(data[:pos]) != crc:
                scan.damaged.append(DamagedRange(0, pos, "data section CRC mismatch"))
        parsers: dict[int, tuple[type, tuple[int, ...]]] = {
            _SCHEMA: (Schema, ()), _CHANNEL: (Channel, ()), _METADATA: (Metadata, ()),
            _CHUNK_INDEX: (ChunkIndex, ()),
            _STATISTICS: (Statistics, ()), _MESSAGE: (Message, (length,))}
        record: object | None
        if opcode == _MESSAGE_INDEX:  # channel u16, entries length u32, (log_time u64, offset u64)...
            if length < 6:
                raise _Bad("message index too short")
            channel_id, entries = struct.unpack_from("<HI", body)
            if entries % 16 or 6 + entries != length:
                raise _Bad("message index lengths do not add up")
            record = MessageIndex(channel_id, list(struct.iter_unpack("<QQ", body[6:])))
        elif opcode in parsers:
            kind, args = parsers[opcode]
            record = _parse(kind, body, *args)
        else:  # header, attachments, indexes of them, summary offsets, data end: length only
            if anchored:
                raise _Bad("not an anchor")
            if end != len(data) - 8 and not self._plausible(end):
                raise _Bad(f"record 0x{opcode:02x} is not followed by a record")
            record = None
        if dry_run:
            return end
        if isinstance(record, Schema):
            scan.schemas.setdefault(record.id, record)
        elif isinstance(record, Channel):
            scan.channels.setdefault(record.id, record)
        elif isinstance(record, Metadata):
            scan.metadata.append(record)
        elif isinstance(record, Message):
            scan.messages.append(record)
        elif isinstance(record, MessageIndex):
            self.message_indexes[pos] = record
            if self.last_chunk is not None:
                self.indexes_after.setdefault(self.last_chunk, []).append(pos)
                expected = self.chunk_messages.get(self.last_chunk)
                # an index is not CRC-checked: it must name the messages of its intact chunk
                if expected is not None and any(expected.get(offset) != (record.channel_id, log_time)
                                              for log_time, offset in record.records):
                    scan.damaged.append(DamagedRange(pos, end, "a message index that does not "
                                                               "match its chunk"))
        elif isinstance(record, (ChunkIndex, Statistics)):
            scan.summary_seen = True
            if isinstance(record, ChunkIndex):
                self.chunk_indexes.append(record)
            if isinstance(record, Statistics):
                scan.summary_message_count = int(record.message_count)
        return end

    def _plausible(self, pos: int) -> bool:
        if pos + 9 > len(self.data) or self.data[pos] not in _KNOWN:
            return False
        length = int(struct.unpack_from("<Q", self.data, pos + 1)[0])
        return pos + 9 + length <= len(self.data)


def scan_mcap(path: str | os.PathLike[str]) -> McapScan:
    """Scan the MCAP file `path` (see the module docstring); OSError if it cannot be read."""
    path = Path(path)
    return _Scanner(path, path.read_bytes()).run()
