"""Bad parameter files to each node executable: not YAML, a typo'd key, a value of the wrong
type, a value out of range, a file that does not exist. Each node must exit != 0 with ONE line
saying what is wrong, no traceback. All cases start together (bounded: each is killed after
CASE_TIMEOUT_S and counted as failed)."""
from __future__ import annotations

import os
import subprocess
import sys
import time

import pytest

from .harness import Outcome, judge

CASE_TIMEOUT_S = 45.0
# (process name, entry point, namespace, a parameter of each kind: wrong type, out of range)
NODES = [
    ("pa10_sim", "pa10_sim.node:main", "/pa10", ("duration", '"long"'), ("seed", "-5")),
    ("pa10_controller", "pa10_controllers.node:main", "/pa10", ("controller", "5"), ("trajectory_joint", '"E7"')),
    ("base_sensors", "base_sensors.node:main", "/base", ("seed", '"abc"'), ("seed", "-5")),
    ("cuesim_emulator", "cuesim_bridge.emulator_node:main", "/platform", ("port", '"x"'), ("port", "70000")),
    ("cuesim_bridge", "cuesim_bridge.bridge_node:main", "/platform", ("trajectory", "3"), ("seed", "-5")),
]


def _files(tmp_path, name, wrong_type, out_of_range):
    cases = {
        "not yaml": "{{{: [\n",
        "typo key": "/**:\n  ros__parameters:\n    no_such_parameter_xyz: 1.0\n",
        "wrong type": f"/**:\n  ros__parameters:\n    {wrong_type[0]}: {wrong_type[1]}\n",
        "out of range": f"/**:\n  ros__parameters:\n    {out_of_range[0]}: {out_of_range[1]}\n",
    }
    paths = {}
    for kind, text in cases.items():
        path = tmp_path / f"{name}.{kind.replace(' ', '_')}.yaml"
        path.write_text(text)
        paths[kind] = str(path)
    paths["missing file"] = str(tmp_path / f"{name}.does_not_exist.yaml")
    return paths


def test_bad_params_files_give_one_line_and_a_non_zero_exit(tmp_path):
    started = []
    env = {**os.environ, "RCUTILS_COLORIZED_OUTPUT": "0"}
    for name, entry, namespace, wrong_type, out_of_range in NODES:
        module, function = entry.split(":")
        code = f"import sys; from {module} import {function} as main; sys.exit(main())"
        for kind, path in _files(tmp_path, name, wrong_type, out_of_range).items():
            args = [sys.executable, "-c", code, "--ros-args", "-r", f"__node:={name}", "-r", f"__ns:={namespace}",
                    "--params-file", path]
            started.append((f"{name} {kind}", subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                                               text=True, env=env)))
    deadline = time.monotonic() + CASE_TIMEOUT_S
    verdicts = {}
    for label, process in started:
        try:
            out, err = process.communicate(timeout=max(deadline - time.monotonic(), 1.0))
            status = process.returncode
        except subprocess.TimeoutExpired:
            process.kill()
            out, err = process.communicate()
            status, err = 0, err + "\n(still running: the bad file was accepted)"
        # a node's one line may go to stdout or stderr (its logger): judge them together
        lines = "\n".join(line for line in (out + "\n" + err).splitlines() if line.strip())
        verdicts[label] = judge("bad params file", Outcome([label], status, "", lines))
    failed = {k: v for k, v in verdicts.items() if v == "FAILED"}
    assert not failed, failed


@pytest.mark.parametrize("verb", [["bag", "record", "BAG", "--config-json"], ["analyze", "BAG", "--output"]])
def test_verbs_reading_files_refuse_bad_ones_in_one_line(tmp_path, verb):
    from .harness import run

    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    args = [part.replace("BAG", str(tmp_path / "bag")) for part in verb] + [str(bad if verb[0] == "bag" else
                                                                              tmp_path / "x" / "y.md")]
    if verb[0] == "bag":
        args += ["--duration", "0.1"]
    assert judge("bad input file", run(args)) == "REFUSED"
