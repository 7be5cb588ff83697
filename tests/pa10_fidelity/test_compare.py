"""The statistics on synthetic results with known answers."""
from __future__ import annotations

import math

import pytest

from pa10_fidelity import FAMILIES, JOINTS, UnknownNameError, compare, family_of, parse_results
from pa10_fidelity.compare import figures, gravity_source_of, spearman
from pa10_fidelity.report import cells_csv, tables_csv, to_markdown

pytestmark = pytest.mark.parallel

N_CONTROLLERS = 38  # Appendix E's 39 rows less PA10_vel
CELLS_ALL, CELLS_TRAIN, CELLS_HELDOUT = 14 * 38 * 6, 6 * 38 * 6, 8 * 38 * 6


def _report(make_csv, scale, **kw):
    return compare(parse_results(make_csv(scale, **kw), "synthetic"))


@pytest.fixture(scope="module")
def twice(make_csv):
    return _report(make_csv, lambda c: 2.0)


def test_twice_everywhere(twice):
    for split, n in (("all", CELLS_ALL), ("train", CELLS_TRAIN), ("heldout", CELLS_HELDOUT)):
        s = twice.summary(split)
        assert s.figures.cells == n and s.figures.missing == 0
        assert s.median_factor == pytest.approx(2.0, rel=1e-6)
        assert s.figures.within_2x == 1.0 and s.figures.within_3x == 1.0
        assert s.figures.bias == pytest.approx(math.log10(2.0), abs=1e-6)
        assert s.mean_spearman_sum == pytest.approx(1.0) and s.mean_spearman_base == pytest.approx(1.0)
        assert all(v == pytest.approx(math.log10(2.0), abs=1e-6) for v in s.bias_per_joint.values())
    assert [t.table for t in twice.tables_of("train")] == [f"E.{i}" for i in range(1, 7)]
    assert [t.table for t in twice.tables_of("heldout")] == [f"E.{i}" for i in range(7, 15)]
    assert all(t.spearman_sum == pytest.approx(1.0) and t.ranked_controllers == N_CONTROLLERS
               for t in twice.tables)
    assert twice.excluded == ("PA10_vel",) and not twice.missing and twice.unmatched_rows == 0
    assert "PA10_vel" not in {c.controller for c in twice.cells}


def test_exact_match_and_pa10_vel_included(make_csv):
    report = compare(parse_results(make_csv(lambda c: 1.0)), exclude=())
    s = report.summary()
    assert s.figures.cells == 14 * 39 * 6 and s.median_factor == pytest.approx(1.0)
    assert s.figures.bias == pytest.approx(0.0, abs=1e-6)
    assert "PA10_vel" in s.bias_per_family


def test_model_based_five_times_better(make_csv):
    report = _report(make_csv, lambda c: 0.2 if family_of(c.row) in ("Wen-Bayard", "Slotine-Li") else 1.0)
    s = report.summary()
    assert s.bias_per_family["Wen-Bayard"] == pytest.approx(-math.log10(5.0), abs=1e-6)
    assert s.bias_per_family["Slotine-Li"] == pytest.approx(-math.log10(5.0), abs=1e-6)
    assert s.bias_per_family["PD"] == pytest.approx(0.0, abs=1e-6)
    assert s.cells_per_family["Wen-Bayard"] == 8 * 14 * 6 and s.cells_per_family["Slotine-Li"] == 8 * 14 * 6
    assert s.median_factor == pytest.approx(1.0, abs=1e-6)          # 22 of 38 controllers exact
    assert s.figures.within_2x == pytest.approx(22 / 38)
    assert s.figures.within_3x == pytest.approx(22 / 38)


def test_wrist_ten_times_worse(make_csv):
    report = _report(make_csv, lambda c: 10.0 if c.joint in ("E2", "W1", "W2") else 1.0)
    s = report.summary()
    assert s.bias_per_joint["E2"] == pytest.approx(1.0, abs=1e-6)
    assert s.bias_per_joint["S1"] == pytest.approx(0.0, abs=1e-6)
    assert s.figures.within_2x == pytest.approx(0.5) and s.figures.within_3x == pytest.approx(0.5)
    assert s.median_factor == pytest.approx(10 ** 0.5, rel=1e-5)    # median of |r| in {0, 1}, half each
    # the S1+S2+E1 ranking is untouched
    assert s.mean_spearman_base == pytest.approx(1.0)


def test_missing_cells_reported_not_dropped(make_csv):
    text = make_csv(lambda c: None if c.table == "E.7" or (c.table == "E.1" and c.row == "PD") else 3.0)
    report = compare(parse_results(text))
    assert len(report.missing) == 38 * 6 + 6
    assert report.summary("heldout").figures.missing == 38 * 6
    assert report.summary("train").figures.missing == 6
    assert report.summary("all").figures.cells == CELLS_ALL - 38 * 6 - 6
    e7 = next(t for t in report.tables if t.table == "E.7")
    assert e7.figures.cells == 0 and e7.figures.median_factor is None and e7.spearman_sum is None
    e1 = next(t for t in report.tables if t.table == "E.1")
    assert e1.figures.missing == 6 and e1.ranked_controllers == 37
    md = to_markdown(report)
    assert "234 Appendix E cells are missing" in md
    assert "E.7 | sin_r1p2_pi2 | sine | heldout | 0 | 228 | n/a" in md


