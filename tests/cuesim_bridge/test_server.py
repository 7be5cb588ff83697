"""EmulatorServer without DDS: UDP on loopback -> PlatformEmulator -> the motions of each tick."""
from __future__ import annotations

import socket
import time

import numpy as np

from cuesim_bridge import PlatformEmulator, encode_command
from cuesim_bridge.link import UdpLink
from cuesim_bridge.protocol import TYPE_COMMAND
from cuesim_bridge.server import EmulatorServer

TICK_NS = 2_000_000


def _server(peer: socket.socket, **settings: object) -> tuple[EmulatorServer, list[str]]:
    warnings: list[str] = []
    link = UdpLink("127.0.0.1", 0, "127.0.0.1", peer.getsockname()[1], TYPE_COMMAND)
    return EmulatorServer(PlatformEmulator(), link, warn=warnings.append, **settings), warnings  # type: ignore[arg-type]


def _pose(n: int) -> np.ndarray:
    return np.array([0.0, 0.0, 0.0, 0.01 * np.sin(0.3 * n), 0.0, 0.0])


def test_motions_equal_the_in_process_emulator_and_lead_publishes_ahead() -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as peer:
        peer.bind(("127.0.0.1", 0))
        server, _ = _server(peer, lead_ns=10 * TICK_NS, command_timeout_s=2.0)
        target = ("127.0.0.1", server.link.port)
        for n in range(20):
            peer.sendto(encode_command(n, n * 30_000_000, _pose(n)), target)
        time.sleep(0.05)
        stamps, motions = [], []
        for k in range(0, 200, 5):
            for motion in server.on_clock(k * TICK_NS):
                stamps.append(motion.stamp_ns)
                motions.append(motion)
        reference = PlatformEmulator()
        for n in range(20):
            reference.command(n * 0.03, _pose(n))
        assert stamps == [k * TICK_NS for k in range(len(stamps))] and stamps[-1] == 205 * TICK_NS
        for motion in motions:
            expected = reference.motion(motion.stamp_ns / 1e9)
            assert np.array_equal(motion.quaternion_xyzw, expected.quaternion_xyzw)
        assert server.counts["missed"] == server.counts["late"] == 0 and server.counts["measured_sent"] == 14
        assert list(server.on_clock(0)) == [] and server.counts["clock_backwards"] == 1


def test_lost_commands_are_missed_and_the_pending_table_is_bounded() -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as peer:
        peer.bind(("127.0.0.1", 0))
        server, warnings = _server(peer, command_timeout_s=5.0, max_ahead_ns=2_000_000_000)
        target = ("127.0.0.1", server.link.port)
        for n in range(20):
            if n not in (3, 4):
                peer.sendto(encode_command(n, n * 30_000_000, _pose(n)), target)
        for k in range(50):
            peer.sendto(encode_command(100 + k, (3 + k) * 1_000_000_000, _pose(0)), target)
        time.sleep(0.05)
        start = time.monotonic()
        for k in range(150):
            list(server.on_clock(k * TICK_NS))
        assert time.monotonic() - start < 4.0  # no wait for a command a later one showed lost
        assert server.counts["missed"] == 2 and server.counts["waits"] == 0
        assert server.counts["far_future"] == 50 and len(server.pending) == 10  # 0.33 .. 0.57 s still ahead
        assert any("never arrived" in text for text in warnings)
