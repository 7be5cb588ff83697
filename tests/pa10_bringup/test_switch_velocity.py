"""Issue 14 item 6 (analysis half): a run switched through PA10_vel and back to a torque law
records torque and velocity commands; the bag is analysed per mode (WMISE over the whole run,
WMCNR over the torque part, the velocity commands counted), not refused as ragged."""
import subprocess
import sys

from pa10_bringup.cli import main
from pa10_bringup.orchestrator import run_graph_experiment
from pa10_lab.lab import ExperimentConfig
from pa10_metrics.run import analyze_run, run_data_from_bag


class Switches:
    """on_running hook: `pa10 param set controller LAW` at each (wall s after the first cycle, LAW)."""

    def __init__(self, plan):
        self.plan, self.first, self.results = list(plan), None, []

    def __call__(self, group, elapsed):
        if self.first is None:
            if "running " in (group.log_dir / "pa10_lab.log").read_text():
                self.first = elapsed
            return
        if self.plan and elapsed - self.first >= self.plan[0][0]:
            _, law = self.plan.pop(0)
            self.results.append(subprocess.run(
                [sys.executable, "-m", "pa10_bringup.cli", "param", "set", "/pa10/pa10_controller", "controller",
                 law], capture_output=True, text=True, timeout=60, env=group.env))


def test_a_run_switched_through_pa10_vel_is_analysed_per_mode(tmp_path, capsys):
    """Composed (`--compose all`, the fastest start-up): the switch goes through the same nodes'
    parameter callbacks and messages in every layout."""
    switches = Switches([(0.6, "PA10_vel"), (1.6, "grv_frc_PD")])
    config = ExperimentConfig(controller="grv_frc_PD", arm="sine", platform="zero", duration_s=8.0, seed=1)
    outcome = run_graph_experiment(config, tmp_path / "switched", log=lambda *_: None, on_running=switches,
                                   compose="all")
    assert outcome.ok, outcome.problems
    assert [r.returncode for r in switches.results] == [0, 0], [r.stderr for r in switches.results]
    log = (outcome.bag.parent / f"{outcome.bag.name}.logs" / "pa10_lab.log").read_text()
    assert "grv_frc_PD -> PA10_vel at t = " in log and "PA10_vel -> grv_frc_PD at t = " in log, log[-3000:]
    run = run_data_from_bag(outcome.bag)
    assert run.command_velocity_mode is not None
    velocity = int(run.command_velocity_mode.sum())
    assert 0 < velocity < run.command_stamp_s.size
    rows = analyze_run(run)
    assert rows[0].torque_source == "command (torque part)" and rows[0].velocity_commands == velocity
    assert rows[0].complete and rows[0].samples == config.steps + 1
    capsys.readouterr()
    assert main(["analyze", str(outcome.bag), "--format", "csv"]) == 0
    out, err = capsys.readouterr()
    assert f"{velocity} velocity-mode commands left out" in err and "ragged" not in err
