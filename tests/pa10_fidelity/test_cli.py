"""`pa10 fidelity`: outputs and exit codes (one line, never a traceback, on bad input)."""
from __future__ import annotations

import subprocess
import sys

import pytest

from pa10_bringup.cli import build_parser
from pa10_fidelity.cli import main

pytestmark = pytest.mark.parallel

HEADER = "controller,platform,arm,joint,wmise,wmcnr"


@pytest.fixture
def results(tmp_path, make_csv):
    path = tmp_path / "results.csv"
    path.write_text(make_csv(lambda c: 2.0))
    return path


def test_the_pa10_command_has_the_verb():
    parser = build_parser("fidelity")
    args = parser.parse_args(["fidelity", "r.csv", "--split", "heldout", "--out", "d", "--plot", "p.png"])
    assert (args.results, args.split, args.out, args.plot) == ("r.csv", "heldout", "d", "p.png")
    assert callable(args.func)


def test_summary_on_stdout(results, capsys):
    assert main([str(results)]) == 0
    out = capsys.readouterr().out
    assert out.startswith("# Fidelity:")
    assert "| held-out (E.7-E.14" in out and "| 2.00 | 100 % | 100 % | +0.30 | 1.00 | 1.00 |" in out


def test_out_dir_and_plot(results, tmp_path, capsys):
    out = tmp_path / "fid"
    plot = tmp_path / "fid" / "sim_vs_real.png"
    assert main([str(results), "--out", str(out), "--plot", str(plot), "--split", "heldout"]) == 0
    line = capsys.readouterr().out
    assert "fidelity (heldout): 1824 cells, 0 missing, median factor 2.00" in line
    assert {p.name for p in out.iterdir()} == {"fidelity.md", "fidelity_tables.csv", "fidelity_cells.csv",
                                              "sim_vs_real.png"}
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert len((out / "fidelity_cells.csv").read_text().splitlines()) == 1 + 1824
    assert "| E.1 |" not in (out / "fidelity.md").read_text()


def test_missing_cells_file(tmp_path, capsys, make_csv):
    path = tmp_path / "results.csv"
    path.write_text(make_csv(lambda c: None if c.table == "E.14" else 2.0))
    assert main([str(path), "--out", str(tmp_path / "o")]) == 0
    assert "228 missing" in capsys.readouterr().out
    assert len((tmp_path / "o" / "fidelity_missing.csv").read_text().splitlines()) == 1 + 228


@pytest.mark.parametrize(("content", "message"), [
    (None, "cannot read"),
    ("", "empty file"),
    (HEADER + "\nPD,zero,sine,S1,nan,1\n", "wmise is nan"),
    (HEADER + "\nPD,zero,sine\n", "3 cells, expected 6"),
])
def test_bad_input_exits_2_with_one_line(tmp_path, capsys, content, message):
    path = tmp_path / "results.csv"
    if content is not None:
        path.write_text(content)
    assert main([str(path)]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("pa10 fidelity: ") and message in lines[0]


def test_unknown_exclude(results, capsys):
    assert main([str(results), "--exclude", "nope"]) == 2
    assert "unknown controller 'nope'" in capsys.readouterr().err


def test_as_a_process_no_traceback(tmp_path):
    bad = tmp_path / "results.csv"
    bad.write_text("garbage\n")
    proc = subprocess.run([sys.executable, "-m", "pa10_fidelity.cli", str(bad)], capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and len(proc.stderr.splitlines()) == 1


def test_bad_plot_format_and_unwritable_out(results, tmp_path, capsys):
    assert main([str(results), "--plot", str(tmp_path / "p.nosuchformat")]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and "p.nosuchformat" in err[0]
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert main([str(results), "--out", str(blocker / "sub")]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith("pa10 fidelity: ")


def _model_eval_csv(path, table, factor):
    """A model_eval.csv with every cell of Table `table` = factor x the real arm's."""
    from pa10_fidelity import JOINTS, load_real_arm

    t = load_real_arm().table(table)
    lines = ["arm,platform,variant,joint,torque_wmise"]
    lines += [f"{t.arm},{t.platform},{v},{j},{factor * t.value(v, j):.6e}" for v in t.row_names for j in JOINTS]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_model_eval_files_add_the_torque_tables_train_and_held_out_apart(results, tmp_path, capsys):
    train = _model_eval_csv(tmp_path / "me_7.1.csv", "7.1", 3.0)
    heldout = _model_eval_csv(tmp_path / "me_7.5.csv", "7.5", 1.5)
    assert main([str(results), "--model-eval", str(train), "--model-eval", str(heldout)]) == 0
    out = capsys.readouterr().out
    assert "## Torque: Tables 7.1-7.12" in out
    assert "| train, every variant | 30 | 0 | 3.00 | 0 % | 100 % | +0.48 |" in out
    assert "| heldout, full model | 6 | 0 | 1.50 | 100 % | 100 % | +0.18 |" in out
    assert "| 7.5 sin_r2p2/sine (heldout) | 6 | 0 | 1.50 |" in out
    assert main([str(results), "--model-eval", str(train), "--out", str(tmp_path / "fid")]) == 0
    assert "torque.md" in capsys.readouterr().out
    assert (tmp_path / "fid" / "torque.md").read_text().startswith("## Torque")


@pytest.mark.parametrize("content, message", [
    (None, "cannot read"),
    ("a,b\n", "expected the header"),
    ("arm,platform,variant,joint,torque_wmise\nsine,sin_r2p0,full model,S1,-1\n", "must be finite and > 0"),
])
def test_a_bad_model_eval_file_is_one_line_and_exit_2(results, tmp_path, capsys, content, message):
    path = tmp_path / "me.csv"
    if content is not None:
        path.write_text(content)
    assert main([str(results), "--model-eval", str(path)]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1, err


def test_a_cell_in_two_model_eval_files_is_refused(results, tmp_path, capsys):
    a = _model_eval_csv(tmp_path / "a.csv", "7.1", 2.0)
    b = _model_eval_csv(tmp_path / "b.csv", "7.1", 2.0)
    assert main([str(results), "--model-eval", str(a), "--model-eval", str(b)]) == 2
    assert "also in an earlier --model-eval file" in capsys.readouterr().err
