"""kill -9 while writing, then `pa10 bag recover`: the chunks on disk come back as a valid bag."""
import json
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from mcap.reader import make_reader

from pa10_bags import BagError, BagWriter, read_bag, recover_bag, schema
from pa10_bringup.cli import main

CONFIG = {"controller": "PD", "platform": "sin_r2p0", "arm": "sine", "seed": 11}

WRITER_SCRIPT = """
import json, sys, numpy as np
from pa10_bags import BagWriter, schema
bag = BagWriter(sys.argv[1], chunk_size=8192)
bag.write_config(json.loads(sys.argv[2]), 0)
k = 0
while True:  # until killed
    ns = k * 2_000_000
    bag.write_message("/pa10/joint_states", schema.joint_state(
        ns, ("S1", "S2", "E1", "E2", "W1", "W2"), np.full(6, k * 1e-3)), ns, ns)
    k += 1
"""


def killed_bag(path):
    process = subprocess.Popen([sys.executable, "-c", WRITER_SCRIPT, str(path), json.dumps(CONFIG)])
    try:
        mcap = path / f"{path.name}_0.mcap"
        deadline = time.monotonic() + 60
        while not (mcap.exists() and mcap.stat().st_size > 60_000):
            assert process.poll() is None, "the writer died on its own"
            assert time.monotonic() < deadline, "the writer wrote nothing"
            time.sleep(0.05)
    finally:
        process.send_signal(signal.SIGKILL)
        process.wait(timeout=30)
    return path


def test_kill_9_then_recover(tmp_path, capsys):
    path = killed_bag(tmp_path / "killed")
    assert not (path / "metadata.yaml").exists()
    with pytest.raises(BagError, match="recover"):
        read_bag(path)
    assert main(["bag", "recover", str(path)]) == 0
    assert "Recovered" in capsys.readouterr().out
    bag = read_bag(path)
    js = bag.joint_states("/pa10/joint_states")
    n = js.stamp_ns.size
    assert n > 1000  # > 60 kB of chunks: well over a thousand messages
    # every message before the lost chunk in progress, in order, none missing
    np.testing.assert_array_equal(js.stamp_ns, np.arange(n) * 2_000_000)
    np.testing.assert_allclose(js.position[:, 0], np.arange(n) * 1e-3)
    assert bag.config == CONFIG  # the configuration survives through its message
    assert bag.message_counts["/pa10/joint_states"] == n
    with open(next(path.glob("*.mcap")), "rb") as stream:
        assert make_reader(stream).get_summary().statistics.message_count == n + 1


def test_recover_skips_a_damaged_chunk(tmp_path):
    path = tmp_path / "damaged"
    with BagWriter(path, chunk_size=2048) as bag:
        for k in range(600):
            bag.write_message("/pa10/joint_states", schema.joint_state(
                k * 2_000_000, ("S1",), (float(k),)), k)
    mcap = next(path.glob("*.mcap"))
    with open(mcap, "rb") as stream:
        chunks = make_reader(stream).get_summary().chunk_indexes
    data = bytearray(mcap.read_bytes())
    end = chunks[2].chunk_start_offset + chunks[2].chunk_length
    data[end - 40:end - 8] = bytes(32)
    mcap.write_bytes(bytes(data))
    report = recover_bag(path)
    assert report.chunks_damaged == 1 and report.chunks_kept == len(chunks) - 1
    stamps = read_bag(path).joint_states("/pa10/joint_states").stamp_ns
    assert 0 < stamps.size < 600 and np.all(np.diff(stamps) > 0)


def test_recover_refuses_what_is_not_a_bag(tmp_path, capsys):
    with pytest.raises(BagError, match="not a bag directory"):
        recover_bag(tmp_path / "none")
    (tmp_path / "empty").mkdir()
    with pytest.raises(BagError, match="expected one .mcap file, found 0"):
        recover_bag(tmp_path / "empty")
    (tmp_path / "fake").mkdir()
    (tmp_path / "fake" / "fake_0.mcap").write_bytes(b"not an mcap file at all")
    with pytest.raises(BagError, match="bad magic"):
        recover_bag(tmp_path / "fake")
    assert main(["bag", "recover", str(tmp_path / "fake")]) == 1
    assert "bad magic" in capsys.readouterr().err
