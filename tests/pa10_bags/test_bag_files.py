"""Nothing is deleted that is not ours: remove_bag (the one function behind every --overwrite),
atomic status files, and a full disk while writing a bag (one clear error, the bag recoverable)."""
import errno
import hashlib
import os

import numpy as np
import pytest

import pa10_bags.files
import pa10_bags.writer
from pa10_bags import (
    BagError,
    BagWriter,
    bag_problems,
    logs_dir,
    read_bag,
    recover_bag,
    removable_files,
    remove_bag,
    schema,
    write_text_atomically,
)

pytestmark = pytest.mark.parallel

NAMES = ("S1", "S2", "E1", "E2", "W1", "W2")


def write_bag(path, n=200, chunk_size=4096):
    with BagWriter(path, chunk_size=chunk_size) as bag:
        bag.write_config({"controller": "PD"}, 0)
        for k in range(n):
            bag.write_message("/pa10/joint_states", schema.joint_state(
                k * 2_000_000, NAMES, np.full(6, float(k))), k * 2_000_000)
    return path


def tree(path):
    """Every file under `path` with its content hash."""
    return {str(p.relative_to(path)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(path.rglob("*")) if p.is_file()}


def with_logs(bag):
    logs = logs_dir(bag)
    logs.mkdir()
    for name in ("recorder.log", "pa10_sim.log", "pa10_sim.params.yaml", "config.json",
                 "recorder.ready", "recorder.status.json"):
        (logs / name).write_text("x")
    return logs


def test_remove_bag_removes_a_bag_and_its_logs(tmp_path):
    bag = write_bag(tmp_path / "run")
    logs = with_logs(bag)
    (tmp_path / "other").mkdir()
    removed = remove_bag(bag)
    assert not bag.exists() and not logs.exists()
    assert {p.name for p in removed} >= {"metadata.yaml", "run_0.mcap", "recorder.log"}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["other"]
    assert remove_bag(tmp_path / "never") == []  # nothing there: nothing to do


def test_logs_stay_unless_asked(tmp_path):
    bag = write_bag(tmp_path / "run")
    logs = with_logs(bag)
    remove_bag(bag, logs=False)
    assert not bag.exists() and len(list(logs.iterdir())) == 6


@pytest.mark.parametrize("intruder", ["thesis.tex", "sub/notes.txt"])
def test_a_directory_with_other_files_is_refused_and_kept(tmp_path, intruder):
    bag = write_bag(tmp_path / "run")
    (bag / intruder).parent.mkdir(exist_ok=True)
    (bag / intruder).write_text("years of work")
    before = tree(tmp_path)
    with pytest.raises(BagError, match="refusing to remove .*run: it is not a bag directory"):
        remove_bag(bag)
    assert tree(tmp_path) == before


def test_foreign_files_in_the_logs_are_refused_and_nothing_is_removed(tmp_path):
    bag = write_bag(tmp_path / "run")
    logs = with_logs(bag)
    (logs / "results.xlsx").write_text("mine")
    before = tree(tmp_path)
    with pytest.raises(BagError, match=r"run.logs: it is not a log directory .*results.xlsx"):
        remove_bag(bag)
    assert tree(tmp_path) == before  # the bag too: everything is checked before anything goes


def test_dot_the_working_directory_its_parents_files_and_links_are_refused(tmp_path, monkeypatch):
    bag = write_bag(tmp_path / "run")
    monkeypatch.chdir(bag)
    for path in (".", "..", str(bag), str(tmp_path)):
        with pytest.raises(BagError, match="refusing to remove"):
            remove_bag(path)
    monkeypatch.chdir(tmp_path)
    (tmp_path / "file.txt").write_text("a file")
    with pytest.raises(BagError, match="it is a file, not a bag directory"):
        remove_bag(tmp_path / "file.txt")
    (tmp_path / "link").symlink_to(bag)
    with pytest.raises(BagError, match="symbolic link"):
        remove_bag(tmp_path / "link")
    assert (tmp_path / "file.txt").exists() and bag.is_dir() and not bag_problems(bag)


def test_a_damaged_bag_is_never_removed(tmp_path):
    cut = write_bag(tmp_path / "cut")
    os.remove(cut / "metadata.yaml")  # an interrupted recording
    chunk = write_bag(tmp_path / "chunk")
    mcap = next(chunk.glob("*.mcap"))
    data = bytearray(mcap.read_bytes())
    data[3000:3040] = bytes(40)
    mcap.write_bytes(bytes(data))
    short = write_bag(tmp_path / "short")
    mcap = next(short.glob("*.mcap"))
    mcap.write_bytes(mcap.read_bytes()[:-100])
    before = tree(tmp_path)
    for bag in (cut, chunk, short):
        assert bag_problems(bag)
        with pytest.raises(BagError, match="the bag is damaged .*pa10 bag recover"):
            remove_bag(bag)
        with pytest.raises(BagError, match="the bag is damaged"):
            BagWriter(bag, overwrite=True)  # `pa10 bag record --overwrite`, campaign --bags
    assert tree(tmp_path) == before


def test_bag_writer_overwrite_goes_through_remove_bag(tmp_path):
    bag = write_bag(tmp_path / "run")
    logs = with_logs(bag)
    with pytest.raises(BagError, match="exists already"):
        BagWriter(bag)
    with BagWriter(bag, overwrite=True) as writer:
        writer.write_message("/clock", schema.clock(0), 0)
    assert read_bag(bag).message_counts == {"/clock": 1}
    assert len(list(logs.iterdir())) == 6  # the recorder's own logs are not the bag's to remove
    (tmp_path / "thesis").mkdir()
    (tmp_path / "thesis" / "chapter1.tex").write_text("text")
    with pytest.raises(BagError, match="not a bag directory"):
        BagWriter(tmp_path / "thesis", overwrite=True)
    (tmp_path / "a_file").write_text("text")
    with pytest.raises(BagError, match="it is a file"):
        BagWriter(tmp_path / "a_file", overwrite=True)
    assert (tmp_path / "thesis" / "chapter1.tex").exists() and (tmp_path / "a_file").exists()


def test_removable_files_lists_without_removing(tmp_path):
    bag = write_bag(tmp_path / "run")
    with_logs(bag)
    before = tree(tmp_path)
    assert len(removable_files(bag)) == 8 and len(removable_files(bag, logs=False)) == 2
    assert tree(tmp_path) == before
    (tmp_path / "empty").mkdir()
    assert removable_files(tmp_path / "empty") == []
    remove_bag(tmp_path / "empty")
    assert not (tmp_path / "empty").exists()


def test_write_text_atomically_never_leaves_half_a_file(tmp_path, monkeypatch):
    target = tmp_path / "recorder.ready"
    write_text_atomically(target, '{"bag": "old"}')
    assert target.read_text() == '{"bag": "old"}'

    def full(fd):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(pa10_bags.files.os, "fsync", full)
    with pytest.raises(OSError, match="No space left"):
        write_text_atomically(target, '{"bag": "new", "unmatched": []}')
    assert target.read_text() == '{"bag": "old"}'  # the old content, whole
    assert sorted(p.name for p in tmp_path.iterdir()) == ["recorder.ready"]  # no temporary left


def test_a_full_disk_while_writing_is_one_bag_error_and_the_bag_recoverable(tmp_path, monkeypatch):
    real_write, state = os.write, {"left": 20_000}

    def write(fd, data):
        if state["left"] < len(data):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        state["left"] -= len(data)
        return real_write(fd, data)

    monkeypatch.setattr(pa10_bags.writer.os, "write", write)
    path = tmp_path / "full"
    with pytest.raises(BagError, match=r"bag .*full: writing failed: No space left on device "
                                       r"\(ENOSPC\); .*pa10 bag recover"):
        with BagWriter(path, chunk_size=4096) as bag:
            bag.write_config({"controller": "PD"}, 0)
            for k in range(2000):
                bag.write_message("/pa10/joint_states", schema.joint_state(
                    k * 2_000_000, NAMES, np.full(6, float(k))), k * 2_000_000)
    monkeypatch.undo()
    assert not (path / "metadata.yaml").exists()
    report = recover_bag(path)  # what reached the disk before it filled up
    assert 0 < read_bag(report.path).message_counts["/pa10/joint_states"] < 2000
