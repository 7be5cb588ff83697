"""`pa10 identify friction|motor-inertia|check`: exit codes, files, refusals."""
import json

import numpy as np
import pytest

from pa10_bringup.cli import main
from pa10_dynamics import FrictionTable
from pa10_identify import friction_run, write_bag

pytestmark = pytest.mark.parallel


def test_friction_needs_exactly_one_source(tmp_path, capsys):
    assert main(["identify", "friction", "--out", str(tmp_path / "f.yaml")]) == 2
    assert "either --simulate or bags" in capsys.readouterr().err


def test_friction_simulate_then_from_its_bags(tmp_path, capsys):
    out, bags = tmp_path / "f.yaml", tmp_path / "bags"
    # 0.8 s runs: S1's servo loop settles at -0.1 rad/s, past its stiction, in about 0.6 s
    args = ["identify", "friction", "--simulate", "--joints", "S1", "--velocities", "0.1,1.3",
            "--warmup-s", "0", "--max-run-s", "0.8", "--out", str(out), "--bags", str(bags)]
    assert main(args) == 0
    err = capsys.readouterr().err
    assert "2 of 4 runs" in err and (tmp_path / "f.png").stat().st_size > 1000
    table = FrictionTable.load(out)
    assert np.allclose(table.joints[0].velocity, [-0.1, 0.1], atol=0.005)  # 1.3 > rated 1 rad/s: flagged
    assert "S1 +1.300 rad/s: mean velocity" in out.read_text()
    again = tmp_path / "g.yaml"
    assert len(list(bags.iterdir())) == 4
    assert main(["identify", "friction", *(str(p) for p in bags.iterdir()), "--out", str(again)]) == 0
    assert np.allclose(FrictionTable.load(again).joints[0].torque, table.joints[0].torque)


def test_friction_refuses_a_bag_that_never_reaches_a_constant_velocity(tmp_path, capsys):
    t = np.arange(1000) * 0.002
    velocity = np.zeros((1000, 6))
    velocity[:, 0] = np.linspace(0.0, 0.5, 1000)  # a ramp
    run = friction_run("ramp", "S1", 0.25, t, np.zeros((1000, 6)), velocity, np.full((1000, 6), 10.0))
    write_bag(tmp_path / "ramp", run)
    assert main(["identify", "friction", str(tmp_path / "ramp"), "--out", str(tmp_path / "f.yaml")]) == 1
    assert "run ramp: joint S1 never reaches a constant velocity" in capsys.readouterr().err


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