def test_unmatched_rows_counted(make_csv):
    extra = "".join(f"grv_PD,zero,sine,{j},1.0e-5,1.0e-2\n" for j in ("S1", "S2", "E1", "E2", "W1", "W2"))
    extra += "".join(f"PD,sin_r2p2,sine,{j},1.0e-5,1.0e-2\n" for j in ("S1", "S2", "E1", "E2", "W1", "W2"))
    report = compare(parse_results(make_csv(lambda c: 2.0) + extra))
    assert report.unmatched_rows == 12 and len(report.unmatched_runs) == 2
    assert report.summary().median_factor == pytest.approx(2.0, rel=1e-6)


def test_partial_campaign_only_some_tables(make_csv):
    report = compare(parse_results(make_csv(lambda c: 2.0, tables={"E.1", "E.2"},
                                                 controllers={"PD", "PID", "W-B_FULL", "S-L_FULL"})))
    s = report.summary("train")
    assert s.figures.cells == 2 * 4 * 6
    assert s.figures.missing == CELLS_TRAIN - 2 * 4 * 6
    assert report.summary("heldout").figures.cells == 0
    assert report.summary("heldout").median_factor is None
    assert "n/a" in to_markdown(report, "heldout")


def test_spearman_and_figures():
    assert spearman([1, 2, 3, 4], [10, 20, 30, 40]) == pytest.approx(1.0)
    assert spearman([1, 2, 3, 4], [4, 3, 2, 1]) == pytest.approx(-1.0)
    assert spearman([1, 2, 3], [1, 1, 1]) is None
    assert spearman([1, 2], [1, 2]) is None
    assert spearman([1, 2, 2, 3], [1, 2, 3, 4]) == pytest.approx(0.9486832980505138)
    assert figures([]).median_factor is None


def test_families_from_the_registry(make_csv):
    assert family_of("PD") == family_of("PID") == "PD"
    assert family_of("sat_sl") == family_of("slid") == "sliding"
    assert family_of("grv_frc_PD_adap") == "grv_frc PD"
    assert family_of("grv_frc_slid_s_rp") == family_of("grv_frc_sat_sl") == "grv_frc sliding"
    assert family_of("lin_noCC_s_acc") == "linearisation"
    assert family_of("W-B_noCC_adap") == family_of("Wen-Bayard") == "Wen-Bayard"
    assert family_of("S-L_FULL_s_rp") == "Slotine-Li"
    assert family_of("PA10_vel") == "PA10_vel" and family_of("grv_PD") == "grv PD"
    assert gravity_source_of("W-B_FULL_s_acc") == "accelerometer"
    from pa10_controllers import controller_names

    assert {family_of(c) for c in controller_names()} == set(FAMILIES)
    with pytest.raises(UnknownNameError, match="unknown controller 'PDX'; valid: PD, PID"):
        family_of("PDX")
    with pytest.raises(UnknownNameError):
        compare(parse_results(make_csv()), exclude=("nope",))


def test_unknown_split(twice):
    with pytest.raises(UnknownNameError, match="valid: train, heldout, all"):
        twice.summary("test")
    with pytest.raises(UnknownNameError, match="valid: train, heldout, all"):
        to_markdown(twice, "test")


def test_csv_outputs(twice):
    cells = cells_csv(twice.cells_of("train")).splitlines()
    assert cells[0].startswith("table,platform,arm,split,controller,family")
    assert len(cells) == 1 + CELLS_TRAIN
    assert cells[1].startswith("E.1,zero,sine,train,PD,PD,constant,S1,2.200e-05,4.400000e-05,+0.3010")
    tables = tables_csv(twice).splitlines()
    assert len(tables) == 1 + 14 + 3 and tables[-1].startswith("all,,,all,3192,0,2,1,1,")


def test_torque_tables_against_model_eval():
    from pa10_fidelity import ResultsFileError, load_real_arm
    from pa10_fidelity.torque import compare_torque, parse_model_eval

    t = load_real_arm().table("7.1")
    lines = ["arm,platform,variant,joint,torque_wmise"]
    lines += [f"sine,sin_r2p0,{v},{j},{3 * t.value(v, j):.6e}" for v in t.row_names for j in JOINTS
              if not (v == "no mPV" and j == "W2")]
    stats = compare_torque(parse_model_eval("\n".join(lines) + "\n"))
    assert [s.table for s in stats] == ["7.1"]
    f = stats[0].figures
    assert (f.cells, f.missing) == (29, 1) and f.median_factor == pytest.approx(3.0, rel=1e-6)
    assert f.within_2x == 0.0 and f.within_3x == 1.0 and stats[0].split == "train"
    with pytest.raises(ResultsFileError, match="expected the header"):
        parse_model_eval("a,b\n")
    with pytest.raises(ResultsFileError, match="must be finite and > 0"):
        parse_model_eval("arm,platform,variant,joint,torque_wmise\nsine,zero,full,S1,nan\n")
