"""The platform's network link: a UDP socket that accepts packets only from its configured peer.

Datagrams from any other address are counted (``foreign``) and dropped; datagrams from the peer
that ``protocol`` rejects are counted (``malformed``) and dropped; nothing raises on bad input
from the network. Wall-clock time is used only to bound a wait, never to compute a result.
"""
from __future__ import annotations

import errno
import select
import socket
import time
from dataclasses import dataclass

from .errors import CueSimError, ProtocolError
from .protocol import Packet, decode_packet

_MAX_DATAGRAM = 65535


@dataclass
class LinkCounts:
    """Datagrams received and what happened to them."""

    received: int = 0
    accepted: int = 0
    malformed: int = 0
    foreign: int = 0
    sent: int = 0

    def as_dict(self) -> dict[str, int]:
        return dict(self.__dict__)


class UdpLink:
    """One end of the link.

    Args:
        host, port: local address to bind (port 0: an ephemeral port, see ``port``).
        peer_host, peer_port: the only sender accepted, and where ``send`` goes
            (peer_port 0: any port of peer_host is accepted, replies go to the last accepted sender).
        expected_type: packet type this end receives (``protocol.TYPE_*``); other types are malformed.
    """

    def __init__(self, host: str, port: int, peer_host: str, peer_port: int, expected_type: int):
        for name, value in (("port", port), ("peer_port", peer_port)):
            if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= 65535:
                raise CueSimError(f"{name} must be an int in 0..65535, got {value!r}")
        try:
            self.peer_ip = socket.gethostbyname(peer_host)
        except OSError as error:
            raise CueSimError(f"peer_host {peer_host!r} does not resolve: {error}") from error
        self.peer_port = peer_port
        self.expected_type = expected_type
        self._reply_to = (self.peer_ip, peer_port) if peer_port else None
        self.counts = LinkCounts()
        self.last_error = ""
        self._socket = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            self._socket.bind((host, port))
        except OSError as error:
            self._socket.close()
            hint = (" (another graph on this host? give each graph its own ROS_DOMAIN_ID, whose ports are"
                    " 47800 + 2 d and 47801 + 2 d, or set the port parameters)" if error.errno == errno.EADDRINUSE else "")
            raise CueSimError(f"cannot bind UDP {host}:{port}: {error.strerror or error}{hint}") from error
        self._socket.setblocking(False)
        self.host, self.port = self._socket.getsockname()

    def close(self) -> None:
        self._socket.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def send(self, data: bytes) -> bool:
        """Send one datagram to the peer; False if no peer address is known yet or the OS refused."""
        if self._reply_to is None:
            return False
        try:
            self._socket.sendto(data, self._reply_to)
        except OSError as error:           # e.g. ICMP port unreachable reported on the next send
            self.last_error = f"send: {error}"
            return False
        self.counts.sent += 1
        return True

    def receive(self) -> list[Packet]:
        """Every valid packet waiting in the socket, in arrival order (never blocks)."""
        packets = []
        while True:
            try:
                data, address = self._socket.recvfrom(_MAX_DATAGRAM)
            except (BlockingIOError, InterruptedError):
                return packets
            except OSError as error:       # ICMP errors of earlier sends surface here on Linux
                self.last_error = f"receive: {error}"
                continue
            self.counts.received += 1
            if address[0] != self.peer_ip or (self.peer_port and address[1] != self.peer_port):
                self.counts.foreign += 1
                self.last_error = f"foreign sender {address[0]}:{address[1]}"
                continue
            try:
                packet = decode_packet(data, self.expected_type)
            except ProtocolError as error:
                self.counts.malformed += 1
                self.last_error = f"malformed packet from {address[0]}:{address[1]}: {error}"
                continue
            self.counts.accepted += 1
            if not self.peer_port:
                self._reply_to = address
            packets.append(packet)

    def wait(self, timeout_s: float) -> bool:
        """Block until a datagram is readable or timeout_s (wall clock) passed; True if readable."""
        deadline = time.monotonic() + max(0.0, timeout_s)
        while True:
            remaining = deadline - time.monotonic()
            readable, _, _ = select.select([self._socket], [], [], max(0.0, remaining))
            if readable:
                return True
            if remaining <= 0.0:
                return False
