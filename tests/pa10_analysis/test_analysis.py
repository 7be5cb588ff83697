"""analyze_run on arrays and on bags, the tables, and `pa10 analyze` on good and bad bags."""
import csv
import dataclasses
import io
import json

import numpy as np
import pytest

from pa10_analysis.plots import bar_order
from pa10_analysis.tables import rows_to_csv, rows_to_json, rows_to_markdown
from pa10_bags import BagWriter, schema
from pa10_bringup.cli import main
from pa10_metrics import metrics
from pa10_metrics.errors import AnalysisError
from pa10_metrics.run import analyze_run, run_data_from_bag, write_run_bag
from pa10_metrics.synthetic import synthetic_run, write_synthetic_bag

pytestmark = pytest.mark.parallel

CONFIG = {"controller": "grv_frc_PD", "platform": "sin_r2p0", "arm": "sine", "seed": 4}


@pytest.fixture(scope="module")
def signals():
    return synthetic_run(3.0, seed=4)


def stamps_ns(run):
    return np.round(run.state_stamp_s * 1e9).astype(np.int64)


def run_from(signals, config=CONFIG, **changes):
    """The synthetic run without its IMU and gravity estimate, named "memory", with `changes`."""
    fields = dict(name="memory", config=config, gravity_stamp_s=None, gravity_estimate=None, imu_stamp_s=None,
                  imu_acceleration=None)
    fields.update(changes)
    return dataclasses.replace(signals, **fields)


