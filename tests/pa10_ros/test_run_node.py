"""run_node: exit 0 on SIGINT / SIGTERM / shutdown with the reason logged; one line, exit 2, for a
bad params file or parameter; the node's own status when it finishes."""
from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

HERE = Path(__file__).parent
pytestmark = pytest.mark.timeout(60)


def _command(*ros_args: str) -> list[str]:
    return [sys.executable, str(HERE / "demo_node.py"), "--ros-args", *ros_args]


def _run(*ros_args: str) -> subprocess.CompletedProcess:
    return subprocess.run(_command(*ros_args), capture_output=True, text=True, timeout=30)


def _signal_after(marker: str, sig: int, *ros_args: str) -> tuple[int, str]:
    """Start the demo node, send ``sig`` once it logged ``marker``: (exit status, its output)."""
    process = subprocess.Popen(_command(*ros_args), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                               env={**os.environ, "RCUTILS_LOGGING_BUFFERED_STREAM": "0"})
    assert process.stdout is not None
    deadline = time.monotonic() + 20
    line = ""
    while marker not in line and time.monotonic() < deadline:
        line = process.stdout.readline()
    process.send_signal(sig)
    output = process.communicate(timeout=20)[0]
    return process.returncode, output


@pytest.mark.parametrize("sig, reason", [(signal.SIGINT, "SIGINT"), (signal.SIGTERM, "SIGTERM")])
def test_a_signal_stops_the_node_with_status_0(sig: int, reason: str) -> None:
    returncode, output = _signal_after("ready", sig)
    assert returncode == 0, output
    assert f"stopped by {reason}" in output and "ticks 0" in output
    assert "Traceback" not in output


@pytest.mark.parametrize("sig, reason", [(signal.SIGINT, "SIGINT"), (signal.SIGTERM, "SIGTERM")])
def test_a_signal_while_the_node_starts_stops_it_with_status_0_and_says_why(sig: int, reason: str) -> None:
    returncode, output = _signal_after("starting", sig, "-p", "start_delay_s:=3.0")  # inside the constructor
    assert returncode == 0, output
    assert f"stopped by {reason}" in output and "while starting" in output, output
    assert "Traceback" not in output


def test_the_start_up_is_out_of_the_collectors_reach_before_the_first_callback() -> None:
    # a full collection of the start-up heap costs ~70 ms here (35 cycles of the 2 ms loop); frozen: none
    result = _run("-p", "ticks:=2")
    assert result.returncode == 0, result.stderr
    (count,) = re.findall(r"frozen at the first tick (\d+)", result.stdout + result.stderr)
    assert int(count) > 10_000  # the modules and the node, at least


def test_a_finished_node_exits_with_its_status() -> None:
    result = _run("-p", "ticks:=3", "-p", "exit_code:=3")
    assert result.returncode == 3, result.stderr
    assert _run("-p", "ticks:=2").returncode == 0


@pytest.mark.parametrize("args, text", [
    (("-p", "gain:=-5.0"), "gain"),
    (("-p", "gian:=5.0"), "gian: unknown parameter"),
    (("-p", "count:=abc"), "count"),
    (("--params-file", "/nonexistent/params.yaml"), "params"),
])
def test_bad_parameters_give_one_line_and_status_2(args: tuple[str, ...], text: str) -> None:
    result = _run(*args)
    assert result.returncode == 2, (result.stdout, result.stderr)
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and text in lines[0] and "Traceback" not in result.stderr, result.stderr


def test_a_typo_in_a_params_file_is_refused(tmp_path: Path) -> None:
    params = tmp_path / "params.yaml"
    params.write_text("/demo_node:\n  ros__parameters:\n    gain: 2.0\n    moed: b\n")
    result = _run("--params-file", str(params))
    assert result.returncode == 2 and "moed: unknown parameter" in result.stderr, result.stderr
    params.write_text("/demo_node:\n  ros__parameters:\n    gain: [1, 2\n")
    result = _run("--params-file", str(params))
    assert result.returncode == 2 and len(result.stderr.strip().splitlines()) == 1, result.stderr
