"""The console scripts as separate processes (as the launcher starts them): lockstep on /clock over
UDP, the same seed gives the same /platform/motion twice, SIGINT ends both cleanly."""
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np

BIN = Path(sys.executable).parent


def _start(script, **parameters):
    args = [str(BIN / script), "--ros-args", "-r", "__ns:=/platform", "--log-level", "warn"]
    for key, value in parameters.items():
        args += ["-p", f"{key}:={value}"]
    return subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def _stop(process):
    process.send_signal(signal.SIGINT)
    try:
        output, _ = process.communicate(timeout=10)
    except subprocess.TimeoutExpired:
        process.kill()
        output, _ = process.communicate()
        raise AssertionError(f"{process.args[0]} ignored SIGINT:\n{output}")
    return process.returncode, output


def _run_once(graph_factory, ports, ticks):
    graph = graph_factory()
    bridge_port, emulator_port = ports
    emulator = _start("cuesim_emulator", port=emulator_port, peer_port=bridge_port, diagnostics_period=0.5)
    bridge = None
    try:
        graph.spin_until(lambda: graph.helper.count_publishers("/platform/motion") >= 1, timeout=30.0)
        bridge = _start("cuesim_bridge_node", trajectory="sea_all_2", seed=3, port=bridge_port,
                        emulator_port=emulator_port)
        graph.spin_until(lambda: graph.helper.count_publishers("/platform/state") >= 1
                         and graph.clock.get_subscription_count() >= 2, timeout=30.0)
        graph.run(ticks)
        # the measured poses come back over UDP asynchronously: let the last ones arrive
        graph.spin_until(lambda: len(graph.state) >= 15, timeout=10.0)
        motion = np.array([[*(getattr(m.points[0].transforms[0].translation, a) for a in "xyz"),
                            *(getattr(m.points[0].transforms[0].rotation, a) for a in "xyzw"),
                            *(getattr(m.points[0].accelerations[0].angular, a) for a in "xyz")]
                           for m in graph.motion])
        emulator_status = [s for d in graph.diagnostics for s in d.status if s.name == "cuesim_emulator"]
        counters = {kv.key: int(kv.value) for kv in emulator_status[-1].values}
        states = len(graph.state)
    finally:
        results = [_stop(p) for p in (bridge, emulator) if p is not None]
        graph.close()
    return motion, counters, states, results


def test_two_process_runs_same_seed_same_motion(free_ports, graph_factory):
    ticks = 300
    first = _run_once(graph_factory, free_ports(2), ticks)
    second = _run_once(graph_factory, free_ports(2), ticks)
    for motion, counters, states, results in (first, second):
        assert motion.shape == (ticks, 10)
        assert np.abs(motion[:, :3]).max() > 0.0           # the sea state moved the platform
        assert counters["missed"] == 0 and counters["late"] == 0 and counters["link_malformed"] == 0
        assert counters["link_foreign"] == 0 and counters["link_accepted"] >= 17
        assert states >= 15                                 # measured pose read back at 33 Hz
        for code, output in results:
            assert code == 0, output
    np.testing.assert_array_equal(first[0], second[0])


def test_bad_configuration_exits_2_with_one_clear_line(tmp_path):
    bad_name = _start("cuesim_bridge_node", trajectory="nope", port=0)
    missing_bag = _start("cuesim_bridge_node", replay_bag=str(tmp_path / "missing"), port=0)
    typo = _start("cuesim_emulator", prot=0)
    for process, text in ((bad_name, "is not one of zero, sin_r2p0"), (missing_bag, "does not exist"),
                          (typo, "prot: unknown parameter of cuesim_emulator")):
        output, _ = process.communicate(timeout=30)
        assert process.returncode == 2, output
        assert text in output and "Traceback" not in output and len(output.strip().splitlines()) == 1, output


def test_a_taken_port_is_refused_in_one_line(free_ports):
    import socket
    (port,) = free_ports(1)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as taken:
        taken.bind(("127.0.0.1", port))
        process = _start("cuesim_emulator", port=port)
        output, _ = process.communicate(timeout=30)
    assert process.returncode == 2 and "Traceback" not in output, output
    assert f"cannot bind UDP 127.0.0.1:{port}" in output and "ROS_DOMAIN_ID" in output
    assert len(output.strip().splitlines()) == 1, output
