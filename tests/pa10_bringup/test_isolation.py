"""Isolation of experiments (issue 14 item 1): two `pa10 experiment` runs started together.

In one ROS domain (isolation off: --ros-domain-id N for both) each graph joins the other: the
runs fail, naming the intruding publisher. With isolation on (the default) each run takes a
free domain of its own and both pass (the pair of tests/conftest.py, which test_graph shares)."""
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from pa10_bags import read_bag
from pa10_bringup.domains import DomainError, acquire_domain, domain_in_use
from pa10_bringup.launcher import wait_until

ARGS = ["experiment", "--controller", "PD", "--platform", "zero", "--duration", "0.6"]


def _pair(tmp_path, extra):
    procs = [subprocess.Popen([sys.executable, "-m", "pa10_bringup.cli", *ARGS, "--seed", str(i),
                               "--bag", str(tmp_path / f"run{i}"), *extra],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for i in (1, 2)]
    outputs = [p.communicate(timeout=240) for p in procs]
    return [(p.returncode, *out) for p, out in zip(procs, outputs)]


def test_two_experiments_in_one_domain_detect_each_other(tmp_path):
    """Composed (`--compose all`: the fastest start-up; the watch is the same in every layout): the
    intruder is named with its process and the composition file of the other run's bag."""
    with acquire_domain() as free:  # a domain no one else uses, then both runs are put in it
        domain = free.domain_id
    results = _pair(tmp_path, ["--ros-domain-id", str(domain), "--compose", "all"])
    failed = [out for code, out, err in results if "result: FAILED" in out]
    assert failed, [r[1] + r[2] for r in results]
    assert any("intruder on /pa10/command: a publisher of node /pa10/pa10_controller (pid " in out
               and ".logs/pa10_lab.composition.yaml) that this run did not start" in out for out in failed), failed
    for code, out, err in results:
        assert "Traceback" not in out + err
        assert f"ROS domain {domain}" in out
    assert all(code == 1 for code, out, err in results if "result: FAILED" in out)


def test_a_host_process_is_named_with_the_file_that_says_which_run_it_belongs_to(tmp_path):
    """The watch's lookup of a publisher's process: a node's params file, a composed process's
    composition file, else the pid alone."""
    from pa10_bringup.graph_watch_node import host_processes

    sleep = [sys.executable, "-c", "import time; time.sleep(30)"]
    commands = {"node": [*sleep, "--ros-args", "--params-file", str(tmp_path / "run.logs/pa10_sim.params.yaml")],
                "composed": [*sleep, str(tmp_path / "run.logs/pa10_lab.composition.yaml"), "--ros-args"],
                "other": sleep}
    processes = {name: subprocess.Popen(command) for name, command in commands.items()}
    try:
        # until exec, a child's /proc cmdline is still pytest's: wait for its own
        for process in processes.values():
            assert wait_until(lambda p=process: b"time.sleep(30)" in Path(f"/proc/{p.pid}/cmdline").read_bytes(), 10.0)
        named = {name: [p for p in host_processes(process.pid & 0xFFFF) if p.startswith(f"pid {process.pid}")]
                 for name, process in processes.items()}
    finally:
        for process in processes.values():
            process.kill()
            process.wait()
    assert named["node"] == [f"pid {processes['node'].pid}, params {tmp_path}/run.logs/pa10_sim.params.yaml"]
    assert named["composed"] == [f"pid {processes['composed'].pid}, composition "
                                 f"{tmp_path}/run.logs/pa10_lab.composition.yaml"]
    assert named["other"] == [f"pid {processes['other'].pid}"]


def test_two_isolated_experiments_both_pass(isolated_pair):
    """The pair of tests/conftest.py: two runs started together, each in a free domain of its own."""
    domains = set()
    for run in isolated_pair.runs:
        assert "result: OK" in run.stdout, run.stdout + run.stderr
        config = read_bag(run.bag).config
        assert config["graph"]["isolated"] is True
        domains.add(config["graph"]["ros_domain_id"])
        assert f"isolated, ROS domain {config['graph']['ros_domain_id']}" in run.stdout
    assert len(domains) == 2


def test_a_domain_in_use_is_skipped_and_a_lock_is_exclusive():
    with acquire_domain() as first, acquire_domain() as second:
        assert first.isolated and second.isolated and first.domain_id != second.domain_id
    env = {**os.environ, "ROS_DOMAIN_ID": str(first.domain_id), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    code = ("import rclpy, sys, time; rclpy.init(); n = rclpy.create_node('squatter'); "
            "print('up', flush=True); time.sleep(30)")
    squatter = subprocess.Popen([sys.executable, "-c", code], env=env, stdout=subprocess.PIPE, text=True)
    try:
        assert squatter.stdout.readline().strip() == "up"
        assert domain_in_use(first.domain_id)
        with acquire_domain() as lease:
            assert lease.domain_id != first.domain_id
    finally:
        squatter.kill()
        squatter.wait()
    with pytest.raises(DomainError, match=r"\[0, 232\]"):
        acquire_domain(233)
    assert json.dumps(acquire_domain(7).isolated) == "false"
