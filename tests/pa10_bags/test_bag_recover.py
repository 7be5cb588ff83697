"""`pa10 bag recover`: the source bag is only read; what can be saved goes to a NEW bag.

kill -9 while writing, a damaged header, a damaged chunk holding the channel records, garbage,
a full disk: each either gives a valid bag with every intact message and a report of what was
lost, or one clear line, exit 1 and no file left behind.
"""
import errno
import hashlib
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from mcap.reader import make_reader

import pa10_bags.writer
from pa10_bags import BagError, BagWriter, read_bag, recover_bag, scan_mcap, schema
from pa10_bringup.cli import main

CONFIG = {"controller": "PD", "platform": "sin_r2p0", "arm": "sine", "seed": 11}
NAMES = ("S1", "S2", "E1", "E2", "W1", "W2")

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


def fingerprint(path):
    """Every file of a directory with its content hash: what "unchanged" means here."""
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(path.iterdir())}


def two_topic_bag(path, n=600, chunk_size=2048):
    """/pa10/joint_states and /pa10/command, n messages each, the configuration first."""
    with BagWriter(path, chunk_size=chunk_size) as bag:
        bag.write_config(CONFIG, 0)
        for k in range(n):
            ns = k * 2_000_000
            bag.write_message("/pa10/joint_states", schema.joint_state(ns, NAMES, np.full(6, float(k))), ns, ns)
            bag.write_message("/pa10/command", schema.joint_state(ns, NAMES, (), (), np.full(6, -float(k))), ns, ns)
    return path


def chunk_indexes(path):
    with open(next(path.glob("*.mcap")), "rb") as stream:
        return make_reader(stream).get_summary().chunk_indexes


def damage(path, start, end, fill=b"\x00"):
    mcap = next(path.glob("*.mcap"))
    data = bytearray(mcap.read_bytes())
    data[start:end] = fill * (end - start)
    mcap.write_bytes(bytes(data))


def test_kill_9_then_recover_into_a_new_bag(tmp_path, capsys):
    path = killed_bag(tmp_path / "killed")
    assert not (path / "metadata.yaml").exists()
    before = fingerprint(path)
    with pytest.raises(BagError, match="recover"):
        read_bag(path)
    assert main(["bag", "recover", str(path)]) == 0
    out = capsys.readouterr().out
    assert "Recovered" in out and "killed.recovered" in out and "is unchanged" in out
    assert "Not recovered" in out and "cut short" in out  # the chunk in progress
    assert fingerprint(path) == before  # the source is untouched
    recovered = tmp_path / "killed.recovered"
    assert sorted(p.name for p in recovered.iterdir()) == ["killed.recovered_0.mcap", "metadata.yaml"]
    bag = read_bag(recovered)
    js = bag.joint_states("/pa10/joint_states")
    n = js.stamp_ns.size
    assert n > 1000  # > 60 kB of chunks: well over a thousand messages
    # every message before the lost chunk in progress, in order, none missing
    np.testing.assert_array_equal(js.stamp_ns, np.arange(n) * 2_000_000)
    np.testing.assert_allclose(js.position[:, 0], np.arange(n) * 1e-3)
    assert bag.config == CONFIG  # the configuration survives through its message
    with open(next(recovered.glob("*.mcap")), "rb") as stream:
        assert make_reader(stream).get_summary().statistics.message_count == n + 1
    # a second recover does not write over the first
    assert main(["bag", "recover", str(path)]) == 1
    assert "exists already" in capsys.readouterr().err


