"""Issue 14 item 8: each bad input of the experiment verbs is one line and a non-zero exit
(never a traceback), and a duration rounds the same everywhere."""
from __future__ import annotations

import subprocess
import sys

import pytest

from pa10_bringup.cli import build_parser, main
from pa10_bringup.orchestrator import death_cause, space_problem
from pa10_graph.stamps import step_count
from pa10_lab.lab import ExperimentConfig


def one_line(capsys, args, status=None):
    try:
        code = main(args)
    except SystemExit as exit_:
        code = exit_.code
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert code != 0 and (status is None or code == status), (code, err)
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


@pytest.fixture
def a_file(tmp_path):
    path = tmp_path / "a_file"
    path.write_text("precious\n")
    return path


def test_unwritable_paths(capsys, a_file, tmp_path):
    assert "--bag" in one_line(capsys, ["experiment", "--bag", str(a_file / "bag"), "--duration", "0.1"])
    assert "--out" in one_line(capsys, ["demo", "--out", str(a_file / "demo"), "--duration", "0.1"])
    assert "--out" in one_line(capsys, ["campaign", "--out", str(a_file / "c"), "--controllers", "PD",
                                        "--platforms", "zero", "--arms", "sine", "--duration", "0.1"])
    assert "--plots" in one_line(capsys, ["analyze", str(tmp_path), "--plots", str(a_file / "plots")])
    assert "--output" in one_line(capsys, ["analyze", str(tmp_path), "--output", str(a_file / "x.md")])
    assert a_file.read_text() == "precious\n"


@pytest.mark.parametrize("args, fragment", [
    (["campaign", "--out", "o", "--jobs", "0"], "--jobs: must be >= 1, got 0"),
    (["campaign", "--out", "o", "--jobs", "-3"], "--jobs: must be >= 1, got -3"),
    (["campaign", "--out", "o", "--cluster", "garbage"], "--cluster: not a Dask scheduler address"),
    (["demo", "--duration", "-1"], "--duration: must be a finite number > 0, got -1"),
    (["experiment", "--duration", "nan"], "--duration: must be a finite number > 0"),
    (["experiment", "--seed", "2147483647"], "--seed: must be an integer in [0, 2147483646]"),
    (["campaign", "--out", "o", "--seed", "-1"], "--seed: must be an integer in [0, 2147483646]"),
    (["experiment", "--duration", "2.151"], "not a whole number of 2 ms control periods; use 2.15 or 2.152"),
    (["experiment", "--ros-domain-id", "233"], "--ros-domain-id: must be an integer in [0, 232]"),
])
def test_bad_arguments_are_one_line(capsys, args, fragment):
    assert fragment in one_line(capsys, args, status=2)


def test_the_largest_valid_seed_and_a_whole_duration_pass_the_command_line():
    args = build_parser("experiment").parse_args(["experiment", "--seed", "2147483646", "--duration", "2.152"])
    assert (args.seed, args.duration) == (2147483646, 2.152)


def test_bag_file_overwrite_is_one_line_and_deletes_nothing(capsys, a_file):
    line = one_line(capsys, ["experiment", "--bag", str(a_file), "--overwrite", "--duration", "0.1"], status=2)
    assert "a_file" in line and a_file.read_text() == "precious\n"


def test_a_whole_duration_counts_the_same_steps_in_the_lab_and_the_graph():
    for duration in (0.002, 1.0, 2.152, 20.0, 600.004):
        assert ExperimentConfig(duration_s=duration).steps == step_count(duration)


def test_a_full_disk_is_named(tmp_path):
    small = tmp_path / "small"
    small.mkdir()
    config = ExperimentConfig(duration_s=20.0)
    assert space_problem(tmp_path / "bag", config) is None
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=256k", "tmpfs", str(small)],
                      capture_output=True).returncode != 0:
        pytest.skip("cannot mount a tmpfs here (not root)")
    try:
        problem = space_problem(small / "bag", config)
        assert problem and "not enough space for the bag" in problem and "MB free" in problem
        out = subprocess.run([sys.executable, "-m", "pa10_bringup.cli", "experiment", "--bag", str(small / "bag"), "--duration", "20"],
                             capture_output=True, text=True, timeout=60)
        assert out.returncode == 2 and out.stderr.count("\n") == 1 and "not enough space" in out.stderr
        assert list(small.iterdir()) == []
    finally:
        subprocess.run(["umount", str(small)], check=True)
    tail = "[INFO] recording\npa10 bag: error: bag b: write failed: No space left on device (ENOSPC)\n"
    assert death_cause(tail) == ": pa10 bag: error: bag b: write failed: No space left on device (ENOSPC)"
    assert death_cause("[INFO] all fine\n") == ""


@pytest.mark.parametrize("verb", [["campaign", "--controllers", "PD", "--platforms", "zero", "--arms", "sine"],
                                  ["experiment", "--duration", "0.1"], ["report"]])
def test_a_bad_plant_is_one_line_and_exit_2_before_any_run(capsys, tmp_path, verb):
    args = [verb[0], "--plant", str(tmp_path / "nope.yaml"), *verb[1:]]
    if verb[0] != "experiment":
        args += ["--out", str(tmp_path / "out")]
    assert "neither a preset (default, uncalibrated, torque_fit) nor a file" in one_line(capsys, args, status=2)
    assert not (tmp_path / "out" / "results.csv").exists()


def test_a_reader_that_closes_the_pipe_early_gets_no_traceback(tmp_path):
    """`pa10 bag info BAG | head -1`: the command stops quietly (status 141, 128 + SIGPIPE, as a
    shell reports it) instead of a BrokenPipeError traceback."""
    from pa10_bags import BagWriter

    bag = tmp_path / "bag"
    with BagWriter(bag) as writer:
        for i in range(150):  # ~80 kB of listing: more than a pipe holds, so a write after the close fails
            writer.add_topic(f"/topic_{i}_" + "x" * 500, "std_msgs/msg/String")
    reader = subprocess.Popen([sys.executable, "-m", "pa10_bringup.cli", "bag", "info", str(bag)],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, bufsize=0)
    assert reader.stdout is not None and reader.stdout.read(1)  # the first byte, then the pipe closes
    reader.stdout.close()
    _, err = reader.communicate(timeout=60)
    assert reader.returncode == 141 and b"Traceback" not in err, err.decode()
