"""The recorder waits of a run (pa10_bringup.waits): what `pa10 experiment` and the launch file wait for."""
from __future__ import annotations

import json
import threading
import time
from pathlib import Path

import pytest

from pa10_bringup.waits import main, wait_drained


def _status(path: Path, counts: dict[str, int]) -> Path:
    path.write_text(json.dumps(counts))
    return path


def test_the_drain_ends_as_soon_as_every_topic_is_at_its_count(tmp_path: Path) -> None:
    status = _status(tmp_path / "status.json", {"/a": 3, "/b": 2})
    started = time.monotonic()
    assert wait_drained(status, {"/a": 3, "/b": 2}, timeout_s=10.0, stall_s=5.0)
    assert time.monotonic() - started < 1.0


def test_counts_that_stop_short_end_the_drain_as_a_failure_before_its_timeout(tmp_path: Path) -> None:
    # a state answered with the safe command has no /pa10/reference: that message never comes
    status = _status(tmp_path / "status.json", {"/pa10/joint_states": 751, "/pa10/reference": 750})
    started = time.monotonic()
    assert not wait_drained(status, {"/pa10/joint_states": 751, "/pa10/reference": 751}, timeout_s=30.0, stall_s=0.5)
    assert time.monotonic() - started < 5.0


def test_counts_that_still_grow_are_waited_for_past_the_stall_time(tmp_path: Path) -> None:
    status = _status(tmp_path / "status.json", {"/base/imu": 0})

    def publish() -> None:   # a lagging node's last messages, one every 0.2 s
        for count in range(1, 9):
            time.sleep(0.2)
            _status(status, {"/base/imu": count})

    writer = threading.Thread(target=publish)
    writer.start()
    try:
        assert wait_drained(status, {"/base/imu": 8}, timeout_s=10.0, stall_s=0.6)
    finally:
        writer.join()


def test_without_expected_counts_the_drain_ends_when_nothing_changed_for_the_quiet_time(tmp_path: Path) -> None:
    status = _status(tmp_path / "status.json", {"/a": 1})
    assert wait_drained(status, None, quiet_s=0.2, timeout_s=5.0)


def test_the_drained_command_says_in_one_line_what_stayed_short(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    status = _status(tmp_path / "status.json", {"/a": 1})
    assert main(["drained", str(status), "--expected", json.dumps({"/a": 2}), "--stall", "0.2"]) == 1
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(status) in err and "stayed short" in err
    assert main(["drained", str(status), "--expected", json.dumps({"/a": 1})]) == 0