@pytest.fixture(scope="module")
def bags(tmp_path_factory, signals):
    root = tmp_path_factory.mktemp("bags")
    write_synthetic_bag(root / "good", signals, CONFIG)
    write_synthetic_bag(root / "noconfig", signals, None)
    with BagWriter(root / "nocommand") as bag:  # /pa10/command missing
        bag.write_config(CONFIG, 0)
        for k, ns in enumerate(stamps_ns(signals)[:100].tolist()):
            bag.write_message("/pa10/joint_states", schema.joint_state(
                ns, signals.joint_names, signals.position[k]), ns)
            bag.write_message("/pa10/reference", schema.joint_state(
                ns, signals.joint_names, signals.reference_position[k]), ns)
    stamps = stamps_ns(signals).copy()
    stamps[[50, 51]] = stamps[[51, 50]]  # two reference messages out of order
    with BagWriter(root / "backwards") as bag:
        bag.write_config(CONFIG, 0)
        for k, ns in enumerate(stamps_ns(signals).tolist()):
            bag.write_message("/pa10/joint_states", schema.joint_state(
                ns, signals.joint_names, signals.position[k], (), signals.command_torque[k]), ns)
            bag.write_message("/pa10/reference", schema.joint_state(
                int(stamps[k]), signals.joint_names, signals.reference_position[k]), ns)
            bag.write_message("/pa10/command", schema.joint_state(
                ns, signals.joint_names, (), (), signals.command_torque[k]), ns)
    (root / "truncated").mkdir()
    data = next((root / "good").glob("*.mcap")).read_bytes()
    (root / "truncated" / "truncated_0.mcap").write_bytes(data[: len(data) // 3])
    (root / "truncated" / "metadata.yaml").write_text((root / "good" / "metadata.yaml").read_text()
                                                      .replace("good_0.mcap", "truncated_0.mcap"))
    return root


def test_analyze_run_equals_the_metrics_on_the_arrays(signals):
    rows = analyze_run(run_from(signals))
    t = signals.state_stamp_s
    expected_wmise = metrics.wmise(signals.reference_position, signals.position, t)
    expected_wmcnr = metrics.wmcnr(signals.command_torque, t)
    assert [r.joint for r in rows] == list(signals.joint_names)
    np.testing.assert_allclose([r.wmise for r in rows], expected_wmise, rtol=1e-12)
    np.testing.assert_allclose([r.wmcnr for r in rows], expected_wmcnr, rtol=1e-12)
    assert {(r.controller, r.platform, r.arm) for r in rows} == {("grv_frc_PD", "sin_r2p0", "sine")}
    assert 1e-6 < rows[0].wmise < 1e-2  # a 10 ms lag on a 0.5 rad sine: the decade of Appendix E


def test_stamp_matching_with_dropped_and_duplicated_messages(signals):
    t = signals.state_stamp_s
    keep_states = np.setdiff1d(np.arange(t.size), [10, 11, 700])          # states dropped
    reference_index = np.sort(np.concatenate([np.arange(t.size), [5, 300]]))  # duplicated
    reference_index = reference_index[reference_index != 1200]            # a reference dropped
    run = run_from(signals, state_stamp_s=t[keep_states], position=signals.position[keep_states],
                   velocity=signals.velocity[keep_states],
                   applied_torque=signals.command_torque[keep_states],
                   reference_stamp_s=t[reference_index],
                   reference_position=signals.reference_position[reference_index],
                   reference_velocity=signals.reference_velocity[reference_index])
    rows = analyze_run(run)
    both = np.setdiff1d(keep_states, [1200])  # samples present in both topics
    expected = metrics.wmise(signals.reference_position[both], signals.position[both], t[both])
    np.testing.assert_allclose([r.wmise for r in rows], expected, rtol=1e-12)
    assert rows[0].samples == both.size
    assert rows[0].unmatched_states == 1 and rows[0].unmatched_references == 3
    assert rows[0].duplicate_messages == 2


def test_command_gap_is_filled_on_the_grid(signals):
    t = signals.state_stamp_s
    keep = np.setdiff1d(np.arange(t.size), [400])
    rows = analyze_run(run_from(signals, command_stamp_s=t[keep],
                                command_torque=signals.command_torque[keep]))
    assert rows[0].filled_command_gaps == 1
    full = analyze_run(run_from(signals))
    np.testing.assert_allclose([r.wmcnr for r in rows], [r.wmcnr for r in full], rtol=0.05)


def test_velocity_command_uses_the_applied_torque(signals):
    t = signals.state_stamp_s
    rows = analyze_run(run_from(signals, command_torque=np.empty((t.size, 0))))
    assert rows[0].torque_source == "applied"
    np.testing.assert_allclose([r.wmcnr for r in rows], metrics.wmcnr(signals.command_torque, t))
    with pytest.raises(AnalysisError, match="neither the command nor the joint states carry"):
        analyze_run(run_from(signals, command_torque=np.empty((t.size, 0)),
                             applied_torque=np.empty((t.size, 0))))


def test_bad_run_shapes_are_refused(signals):
    with pytest.raises(AnalysisError, match=r"run memory: position has shape \(10, 6\)"):
        analyze_run(run_from(signals, position=signals.position[:10]))
    t = signals.state_stamp_s
    with pytest.raises(AnalysisError, match="fewer than 2 reference stamps match"):
        analyze_run(run_from(signals, reference_stamp_s=t + 1e-3))  # half a cycle off: no pair


def test_bag_and_arrays_give_the_same_numbers(tmp_path, signals):
    run = run_from(signals, gravity_stamp_s=signals.state_stamp_s,
                   gravity_estimate=signals.gravity_estimate,
                   imu_stamp_s=signals.state_stamp_s, imu_acceleration=signals.imu_acceleration)
    write_run_bag(tmp_path / "run", run)
    from_bag = run_data_from_bag(str(tmp_path / "run"))
    assert from_bag.config == CONFIG
    np.testing.assert_allclose(from_bag.imu_acceleration, signals.imu_acceleration)
    assert [(r.wmise, r.wmcnr) for r in analyze_run(from_bag)] == \
        [(r.wmise, r.wmcnr) for r in analyze_run(run)]


def test_tables_csv_json_markdown(signals):
    rows = analyze_run(run_from(signals)) + analyze_run(
        run_from(signals, config={**CONFIG, "controller": "PD"}))
    parsed = list(csv.DictReader(io.StringIO(rows_to_csv(rows))))
    assert list(parsed[0]) == ["controller", "platform", "arm", "joint", "wmise", "wmcnr", "samples",
                               "expected_samples", "complete"]
    assert len(parsed) == 12 and float(parsed[0]["wmise"]) == pytest.approx(rows[0].wmise, rel=1e-6)
    assert json.loads(rows_to_json(rows))[6]["controller"] == "PD"
    markdown = rows_to_markdown(rows)
    assert "| controller | S1 | S2 | E1 | E2 | W1 | W2 |" in markdown
    assert "Platform trajectory: sin_r2p0, PA10 trajectory: sine." in markdown
    wmise_table = markdown.split("## Control noise")[0]
    lines = [line for line in wmise_table.splitlines() if line.startswith("| grv_frc_PD")
             or line.startswith("| PD")]
    assert len(lines) == 2  # controllers as rows
    mantissa, exponent = f"{rows[0].wmise:.2e}".split("e")
    assert f"| {mantissa}e{int(exponent)} |" in lines[0]  # thesis notation, e.g. 2.76e-4


def test_bar_order_by_s1_s2_e1_sum():
    values = {"A": {"S1": 3, "S2": 3, "E1": 3, "E2": 0}, "B": {"S1": 1, "S2": 1, "E1": 1, "E2": 99},
              "C": {"S1": 5, "S2": 0, "E1": 0}, "D": {"S1": 1}}
    assert bar_order(values) == ["B", "C", "A"]  # D lacks S2 and E1


def test_analyze_cli_good_and_bad_bags(bags, tmp_path, capsys):
    arguments = ["analyze", str(bags / "good"), str(bags / "noconfig"), str(bags / "nocommand"),
                 str(bags / "backwards"), str(bags / "truncated"), str(bags / "nowhere"),
                 "--format", "csv", "--plots", str(tmp_path / "plots")]
    assert main(arguments) == 1
    out, err = capsys.readouterr()
    parsed = list(csv.DictReader(io.StringIO(out)))
    assert len(parsed) == 6 and {r["controller"] for r in parsed} == {"grv_frc_PD"}
    assert f"bag {bags / 'noconfig'}: no configuration" in err
    assert f"bag {bags / 'nocommand'}: missing topic /pa10/command" in err
    assert f"bag {bags / 'backwards'}: non-monotonic stamps on /pa10/reference" in err
    assert f"bag {bags / 'truncated'}: truncated or corrupt" in err
    assert f"bag {bags / 'nowhere'}: no such file or directory" in err
    assert "5 of 6 bags could not be analysed" in err
    plots = sorted(p.name for p in (tmp_path / "plots").iterdir())
    assert plots == ["bars_wmcnr_sin_r2p0_sine.png", "bars_wmise_sin_r2p0_sine.png",
                     "good_error.png", "good_gravity.png", "good_tva.png"]


def test_analyze_cli_markdown_exit_zero(bags, capsys):
    assert main(["analyze", str(bags / "good")]) == 0
    out = capsys.readouterr().out
    assert out.startswith("## Angle WMISE") and "## Control noise ratio WMCNR" in out
