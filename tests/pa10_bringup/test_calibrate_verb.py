"""`pa10 calibrate`: the verb's arguments and its refusals (one line, exit 2, nothing lost).

The fit itself is tested with a synthetic campaign in tests/pa10_fidelity/test_calibrate.py;
here every case is refused before any run starts."""
from __future__ import annotations

import pytest

from pa10_bringup.cli import build_parser, main

pytestmark = pytest.mark.parallel


def test_the_pa10_command_has_the_verb_with_the_training_defaults():
    args = build_parser("calibrate").parse_args(["calibrate", "--out", "p.yaml"])
    assert args.tables == "E.1,E.2,E.5,E.6" and args.params == "friction" and args.budget_min == 30.0
    assert "PD" in args.controllers.split(",") and callable(args.func)
    assert args.torque_tables == "auto"  # the Tables 7.x of the training tables' motions


@pytest.mark.parametrize("extra, message", [
    (["--tables", "E.9"], "E.9 (sin2_s20/sine) is held out"),
    (["--tables", "E.1,X.1"], "unknown table 'X.1'"),
    (["--controllers", "PD,Wen-Bayardo"], "unknown controller 'Wen-Bayardo'"),
    (["--params", "friction,backlash"], "unknown parameter group"),
    (["--torque-tables", "7.1,7.6"], "7.6 (sin_r2p2/ssine) is held out"),
    (["--torque-tables", "E.3"], "not one of Tables 7.1-7.12"),
    (["--optimiser", "trf"], "trf optimiser fits the Appendix E cells only"),
    (["--base-plant", "/no/such/plant.yaml"], "neither a preset"),
])
def test_bad_names_are_one_line_and_exit_2(tmp_path, capsys, extra, message):
    assert main(["calibrate", "--out", str(tmp_path / "p.yaml"), "--no-progress", *extra]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1, err
    assert not (tmp_path / "p.yaml").exists()


def test_a_corrupt_state_file_is_one_line_exit_2_and_kept(tmp_path, capsys):
    state = tmp_path / "p.yaml.state.json"
    state.write_text("{not json")
    assert main(["calibrate", "--out", str(tmp_path / "p.yaml"), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "is corrupt" in err and "it is kept" in err and len(err.strip().splitlines()) == 1, err
    assert state.read_text() == "{not json"


@pytest.mark.parametrize("budget", ["0", "-3", "1e9", "soon"])
def test_a_bad_budget_is_refused_by_argparse(tmp_path, capsys, budget):
    with pytest.raises(SystemExit) as exit_:
        main(["calibrate", "--out", str(tmp_path / "p.yaml"), "--budget-min", budget])
    assert exit_.value.code == 2 and "--budget-min" in capsys.readouterr().err
