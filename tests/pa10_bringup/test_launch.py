"""The process launcher behind `pa10 experiment`: command lines, and no orphans."""
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from pa10_bringup.launcher import NodeSpec


def test_a_node_command_is_its_console_script_with_ros_arguments(tmp_path):
    spec = NodeSpec("pa10_sim", "pa10_sim.node:main", "/pa10", {"seed": 3}, {"command": "/x/command"})
    cmd = spec.command(tmp_path / "p.yaml")
    assert cmd[:2] == [sys.executable, "-c"] and "from pa10_sim.node import main" in cmd[2]
    assert cmd[3:] == ["--ros-args", "-r", "__node:=pa10_sim", "-r", "__ns:=/pa10", "-r", "command:=/x/command",
                       "--params-file", str(tmp_path / "p.yaml")]
    assert spec.fully_qualified_name == "/pa10/pa10_sim"


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return False
    return "\nState:\tZ" not in state  # a zombie has exited already


def test_nodes_do_not_outlive_a_launcher_killed_with_sigkill(tmp_path):
    script = (
        "import sys, time\n"
        "from pa10_bringup.launcher import NodeSpec, ProcessGroup\n"
        f"group = ProcessGroup([], {str(tmp_path)!r})\n"
        "process = group.start(NodeSpec('pa10_sim', 'pa10_sim.node:main', '/pa10', {'startup_timeout': 120.0}))\n"
        "print(process.pid, flush=True)\n"
        "time.sleep(120)\n"
    )
    launcher = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    child = int(launcher.stdout.readline())
    time.sleep(1.0)
    assert _alive(child)
    os.kill(launcher.pid, signal.SIGKILL)
    launcher.wait()
    deadline = time.monotonic() + 20.0
    while _alive(child) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not _alive(child), "the node outlived its launcher"


def test_a_node_gets_its_niceness_and_the_loop_its_fifo_priority_where_permitted(tmp_path):
    """The launcher lowers the recorder's and the platform side's priority, and asks SCHED_FIFO for
    the real-time loop (granted to root or with an rtprio limit; otherwise the normal scheduler)."""
    from pa10_bringup.launcher import ProcessGroup

    group = ProcessGroup([], tmp_path)
    report = "import os, sys; print(os.nice(0), os.sched_getscheduler(0), flush=True)"
    specs = [NodeSpec("low", "os:getpid", ros=False, nice=5),
             NodeSpec("loop", "os:getpid", ros=False, fifo_priority=10),
             NodeSpec("refused", "os:getpid", ros=False, fifo_priority=1000)]   # beyond SCHED_FIFO's 1..99
    for spec in specs:
        spec.command = lambda params_file, code=report: [sys.executable, "-c", code]
        group.start(spec).wait(timeout=30)
    low, loop = ((tmp_path / f"{name}.log").read_text().split() for name in ("low", "loop"))
    assert int(low[0]) == os.nice(0) + 5 and int(low[1]) == os.SCHED_OTHER
    import resource

    permitted = os.geteuid() == 0 or resource.getrlimit(resource.RLIMIT_RTPRIO)[0] >= 10
    assert int(loop[1]) == (os.SCHED_FIFO if permitted else os.SCHED_OTHER)
    # the launcher says so when refused; the refused node still runs, on the normal scheduler
    assert group.fifo_denied == (["refused"] if permitted else ["loop", "refused"])
    assert int((tmp_path / "refused.log").read_text().split()[1]) == os.SCHED_OTHER

