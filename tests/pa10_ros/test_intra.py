"""pa10_ros.intra: in a composed process (the composed Fast DDS profile, intra_process=True) every
message between its nodes arrives once, in publish order, in memory; readers of other processes
get it through DDS; QoS and latching behave as DDS's. The probe is its own process: Fast DDS
reads its profile once per process, and this one's participants match their own endpoints."""
from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
import rclpy
from rclpy.serialization import deserialize_message, serialize_message
from std_msgs.msg import Int32, String

from pa10_ros import LeanExecutor
from pa10_ros.dds import COMPOSED_PROFILES_FILE, PROFILES_VARIABLE

HERE = Path(__file__).parent
N = 50
pytestmark = pytest.mark.timeout(90)


def probe(external: bool) -> subprocess.Popen:
    env = {**os.environ, PROFILES_VARIABLE: str(COMPOSED_PROFILES_FILE)}
    return subprocess.Popen([sys.executable, str(HERE / "intra_probe.py"), str(N), "1" if external else "0"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)


def result(process: subprocess.Popen, timeout_s: float = 60.0) -> dict:
    out, err = process.communicate(timeout=timeout_s)
    assert process.returncode == 0, err
    return json.loads(out.strip().splitlines()[-1])


def published_order() -> list[int]:
    return [value for i in range(N) for value in (i, N + i)]  # an object, then bytes, per step


def test_messages_between_the_nodes_of_a_process_arrive_once_in_order_without_dds() -> None:
    got = result(probe(external=False))
    assert got["matched_outside"] == 0  # its own readers are not matched: DDS is not used at all
    assert got["raw"] == published_order()  # once each: no second copy through DDS
    assert got["objects"] == published_order()
    assert got["delivered"] >= 4 * N


def test_a_raw_reader_gets_the_payload_padded_to_four_bytes_as_through_dds() -> None:
    """RTPS carries serialized data in multiples of 4 bytes: a raw reader of another process gets
    the CDR bytes with up to 3 zeros after them (a recorder writes those), and so does one in the
    process (tests/pa10_bringup/test_graph.py compares such bags byte for byte)."""
    got = result(probe(external=False))
    cdr = bytes(serialize_message(String(data="ab")))
    assert len(cdr) == 11
    assert got["text"] == [(cdr + b"\0").hex()]
    assert deserialize_message(bytes.fromhex(got["text"][0]), String).data == "ab"


def test_a_start_up_wait_counts_the_processs_own_readers_and_writers() -> None:
    """DDS does not match a composed process's own endpoints (the composed profile), so a wait for
    subscribers or publishers (pa10_ros.StartupGate, the sim's start-up) counts those it delivers
    to in memory too: what the same wait counts when the nodes are separate processes."""
    got = result(probe(external=False))
    assert got["matched_outside"] == 0
    assert got["counted"] == {"subscriptions": 2, "publishers": 1}  # the raw and the object readers; the sender


def test_qos_that_dds_would_not_match_is_not_linked() -> None:
    got = result(probe(external=False))
    assert got["lossy"] == []  # a best-effort writer, a reliable reader: incompatible in DDS too


def test_a_late_latched_subscription_gets_the_last_message_and_a_volatile_one_nothing() -> None:
    got = result(probe(external=False))
    assert got["latched_late"] == ["latest"]  # depth 1: what a late transient_local reader gets
    assert got["volatile_late"] == []


def test_a_reader_in_another_process_gets_every_message_through_dds(context) -> None:
    node = rclpy.create_node("outside", context=context)
    got: list[int] = []
    node.create_subscription(Int32, "numbers", lambda m: got.append(m.data), 1000)
    executor = LeanExecutor(context=context)
    executor.add_node(node)
    process = probe(external=True)
    deadline = time.monotonic() + 60.0
    while process.poll() is None and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    inside = result(process)
    end = time.monotonic() + 2.0
    while len(got) < 2 * N and time.monotonic() < end:
        executor.spin_once(timeout_sec=0.05)
    assert inside["matched_outside"] == 1
    assert got == published_order()
    assert inside["raw"] == published_order()  # and the process's own readers still once each
    node.destroy_node()
