"""Analysis guards of pa10_metrics, end to end (RunData, the md/csv/json tables, `pa10 analyze`, the
experiment summary; here because it uses the top layer) (issue 14 items 5, 6): stamps outside the run's span or out of order are left
out and counted, never used to size arrays; samples used and completeness in every format; mixed
torque/velocity commands analysed per mode."""
import csv
import dataclasses
import io
import json
import tracemalloc

import numpy as np
import pytest

from pa10_analysis.tables import rows_to_csv, rows_to_json, rows_to_markdown
from pa10_bringup.cli import main
from pa10_metrics.errors import AnalysisError
from pa10_metrics.run import RunData, analyze_run, completeness, run_data_from_bag, write_run_bag
from pa10_metrics.synthetic import synthetic_run

CONFIG = {"controller": "grv_frc_PD", "platform": "sin_r2p0", "arm": "sine", "seed": 4, "duration": 1.998}  # synthetic: t_0 .. t_999


@pytest.fixture(scope="module")
def signals():
    return synthetic_run(2.0, seed=4)


def run_from(signals: RunData, config=CONFIG, **changes) -> RunData:
    """The synthetic run under `config`, without the sensor streams, with `changes` applied."""
    return dataclasses.replace(signals, name="memory", config=config, gravity_stamp_s=None, gravity_estimate=None,
                               imu_stamp_s=None, imu_acceleration=None, **changes)


def with_extra_command(run: RunData, stamp_s: float) -> RunData:
    return run.__class__(**{**run.__dict__, "command_stamp_s": np.append(run.command_stamp_s, stamp_s),
                            "command_torque": np.vstack([run.command_torque, run.command_torque[-1:] * 3.0])})


def test_a_clean_run_is_complete_and_unchanged(signals):
    rows = analyze_run(run_from(signals))
    assert all(r.complete and r.samples == r.expected_samples == 1000 and r.rejected_stamps == 0 for r in rows)
    assert completeness(rows) == "1000 of 1000 samples, complete"


@pytest.mark.parametrize("late_s", [3600.0 + 2.0, 1.7e9])  # an hour late; wall-clock time
def test_a_command_stamped_outside_the_span_is_left_out_and_counted(signals, late_s):
    clean = analyze_run(run_from(signals))
    tracemalloc.start()
    rows = analyze_run(with_extra_command(run_from(signals), late_s))
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 200e6  # never sized by the stamp (a wall-clock stamp would need 6.5 TiB)
    assert [r.wmcnr for r in rows] == [r.wmcnr for r in clean]
    assert [r.wmise for r in rows] == [r.wmise for r in clean]
    assert all(r.rejected_stamps == 1 for r in rows)
    assert "1 messages stamped outside the run's span or out of order left out" in completeness(rows)


def test_out_of_order_messages_are_left_out(signals):
    run = run_from(signals)
    stamps = run.reference_stamp_s.copy()
    stamps[500] = 0.2  # a reference stamped back in time
    rows = analyze_run(run.__class__(**{**run.__dict__, "reference_stamp_s": stamps}))
    assert rows[0].rejected_stamps == 1 and rows[0].samples == 999 and not rows[0].complete


def test_without_a_duration_the_span_is_the_joint_states(signals):
    config = {k: v for k, v in CONFIG.items() if k != "duration"}
    rows = analyze_run(with_extra_command(run_from(signals, config), 1.7e9))
    assert rows[0].rejected_stamps == 1 and rows[0].expected_samples == 0 and rows[0].complete


def test_a_killed_run_says_so_in_every_format(signals):
    n = 762
    run = run_from(signals)
    cut = {name: getattr(run, name)[:n] for name in (
        "state_stamp_s", "position", "velocity", "applied_torque", "reference_stamp_s", "reference_position",
        "reference_velocity", "command_stamp_s", "command_torque")}
    rows = analyze_run(run.__class__(**{**run.__dict__, **cut}))
    assert rows[0].samples == 762 and rows[0].expected_samples == 1000 and not rows[0].complete
    parsed = list(csv.DictReader(io.StringIO(rows_to_csv(rows))))
    assert parsed[0]["samples"] == "762" and parsed[0]["expected_samples"] == "1000" and parsed[0]["complete"] == "false"
    assert json.loads(rows_to_json(rows))[0]["complete"] is False
    assert "| memory | grv_frc_PD | 762 | 1000 | NO |" in rows_to_markdown(rows)


def mixed(signals, velocity_from: int, velocity_to: int) -> RunData:
    run = run_from(signals)
    mask = np.zeros(run.command_stamp_s.size, dtype=bool)
    mask[velocity_from:velocity_to] = True
    torque = run.command_torque.copy()
    torque[mask] = np.nan
    return run.__class__(**{**run.__dict__, "command_torque": torque, "command_velocity_mode": mask})


def test_mixed_commands_wmcnr_over_the_torque_part(signals):
    rows = analyze_run(mixed(signals, 400, 600))
    assert rows[0].torque_source == "command (torque part)" and rows[0].velocity_commands == 200
    assert all(np.isfinite(r.wmcnr) and r.wmcnr > 0 for r in rows)
    assert rows[0].samples == 1000 and rows[0].complete  # WMISE covers the whole run
    # no velocity command: the same number as a plain torque run
    assert [r.wmcnr for r in analyze_run(mixed(signals, 0, 0))] == [r.wmcnr for r in analyze_run(run_from(signals))]
    # a torque part of one stretch: WMCNR of that stretch alone
    head = analyze_run(mixed(signals, 700, 1000))
    run = run_from(signals)
    alone = analyze_run(run.__class__(**{**run.__dict__, "command_stamp_s": run.command_stamp_s[:700],
                                         "command_torque": run.command_torque[:700]}))
    assert [r.wmcnr for r in head] == pytest.approx([r.wmcnr for r in alone], rel=1e-12)


