"""UdpLink over real loopback UDP: peer filtering, malformed packets, counts, never raising."""
import socket
import time

import numpy as np
import pytest

from cuesim_bridge import TYPE_COMMAND, CueSimError, encode_command, encode_measured
from cuesim_bridge.link import UdpLink

POSE = np.array([0.0, 0.0, 0.0, 0.1, 0.0, 0.0])


@pytest.fixture
def sockets():
    peer, stranger = (socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(2))
    peer.bind(("127.0.0.1", 0))
    stranger.bind(("127.0.0.1", 0))
    yield peer, stranger
    peer.close()
    stranger.close()


def _receive_all(link, expected, timeout=2.0):
    got, end = [], time.monotonic() + timeout
    while link.counts.received < expected and time.monotonic() < end:
        link.wait(0.05)
        got += link.receive()
    return got


def test_accepts_only_the_peer_and_counts_the_rest(sockets):
    peer, stranger = sockets
    with UdpLink("127.0.0.1", 0, "127.0.0.1", peer.getsockname()[1], TYPE_COMMAND) as link:
        target = ("127.0.0.1", link.port)
        peer.sendto(encode_command(1, 30_000_000, POSE), target)
        stranger.sendto(encode_command(2, 60_000_000, POSE), target)       # foreign
        peer.sendto(b"garbage", target)                                       # malformed: size
        peer.sendto(encode_measured(3, 90_000_000, POSE), target)            # malformed: wrong type
        peer.sendto(encode_command(4, 120_000_000, POSE)[:-8] + b"\xff" * 8, target)  # NaN yaw
        packets = _receive_all(link, 5)
        assert [p.stamp_ns for p in packets] == [30_000_000]
        assert link.counts.as_dict() == {"received": 5, "accepted": 1, "malformed": 3, "foreign": 1, "sent": 0}
        assert link.send(b"reply")
        assert peer.recv(100) == b"reply"


def test_peer_port_zero_replies_to_the_last_sender(sockets):
    peer, _ = sockets
    with UdpLink("127.0.0.1", 0, "127.0.0.1", 0, TYPE_COMMAND) as link:
        assert not link.send(b"nobody yet")
        peer.sendto(encode_command(1, 0, POSE), ("127.0.0.1", link.port))
        assert len(_receive_all(link, 1)) == 1
        assert link.send(b"hello")
        assert peer.recv(100) == b"hello"


def test_bad_configuration_raises():
    with pytest.raises(CueSimError, match="port"):
        UdpLink("127.0.0.1", 70000, "127.0.0.1", 1, TYPE_COMMAND)
    with pytest.raises(CueSimError, match="peer_host"):
        UdpLink("127.0.0.1", 0, "no.such.host.invalid", 1, TYPE_COMMAND)
    with UdpLink("127.0.0.1", 0, "127.0.0.1", 1, TYPE_COMMAND) as taken:
        with pytest.raises(CueSimError, match="cannot bind"):
            UdpLink("127.0.0.1", taken.port, "127.0.0.1", 1, TYPE_COMMAND)


def test_wait_times_out_without_data():
    with UdpLink("127.0.0.1", 0, "127.0.0.1", 1, TYPE_COMMAND) as link:
        assert link.wait(0.01) is False
        assert link.receive() == []
