"""`pa10 identify friction|motor-inertia|check`: exit codes, files, refusals."""
import json

import numpy as np
from pa10_dynamics import FrictionTable

from pa10_experiments.cli import main


def test_friction_needs_exactly_one_source(tmp_path, capsys):
    assert main(["identify", "friction", "--out", str(tmp_path / "f.yaml")]) == 2
    assert "either --simulate or bags" in capsys.readouterr().err


def test_friction_simulate_then_from_its_bags(tmp_path, capsys):
    out, bags = tmp_path / "f.yaml", tmp_path / "bags"
    args = ["identify", "friction", "--simulate", "--joints", "W2", "--velocities", "0.2,7.0",
            "--warmup-s", "0", "--max-run-s", "0.5", "--out", str(out), "--bags", str(bags)]
    assert main(args) == 0
    err = capsys.readouterr().err
    assert "2 of 4 runs" in err and (tmp_path / "f.png").stat().st_size > 1000
    table = FrictionTable.load(out)
    assert np.allclose(table.joints[5].velocity, [-0.2, 0.2], atol=0.01)  # 7 rad/s > rated 6.28: flagged
    # too short a window at 6.28 rad/s for a constant part: flagged in the simulated protocol ...
    assert "W2 +7.000 rad/s: run friction_W2_p7.000: joint W2 never reaches a constant" in out.read_text()
    again = tmp_path / "g.yaml"
    slow = sorted(str(p) for p in bags.iterdir() if "0.200" in p.name)
    assert len(slow) == 2
    assert main(["identify", "friction", *slow, "--out", str(again)]) == 0
    assert np.allclose(FrictionTable.load(again).joints[5].torque, table.joints[5].torque)
    capsys.readouterr()
    # ... and refused when the bag is handed in
    assert main(["identify", "friction", str(bags / "friction_W2_p7.000"), "--out", str(again)]) == 1
    assert "never reaches a constant velocity" in capsys.readouterr().err


def test_friction_from_a_bad_bag_exits_1(tmp_path, capsys):
    (tmp_path / "nobag").mkdir()
    assert main(["identify", "friction", str(tmp_path / "nobag"), "--out", str(tmp_path / "f.yaml")]) == 1
    assert "no metadata.yaml" in capsys.readouterr().err


def test_motor_inertia_and_check_require_simulate(capsys):
    assert main(["identify", "motor-inertia"]) == 2
    assert main(["identify", "check"]) == 2
    assert "pass --simulate" in capsys.readouterr().err


def test_motor_inertia_writes_yaml_and_plots(tmp_path, capsys):
    out = tmp_path / "mi.yaml"
    assert main(["identify", "motor-inertia", "--simulate", "--joints", "E2", "--out", str(out),
                 "--plots", str(tmp_path / "plots"), "--plant-without", "payload,parameter_errors"]) == 0
    assert "class (E2): k^2 I_m = 0.0" in capsys.readouterr().out
    assert sorted(p.name for p in (tmp_path / "plots").iterdir()) == [
        "motor_inertia_negative_steps.png", "motor_inertia_positive_steps.png"]
    assert "E2:" in out.read_text()


def test_check_prints_json_and_refuses_a_bad_file(tmp_path, capsys):
    assert main(["identify", "check", "--simulate", "--duration", "0.5", "--json",
                 "--plot", str(tmp_path / "c.png")]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["joint"] for r in rows] == ["S1", "E2", "W2"] and (tmp_path / "c.png").exists()
    (tmp_path / "m.yaml").write_text("S1: 1\n")
    assert main(["identify", "check", "--simulate", "--motor-inertia", str(tmp_path / "m.yaml")]) == 1
    assert "no value for joint(s)" in capsys.readouterr().err