def test_a_damaged_chunk_with_the_channel_records_loses_only_its_own_messages(tmp_path, capsys):
    path = two_topic_bag(tmp_path / "bag")
    chunks = chunk_indexes(path)
    # chunk 0 holds the configuration (written out at once), chunk 1 the schema and channel
    # records of both topics and their first messages
    second = chunks[1]
    end = second.chunk_start_offset + second.chunk_length
    damage(path, end - 60, end - 20)
    before = fingerprint(path)
    report = recover_bag(path)
    assert fingerprint(path) == before
    assert report.chunks_damaged == 1 and report.chunks_kept == len(chunks) - 1
    bag = read_bag(report.path)
    assert bag.config == CONFIG
    for topic in ("/pa10/joint_states", "/pa10/command"):
        kept = bag.joint_states(topic).stamp_ns
        # every message of the other chunks is there (the summary's channel records were used),
        # and the lost ones are counted exactly (the summary's chunk and message indexes)
        assert 0 < report.lost_per_topic[topic] < 100
        assert kept.size + report.lost_per_topic[topic] == 600, topic
        np.testing.assert_array_equal(kept, np.arange(600 - kept.size, 600) * 2_000_000)
    assert report.damaged == [d for d in report.damaged if d.start == second.chunk_start_offset]
    assert main(["bag", "recover", str(path), "--out", str(tmp_path / "again")]) == 0
    out = capsys.readouterr().out
    assert f"bytes {second.chunk_start_offset}-{end}" in out and "damaged chunk" in out
    assert "/pa10/command: " in out and "messages lost" in out


def test_without_a_summary_the_lost_messages_are_counted_from_the_data_section(tmp_path):
    path = two_topic_bag(tmp_path / "bag")
    chunks = chunk_indexes(path)
    mcap = next(path.glob("*.mcap"))
    summary_start = chunks[-1].chunk_start_offset + chunks[-1].chunk_length + 2000
    data = mcap.read_bytes()
    mcap.write_bytes(data[:summary_start])  # cut in the data section's tail: no summary
    end = chunks[3].chunk_start_offset + chunks[3].chunk_length
    damage(path, end - 60, end - 20)
    report = recover_bag(path)
    counts = read_bag(report.path).message_counts
    assert report.cut_short and report.chunks_damaged == 1
    assert sum(report.lost_per_topic.values()) > 0
    assert set(report.lost_per_topic) <= {"/pa10/joint_states", "/pa10/command"}
    for topic in ("/pa10/joint_states", "/pa10/command"):
        assert counts[topic] + report.lost_per_topic.get(topic, 0) <= 600


def test_a_damaged_32_byte_header_loses_nothing_else(tmp_path, capsys):
    path = two_topic_bag(tmp_path / "bag", n=300)
    damage(path, 0, 32)
    assert scan_mcap(next(path.glob("*.mcap"))).problems()[0].startswith("bytes 0-8")
    assert main(["bag", "recover", str(path)]) == 0
    out = capsys.readouterr().out
    assert "MCAP header (magic) was damaged" in out
    bag = read_bag(tmp_path / "bag.recovered")
    assert bag.message_counts == {"/experiment/config": 1, "/pa10/joint_states": 300, "/pa10/command": 300}
    assert bag.config == CONFIG


def test_damaged_bytes_in_the_middle_are_skipped_by_scanning(tmp_path):
    path = two_topic_bag(tmp_path / "bag")
    chunks = chunk_indexes(path)
    # a length field destroyed: the scan must find the next record by itself
    damage(path, chunks[3].chunk_start_offset, chunks[3].chunk_start_offset + 9, b"\xff")
    report = recover_bag(path)
    assert report.chunks_kept == len(chunks) - 1
    assert report.damaged and report.damaged[0].start == chunks[3].chunk_start_offset
    counts = read_bag(report.path).message_counts
    assert 1100 < counts["/pa10/joint_states"] + counts["/pa10/command"] < 1200