def test_mixed_commands_with_no_usable_torque_part_are_refused(signals):
    with pytest.raises(AnalysisError, match="no stretch of torque commands long enough"):
        analyze_run(mixed(signals, 10, 995))


def test_a_mixed_bag_is_analysed_not_ragged(signals, tmp_path, capsys):
    write_run_bag(tmp_path / "mixed", mixed(signals, 400, 600))
    run = run_data_from_bag(tmp_path / "mixed")
    assert run.command_velocity_mode is not None and int(run.command_velocity_mode.sum()) == 200
    assert main(["analyze", str(tmp_path / "mixed"), "--format", "csv"]) == 0
    out, err = capsys.readouterr()
    assert "200 velocity-mode commands left out" in err and "Traceback" not in err
    assert len(list(csv.DictReader(io.StringIO(out)))) == 6


def test_the_experiment_summary_states_what_was_left_out(signals, tmp_path):
    from pa10_bringup.orchestrator import ExperimentOutcome, summary
    from pa10_lab.lab import ExperimentConfig

    config = ExperimentConfig(controller="grv_frc_PD", arm="sine", platform="sin_r2p0", duration_s=1.998, seed=4)
    run = with_extra_command(run_from(signals, config.to_dict()), 1.7e9)  # a wall-clock stamped command
    write_run_bag(tmp_path / "late", run)
    text = summary(config, ExperimentOutcome(tmp_path / "late", {}, {}, config.steps + 1, 1.0, []))
    assert "samples    1000 of 1000 samples, complete, 1 messages stamped outside the run's span" in text
    assert "WMCNR" in text and "no metrics" not in text


def test_the_experiment_summary_says_when_the_law_did_not_answer_every_state(signals, tmp_path):
    """Real time on a machine that cannot keep up: states answered with the controller's safe
    command carry no reference; the summary counts them (the metrics cover the others)."""
    from pa10_bringup.orchestrator import ExperimentOutcome, summary
    from pa10_lab.lab import ExperimentConfig

    config = ExperimentConfig(controller="grv_frc_PD", arm="sine", platform="sin_r2p0", duration_s=1.998, seed=4)
    counts = {"/pa10/joint_states": 1000, "/pa10/command": 1000, "/pa10/reference": 734}
    text = summary(config, ExperimentOutcome(tmp_path / "none", {}, counts, config.steps + 1, 1.0, []))
    assert "controller: the law answered 734 of 1000 states; the other 266 got its safe command" in text
    every = summary(config, ExperimentOutcome(tmp_path / "none", {}, {**counts, "/pa10/reference": 1000},
                                              config.steps + 1, 1.0, []))
    assert "the law answered" not in every


def test_the_experiment_summary_flags_a_real_time_run_that_did_not_keep_its_500_hz(tmp_path):
    """From the sim's counters: a real-time run whose ticks lost more than 2 % of its periods (the
    machine could not keep the 2 ms loop) says so, as does a bag with fewer states than the sim
    published; a run that kept it, and a lockstep run, do not. Flagged, not failed: the run is a
    valid simulation at the machine's pace."""
    from pa10_bringup.orchestrator import ExperimentOutcome, summary
    from pa10_lab.lab import ExperimentConfig

    config = ExperimentConfig(controller="grv_frc_PD", arm="sine", platform="sin_r2p0", duration_s=4.0, seed=4)
    counts = {"/pa10/joint_states": 2001, "/pa10/command": 2001, "/pa10/reference": 2001}

    def text(sim, realtime=True, counts=counts):
        return summary(config, ExperimentOutcome(tmp_path / "none", {}, counts, 2001, 9.0, [], realtime=realtime,
                                                 sim=sim))

    behind = text({"cycles": 2001, "lost_periods": 1000})
    assert ("real time NOT held: the sim's 2001 ticks took 3000 periods of wall time (0.67x real time; 1000 periods "
            "without a tick)") in behind
    assert "result: OK" in behind and "recorder:" not in behind
    assert "NOT held" not in text({"cycles": 2001, "lost_periods": 40})  # 2 %: the slack
    assert "NOT held" not in text({"cycles": 2001, "lost_periods": 1000}, realtime=False)
    assert "NOT held" not in text({})  # no counters (the sim did not finish): nothing claimed
    short = text({"cycles": 2001, "lost_periods": 0}, counts={**counts, "/pa10/joint_states": 653})
    assert "recorder: 653 of the 2001 states the sim published are in the bag" in short and "NOT held" not in short


def test_the_sims_counters_are_read_from_its_own_log_or_its_composed_process_log(tmp_path):
    from pa10_bringup.orchestrator import sim_counters

    assert sim_counters(tmp_path) == {}
    (tmp_path / "pa10_lab.log").write_text(
        "[INFO] [1.0] [pa10.pa10_controller]: running\n"
        "[INFO] [2.0] [pa10.pa10_sim]: run complete at t = 4.000 s; counters: {'cycles': 2001, 'lost_periods': 7}\n")
    assert sim_counters(tmp_path) == {"cycles": 2001, "lost_periods": 7}
    (tmp_path / "pa10_lab.log").write_text("[INFO] [2.0] [pa10.pa10_sim]: run complete; counters: {'cycles': 20\n")
    assert sim_counters(tmp_path) == {}  # a line cut short by a killed process: nothing claimed
