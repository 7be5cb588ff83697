"""The reproduction report: verdict rules, claims from hand-made results, missing runs, and
`pa10 report --quick` end to end (every claim line present, numbers computed)."""
import csv
import re

import numpy as np
import pytest

from pa10_analysis.model_eval import ModelEvalResult
from pa10_analysis.report import (
    VERDICTS,
    ReportError,
    ReportInputs,
    claim_keys,
    count_verdict,
    evaluate_claims,
    fidelity_section,
    ratio_verdict,
    render_report,
    report_configs,
    verdict_rule,
)
from pa10_bringup.cli import main
from pa10_metrics.run import ResultRow

pytestmark = pytest.mark.parallel

JOINTS = ("S1", "S2", "E1", "E2", "W1", "W2")
# claims that cannot be computed from the lab's runs (their reason is in the report)
NOT_COMPUTABLE = set()  # every claim can now be computed (8.4.3 runs its own experiments)


def test_ratio_verdict_holds_to_the_factor_1_5_rule():
    assert ratio_verdict(10.0, 10.0) == "reproduced"
    assert ratio_verdict(6.8, 10.0) == "reproduced" and ratio_verdict(14.9, 10.0) == "reproduced"
    assert ratio_verdict(4.0, 7.1) == "partly"           # 'four-fold' against 7.1x: 1.78x off
    assert ratio_verdict(1 / 0.57, 1 / 0.7, as_change=True) == "reproduced"  # -43 % where the thesis says -30 %
    assert ratio_verdict(1 / 0.5, 1 / 0.7, as_change=True) == "partly"       # -50 %: 1.67x the change
    assert ratio_verdict(1.02, 1 / 0.7, as_change=True) == "partly"          # -2 % where the thesis says -30 %
    assert ratio_verdict(0.9, 10.0) == "not reproduced"  # the opposite direction
    assert "within a factor 1.5 of the thesis' figure" in verdict_rule()
    assert "ordering claim is reproduced when the ordering holds" in verdict_rule()
    with pytest.raises(ReportError):
        ratio_verdict(float("nan"), 10.0)
    with pytest.raises(ReportError, match="!= 1"):
        ratio_verdict(2.0, 1.0)


def test_count_verdict():
    assert count_verdict(3, 3) == "reproduced"
    assert count_verdict(2, 4) == "partly"
    assert count_verdict(1, 4) == "not reproduced"


def _rows(platform, arm, controller, wmise, wmcnr=0.01):
    return [ResultRow(controller, platform, arm, j, wmise, wmcnr) for j in JOINTS]


def _claim(claims, key):
    return next(c for c in claims if c.key == key)


def test_fig_8_5_claims_from_hand_made_results():
    # S1+S2+E1 sums: PD 3e-2, grv_frc_PD 3e-3 (ten-fold), s_rp 2.1e-3 (-30 %), s_acc 2.0e-3 (-5 %),
    # adap 5e-4 (four-fold)
    rows = []
    for controller, value in (("PD", 1e-2), ("grv_frc_PD", 1e-3), ("grv_frc_PD_s_rp", 7e-4),
                              ("grv_frc_PD_s_acc", 6.65e-4), ("grv_frc_PD_adap", 1.6625e-4)):
        rows += _rows("sin_r1p2_pi2", "ssine", controller, value)
    claims = evaluate_claims(ReportInputs(rows, {}, 20.0, 0))
    ten = _claim(claims, "8.4.1-pd-vs-grv-frc")
    assert ten.verdict == "reproduced" and "S1+S2+E1 10" in ten.measured and ten.why == ""
    assert _claim(claims, "8.4.1-rp").verdict == "reproduced"
    assert "-30% change" in _claim(claims, "8.4.1-rp").measured
    acc = _claim(claims, "8.4.1-acc")
    assert acc.verdict == "partly" and "-5% change" in acc.measured and acc.why  # partly: a reason is given
    assert _claim(claims, "8.4.1-adap").verdict == "reproduced"
    assert _claim(claims, "8.4.1-pd-vs-adap").verdict == "partly"  # 60x: 1.67x off the thesis' 100x (factor 1.5)


def test_opposite_direction_is_not_reproduced_and_says_why():
    rows = _rows("sin_r1p2_pi2", "ssine", "PD", 1e-4) + _rows("sin_r1p2_pi2", "ssine", "grv_frc_PD", 1e-3)
    claim = _claim(evaluate_claims(ReportInputs(rows, {}, 20.0, 0)), "8.4.1-pd-vs-grv-frc")
    assert claim.verdict == "not reproduced" and "friction" in claim.why


def test_model_variant_ordering_claim_from_hand_made_tables():
    variants = ("full model", "no mPF", "no mPV", "no mPV no mPF", "no platform")
    per_variant = np.array([1.0, 3.0, 1.1, 3.2, 10.0])[:, None] * np.full((5, 6), 0.01)
    evals = {case: ModelEvalResult(case[0], case[1], "moving", 20.0, 0, variants, JOINTS, per_variant)
             for case in (("sine", "sin_r2p0"), ("ssine", "sin_r2p2"))}
    claims = evaluate_claims(ReportInputs([], evals, 20.0, 0))
    ordering = _claim(claims, "7.1-ordering")
    assert ordering.verdict == "reproduced"
    assert "full model < no mPV < no mPF < no mPV no mPF < no platform" in ordering.measured
    assert _claim(claims, "7.5-pv").verdict == "reproduced"
    assert _claim(claims, "7.5-gravity").verdict == "reproduced"  # 10 / 3.2 on S1, S2, E1
    assert _claim(claims, "7.4-wrist").verdict == "not reproduced"  # the wrist columns vary 10x here