def test_nothing_recovered_is_an_error_and_writes_nothing(tmp_path, capsys):
    (tmp_path / "junk").mkdir()
    (tmp_path / "junk" / "junk_0.mcap").write_bytes(b"\x89MCAP0\r\n" + os.urandom(5000))
    before = fingerprint(tmp_path / "junk")
    assert main(["bag", "recover", str(tmp_path / "junk")]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "nothing could be recovered" in err and "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["junk"]
    assert fingerprint(tmp_path / "junk") == before
    # every chunk damaged: nothing either
    path = two_topic_bag(tmp_path / "all", n=50, chunk_size=1 << 20)
    for chunk in chunk_indexes(path):  # the configuration's chunk and the messages' chunk
        damage(path, chunk.chunk_start_offset + 80, chunk.chunk_start_offset + 120, b"\x55")
    with pytest.raises(BagError, match="nothing could be recovered .*damaged chunk"):
        recover_bag(path)
    assert not (tmp_path / "all.recovered").exists()


def test_recover_refuses_what_is_not_a_bag(tmp_path, capsys):
    with pytest.raises(BagError, match="no such bag directory"):
        recover_bag(tmp_path / "none")
    (tmp_path / "empty").mkdir()
    with pytest.raises(BagError, match="expected one .mcap file, found 0"):
        recover_bag(tmp_path / "empty")
    path = two_topic_bag(tmp_path / "bag", n=10)
    with pytest.raises(BagError, match="must be a new directory"):
        recover_bag(path, path)
    assert main(["bag", "recover", str(tmp_path / "none")]) == 1
    assert "no such bag directory" in capsys.readouterr().err


def test_overwrite_replaces_only_an_intact_bag_and_never_a_damaged_one(tmp_path):
    source = two_topic_bag(tmp_path / "bag", n=50)
    target = two_topic_bag(tmp_path / "target", n=5)
    report = recover_bag(source, target, overwrite=True)
    assert read_bag(target).message_counts["/pa10/command"] == 50 and report.complete
    damaged = two_topic_bag(tmp_path / "damaged", n=5)
    os.remove(damaged / "metadata.yaml")
    before = fingerprint(damaged)
    with pytest.raises(BagError, match="refusing to remove .*damaged"):
        recover_bag(source, damaged, overwrite=True)
    assert fingerprint(damaged) == before
    (tmp_path / "thesis").mkdir()
    (tmp_path / "thesis" / "thesis.tex").write_text("years of work")
    with pytest.raises(BagError, match="not a bag directory"):
        recover_bag(source, tmp_path / "thesis", overwrite=True)
    assert (tmp_path / "thesis" / "thesis.tex").read_text() == "years of work"


def full_disk_after(monkeypatch, budget):
    """os.write in the bag writer raises ENOSPC once `budget` bytes are written."""
    real_write, state = os.write, {"left": budget}

    def write(fd, data):
        if state["left"] < len(data):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        state["left"] -= len(data)
        return real_write(fd, data)

    monkeypatch.setattr(pa10_bags.writer.os, "write", write)


@pytest.mark.parametrize("budget", [0, 5000])
def test_a_full_disk_gives_one_line_and_leaves_no_partial_file(tmp_path, monkeypatch, capsys, budget):
    path = two_topic_bag(tmp_path / "bag", n=300)
    os.remove(path / "metadata.yaml")
    before = fingerprint(path)
    full_disk_after(monkeypatch, budget)
    assert main(["bag", "recover", str(path)]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "No space left on device (ENOSPC)" in err
    assert "nothing was written" in err and "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bag"]  # no .recovered, no temporary
    assert fingerprint(path) == before


def test_a_full_tmpfs_gives_one_line_and_leaves_no_partial_file(tmp_path, capsys):
    """The same on a real full file system (a 64 kB tmpfs; needs root, skipped elsewhere)."""
    small = tmp_path / "small"
    small.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(small)],
                      capture_output=True).returncode != 0:
        pytest.skip("cannot mount a tmpfs here (not root)")
    try:
        path = two_topic_bag(tmp_path / "bag", n=3000, chunk_size=1 << 20)
        assert sum(p.stat().st_size for p in path.iterdir()) > 64_000
        assert main(["bag", "recover", str(path), "--out", str(small / "out")]) == 1
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "No space left on device" in err
        assert list(small.iterdir()) == []
    finally:
        subprocess.run(["umount", str(small)], check=True)
