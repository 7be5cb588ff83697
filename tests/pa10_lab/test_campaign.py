"""`pa10 campaign`: the matrix, its outputs, refusal of bad names, and the Dask path."""
import csv

import pytest

from pa10_analysis.tables import analyze_bags
from pa10_bringup.cli import main
from pa10_lab.campaign import (
    THESIS_PLATFORMS,
    make_matrix,
    rows_of,
    run_campaign,
    thesis_controllers,
    thesis_matrix,
)
from pa10_lab.lab import ExperimentConfig, ExperimentError


def test_the_thesis_matrix_is_appendix_e():
    matrix = thesis_matrix()
    assert len(matrix) == 546                       # 39 controllers x 7 platforms x 2 arm trajectories
    assert len(thesis_controllers()) == 39 and "PA10_vel" in thesis_controllers()
    assert {c.platform for c in matrix} == set(THESIS_PLATFORMS)
    assert {c.arm for c in matrix} == {"sine", "ssine"}


@pytest.mark.parametrize("argv, message", [
    (["--controllers", "PD,Wen-Bayrd"], "unknown 'Wen-Bayrd'; valid: PD, PID"),
    (["--platforms", "sea"], "unknown 'sea'; valid: zero, sin_r2p0"),
    (["--arms", "sine,circle"], "unknown 'circle'; valid: sine, ssine"),
])
def test_bad_names_are_refused_up_front_listing_the_valid_ones(tmp_path, capsys, argv, message):
    defaults = {"--controllers": "PD", "--platforms": "zero", "--arms": "sine"}
    for flag, value in zip(argv[::2], argv[1::2]):
        defaults[flag] = value
    args = ["campaign", "--out", str(tmp_path / "out"), "--duration", "0.1"]
    for flag, value in defaults.items():
        args += [flag, value]
    assert main(args) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "out" / "results.csv").exists()


def test_a_config_with_a_bad_value_names_it():
    with pytest.raises(ExperimentError, match="duration_s must be"):
        ExperimentConfig(duration_s=-1.0)
    with pytest.raises(ExperimentError, match="unknown plant effect 'wind'; valid: payload"):
        ExperimentConfig(plant_effects=("wind",))


def test_a_campaign_writes_results_tables_plots_and_bags_that_analyze_to_the_same_numbers(tmp_path):
    out = tmp_path / "campaign"
    status = main(["campaign", "--controllers", "PD,grv_frc_PD_adap", "--platforms", "zero,sin_r2p0", "--arms", "sine",
                   "--duration", "0.6", "--jobs", "2", "--out", str(out), "--bags", "--no-progress"])
    assert status == 0
    with open(out / "results.csv") as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0])[:6] == ["controller", "platform", "arm", "joint", "wmise", "wmcnr"]  # then the basis
    assert len(rows) == 2 * 2 * 6
    assert "| PD |" in (out / "tables.md").read_text()
    assert list((out / "plots").glob("bars_wmise_*.png"))
    bag_rows = [r for outcome in analyze_bags(sorted(str(p) for p in (out / "bags").iterdir())) for r in outcome.rows]
    by_key = {(r["controller"], r["platform"], r["joint"]): float(r["wmise"]) for r in rows}
    assert len(bag_rows) == len(rows)
    for r in bag_rows:
        assert r.wmise == pytest.approx(by_key[(r.controller, r.platform, r.joint)], rel=1e-6)


def test_one_process_and_two_give_the_same_rows():
    configs = make_matrix(["PD", "S-L_FULL_s_acc"], ["sin_r0p2"], ["ssine"], 0.5, 4)
    one = rows_of(run_campaign(configs, jobs=1, progress=False))
    two = rows_of(run_campaign(configs, jobs=2, progress=False))
    assert ([(r.controller, r.joint, r.wmise, r.wmcnr) for r in one]
            == [(r.controller, r.joint, r.wmise, r.wmcnr) for r in two])


def test_a_dask_cluster_on_loopback_runs_the_same_campaign():
    distributed = pytest.importorskip("distributed")
    configs = make_matrix(["grv_frc_PD", "PA10_vel"], ["zero"], ["sine"], 0.5, 2)
    local = rows_of(run_campaign(configs, jobs=1, progress=False))
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1", dashboard_address=None,
                                  processes=True) as cluster:
        remote = rows_of(run_campaign(configs, cluster=cluster.scheduler_address, progress=False))
    assert [(r.controller, r.joint, r.wmise) for r in remote] == [(r.controller, r.joint, r.wmise) for r in local]


def test_an_unreachable_cluster_is_a_clear_error():
    configs = make_matrix(["PD"], ["zero"], ["sine"], 0.2, 0)
    with pytest.raises(ExperimentError, match="cannot reach the Dask scheduler"):
        run_campaign(configs, cluster="tcp://127.0.0.1:9", progress=False, cluster_timeout_s=2.0)