def test_missing_runs_are_not_evaluated_naming_the_run():
    claims = evaluate_claims(ReportInputs([], {}, 0.6, 0))
    assert [c.key for c in claims] == list(claim_keys())
    # every claim but the convergence one (which runs its own short experiments) needs the campaign
    others = [c for c in claims if c.key != "8.4.3-convergence"]
    assert all(c.verdict == "not evaluated" and c.measured == "-" for c in others)
    assert "too short to converge" in _claim(claims, "8.4.3-convergence").why
    assert "no run PD / sin_r1p2_pi2 / ssine" in _claim(claims, "8.4.1-pd-vs-grv-frc").why
    assert "no model evaluation sine / zero" in _claim(claims, "fig5.4-gravity").why
    text = render_report(ReportInputs([], {}, 0.6, 0), claims)
    assert f"0 reproduced, 0 partly, 1 not reproduced, {len(claims) - 1} not evaluated" in text


def test_the_adaptive_estimate_converges_as_in_figs_8_10_to_8_13_on_the_reports_plant():
    # on the uncalibrated plant 2.02 s / 2.29 s against 1.5 s / 1.8 s: within the factor 1.5; on the
    # calibrated default the higher friction slows it to 2.5 s / 2.8 s (not reproduced,
    # bench/results/fidelity_calibration.md)
    claim = _claim(evaluate_claims(ReportInputs([], {}, 20.0, 0, plant="uncalibrated")), "8.4.3-convergence")
    assert claim.verdict == "reproduced", claim


def test_report_configs_cover_every_claims_runs():
    names = {(c.controller, c.platform, c.arm) for c in report_configs(1.0)}
    for needed in (("PD", "sin_r1p2_pi2", "ssine"), ("grv_frc_PD_adap", "sin_r1p2_pi2", "ssine"),
                   ("W-B_FULL_adap", "zero", "sine"), ("S-L_FULL_s_acc", "sin_r0p2", "ssine"),
                   ("lin_FULL_s_acc", "zero", "sine"), ("W-B_FULL_adap", "sea_all_2", "sine")):
        assert needed in names


@pytest.fixture(scope="module")
def quick_report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    assert main(["report", "--out", str(out), "--quick", "--jobs", "2", "--no-progress"]) == 0
    return out


def _claim_table(text):
    lines = text.split("## Conclusions")[1].split("\n## ")[0].splitlines()
    return [[cell.strip() for cell in line.strip().strip("|").split("|")] for line in lines
            if re.match(r"^\| \d+ \|", line)]


def test_quick_report_has_every_claim_with_numbers(quick_report):
    text = (quick_report / "REPORT.md").read_text()
    table = _claim_table(text)
    assert len(table) == len(claim_keys())
    claims = evaluate_claims(ReportInputs([], {}, 1.0, 0))  # for the statements, in order
    for row, claim in zip(table, claims):
        _number, source, statement, _thesis, measured, verdict, why = row
        assert source == claim.source and statement == claim.statement.replace("|", "/")
        assert verdict.strip("*") in VERDICTS
        if claim.key in NOT_COMPUTABLE:
            assert verdict == "**not evaluated**" and why
            continue
        assert verdict != "**not evaluated**", (claim.key, why)
        assert re.search(r"\d", measured), (claim.key, measured)
        assert "nan" not in measured.lower() and "inf" not in measured.lower()
        if verdict != "**reproduced**":
            assert why, claim.key  # every shortfall says why


def test_quick_report_writes_tables_csv_and_plots(quick_report):
    text = (quick_report / "REPORT.md").read_text()
    assert "Platform trajectory: sin_r1p2_pi2, PA10 trajectory: ssine." in text  # Appendix E/F layout
    assert "| model \\ joint | S1 | S2 | E1 | E2 | W1 | W2 |" in text
    rows = list(csv.DictReader((quick_report / "results.csv").open()))
    assert len(rows) == 6 * len(report_configs(1.0))
    model_rows = list(csv.DictReader((quick_report / "model_eval.csv").open()))
    assert len(model_rows) == 6 * (7 + 5 + 5)
    plots = sorted(p.name for p in (quick_report / "plots").glob("*.png"))
    assert "model_eval_sine_zero.png" in plots and "bars_wmise_sin_r1p2_pi2_ssine.png" in plots
    for name in plots:
        assert f"(plots/{name})" in text


@pytest.mark.parametrize("argv", [["report"], ["report", "--out", "x", "--jobs", "0"],
                                  ["report", "--out", "x", "--duration", "-2"]])
def test_cli_refuses_bad_arguments(argv, capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(argv)
    assert exit_info.value.code == 2
    assert "error" in capsys.readouterr().err


def test_the_fidelity_section_gives_train_and_heldout_figures_of_the_reports_runs():
    from pa10_fidelity import load_real_arm

    real = load_real_arm()
    rows = []
    for table, factor in (("E.1", 2.0), ("E.7", 4.0)):  # a training and a held-out table
        t = real.table(table)
        for controller in ("PD", "grv_frc_PD", "W-B_FULL", "S-L_FULL"):
            for joint in JOINTS:
                rows.append(ResultRow(controller, t.platform, t.arm, joint, factor * t.value(controller, joint), 0.01))
    text = "\n".join(fidelity_section(rows))
    assert "## Fidelity to the real arm" in text
    assert "| training (E.1-E.6) | 24 | 2.00 | 100% | 100% | +0.30 | 1.00 | 1 |" in text
    assert "| held-out (E.7-E.14) | 24 | 4.00 | 0% | 0% | +0.60 | 1.00 | 1 |" in text
