"""pa10_fidelity.calibrate: the fit, its state file, its refusals and the plant file it writes.

The campaign is replaced by a synthetic one (the one place a campaign is plugged in): every cell
of joint j is the real arm's value times (s_j / s_true_j)^2, s the candidate plant's per-joint
friction scale, so the answer is known: s_true. The torque cells (Tables 7.x) likewise, through a
synthetic torque function: the full-model row times (s_j / t_true_j)^2."""
from __future__ import annotations

import json
import math
from dataclasses import replace
from types import MappingProxyType

import numpy as np
import pytest

from pa10_fidelity import UnknownNameError, load_real_arm
from pa10_fidelity.calibrate import (
    Calibration,
    CalibrationError,
    StateFileError,
    Subset,
    auto_torque_tables,
    checked_subset,
    soft_l1_loss,
    write_plant,
)
from pa10_fidelity.real_arm import JOINTS
from pa10_fidelity.results import SimCell, SimResults
from pa10_sim import PlantConfig, load_plant

pytestmark = pytest.mark.parallel

TRUE_SCALES = (1.3, 0.9, 1.6, 2.2, 2.6, 1.9)  # joint_friction_scale of the "real" arm
SUBSET = Subset(tables=("E.1", "E.5"), controllers=("PD", "W-B_FULL"), duration_s=20.0, seed=0)


class SyntheticCampaign:
    """sim = real x (s_j / s_true_j)^2 per joint; counts the candidates it was asked to run."""

    def __init__(self, fail: set[str] = frozenset()):
        self.candidates = 0
        self.calls = 0
        self.fail = fail

    def __call__(self, plant_files, subset, real):
        self.calls += 1
        out = []
        for path in plant_files:
            self.candidates += 1
            scales = load_plant(str(path)).joint_friction_scale
            cells = {}
            for controller, platform, arm in subset.runs(real):
                table = real.appendix_e_table(platform, arm)
                if controller in self.fail:
                    continue
                for j, joint in enumerate(JOINTS):
                    wmise = table.value(controller, joint) * (scales[j] / TRUE_SCALES[j]) ** 2
                    cells[(controller, platform, arm, joint)] = SimCell(controller, platform, arm, joint, wmise, None, 0)
            out.append(SimResults(str(path), MappingProxyType(cells)))
        return out


def calibration(tmp_path, campaign, **kwargs):
    return Calibration(SUBSET, state_path=tmp_path / "state.json", budget_s=kwargs.pop("budget_s", 600.0),
                       campaign=campaign, **kwargs)


def test_the_fit_recovers_the_per_joint_friction_of_a_synthetic_arm(tmp_path):
    result = calibration(tmp_path, SyntheticCampaign()).run()
    np.testing.assert_allclose(result.plant.joint_friction_scale, TRUE_SCALES, rtol=0.02)
    assert result.best.loss < 1e-4 < result.before.loss
    assert result.best.median_factor == pytest.approx(1.0, abs=0.02)
    assert result.provenance["loss"]["before"] > result.provenance["loss"]["after"]


@pytest.mark.parametrize("optimiser, stop_after", [("trf", 4), ("profile", 8)])
def test_an_interrupted_calibration_resumes_from_its_state_file_without_rerunning(tmp_path, optimiser, stop_after):
    first = SyntheticCampaign()
    partial = calibration(tmp_path, first, max_evaluations=stop_after, optimiser=optimiser).run()
    assert first.candidates == stop_after == partial.evaluations
    state = json.loads((tmp_path / "state.json").read_text())
    assert len(state["evaluations"]) == stop_after
    second = SyntheticCampaign()
    resumed = calibration(tmp_path, second, optimiser=optimiser).run()
    assert resumed.resumed == stop_after and second.candidates == resumed.evaluations - stop_after
    fresh = calibration(tmp_path / "fresh", SyntheticCampaign(), optimiser=optimiser).run()
    assert resumed.best.x == fresh.best.x  # the replay follows the uninterrupted path exactly


@pytest.mark.parametrize("optimiser", ["trf", "profile"])
def test_each_optimiser_recovers_the_synthetic_arm(tmp_path, optimiser):
    result = calibration(tmp_path, SyntheticCampaign(), optimiser=optimiser).run()
    np.testing.assert_allclose(result.plant.joint_friction_scale, TRUE_SCALES, rtol=0.02)
    assert result.converged and optimiser in json.loads((tmp_path / "state.json").read_text())["settings"]["optimiser"]


class CoupledCampaign(SyntheticCampaign):
    """As SyntheticCampaign, and each joint's cells also feel the next joint's friction (the
    dynamic coupling), with a non-smooth step (stiction: held or broken away)."""

    def __call__(self, plant_files, subset, real):
        coupled = []
        for path, sim in zip(plant_files, super().__call__(plant_files, subset, real)):
            ratio = np.array(load_plant(str(path)).joint_friction_scale) / np.array(TRUE_SCALES)
            cells = {}
            for key, cell in sim.cells.items():
                j = JOINTS.index(key[3])
                held = 1.5 if ratio[j] > 1.2 else 1.0
                factor = ratio[(j + 1) % len(JOINTS)] ** 0.5 * held
                cells[key] = SimCell(cell.controller, cell.platform, cell.arm, cell.joint, cell.wmise * factor, None, 0)
            coupled.append(SimResults(sim.source, MappingProxyType(cells)))
        return coupled


def test_the_profile_search_keeps_a_point_only_when_the_whole_loss_falls(tmp_path):
    result = calibration(tmp_path, CoupledCampaign(), optimiser="profile").run()
    state = json.loads((tmp_path / "state.json").read_text())
    losses = [e["loss"] for e in state["evaluations"]]
    assert result.best.loss == min(losses) < losses[0] / 100  # coupled and non-smooth: still found
    np.testing.assert_allclose(result.plant.joint_friction_scale, TRUE_SCALES, rtol=0.03)


def test_a_base_plant_on_its_bounds_starts_from_itself_with_either_optimiser(tmp_path):
    # the default plant's static levels lie on their bounds (0.5 and 2.5); trf starts strictly
    # inside them, and the loss before is still the base plant's own
    for optimiser in ("trf", "profile"):
        result = calibration(tmp_path / optimiser, SyntheticCampaign(), groups=("friction", "static"),
                             max_evaluations=4, optimiser=optimiser).run()
        assert result.before.x == pytest.approx(list(np.log(load_plant(None).joint_friction_scale
                                                             + load_plant(None).joint_static_scale)))


def test_an_unknown_optimiser_is_refused_listing_the_valid_ones(tmp_path):
    with pytest.raises(UnknownNameError, match="unknown optimiser 'lbfgs'; valid: profile, trf"):
        calibration(tmp_path, SyntheticCampaign(), optimiser="lbfgs")


def test_the_budget_stops_the_fit_at_the_best_point_so_far(tmp_path):
    campaign = SyntheticCampaign()
    result = calibration(tmp_path, campaign, budget_s=1e-9).run()
    assert campaign.candidates == 1 and not result.converged  # x0 runs, then the budget is spent
    assert result.best.x == result.before.x


def test_a_corrupt_state_file_is_refused_and_kept(tmp_path):
    state = tmp_path / "state.json"
    state.write_text('{"format": "pa10_fidelity.calibrate_state/1", "settings": {')
    with pytest.raises(StateFileError, match="state.json is corrupt .* it is kept"):
        calibration(tmp_path, SyntheticCampaign())
    assert state.read_text().endswith('"settings": {')


def test_the_state_file_of_another_calibration_is_refused(tmp_path):
    calibration(tmp_path, SyntheticCampaign(), max_evaluations=1).run()
    with pytest.raises(StateFileError, match="belongs to another calibration .*subset"):
        Calibration(Subset(tables=("E.1",), controllers=("PD",)), state_path=tmp_path / "state.json",
                    budget_s=60.0, campaign=SyntheticCampaign())


def test_cells_of_failed_runs_count_as_far_off_not_as_absent(tmp_path):
    result = calibration(tmp_path, SyntheticCampaign(fail={"PD"}), max_evaluations=1).run()
    assert sum(r == 2.0 for r in result.before.residuals) == 2 * len(JOINTS)


def test_the_plant_file_loads_everywhere_and_says_where_it_came_from(tmp_path):
    result = calibration(tmp_path, SyntheticCampaign()).run()
    path = write_plant(result, tmp_path / "plants" / "fitted.yaml")
    plant = load_plant(str(path))
    assert plant == result.plant and isinstance(plant, PlantConfig)
    text = path.read_text()
    for fact in ("split: train", "sha256:", "E.1 (zero/sine)", "E.5 (sin_r0p2/sine)", "W-B_FULL", "seed: 0",
                 "budget_min: 10.0", "before:", "after:", "date:"):
        assert fact in text


@pytest.mark.parametrize("tables, controllers, error, message", [
    (["E.7"], ["PD"], CalibrationError, r"E.7 \(sin_r1p2_pi2/sine\) is held out"),
    (["E.99"], ["PD"], UnknownNameError, "unknown table 'E.99'"),
    (["7.1"], ["PD"], UnknownNameError, "not an Appendix E table"),
    (["E.1"], ["NOPE"], UnknownNameError, "unknown controller 'NOPE'"),
    (["E.1"], ["PA10_vel"], UnknownNameError, "unknown controller 'PA10_vel'"),
    (["E.1"], ["grv_PD"], UnknownNameError, "unknown controller 'grv_PD'"),
])
def test_the_subset_takes_training_tables_and_appendix_e_controllers_only(tables, controllers, error, message):
    with pytest.raises(error, match=message):
        checked_subset(tables, controllers)


def test_the_subset_accepts_table_spellings_and_drops_repeats():
    subset = checked_subset(["e.2", "Table E.2"], ["PD", "PD"])
    assert (subset.tables, subset.controllers) == (("E.2",), ("PD",))


def test_unknown_groups_and_bad_budgets_are_refused(tmp_path):
    with pytest.raises(UnknownNameError, match="unknown parameter group.*valid: friction, static"):
        calibration(tmp_path, SyntheticCampaign(), groups=("backlash",))
    with pytest.raises(CalibrationError, match="budget must be > 0"):
        calibration(tmp_path, SyntheticCampaign(), budget_s=0.0)
    with pytest.raises(CalibrationError, match="neither a preset"):
        calibration(tmp_path, SyntheticCampaign(), base_plant=str(tmp_path / "none.yaml"))


def test_soft_l1_is_quadratic_near_zero_and_linear_far_out():
    f = math.log10(2.0)
    assert soft_l1_loss(np.array([1e-3])) == pytest.approx(1e-6, rel=1e-3)
    assert soft_l1_loss(np.array([100 * f])) == pytest.approx(2 * f * 100 * f, rel=0.02)


def test_the_default_subset_is_training_only():
    real = load_real_arm()
    subset = Subset()
    assert all(real.table(t).split == "train" for t in subset.tables)
    assert {p for _, p, _ in subset.runs(real)} == {"zero", "sin_r0p2"}
    assert checked_subset(subset.tables, subset.controllers) == subset


def test_two_groups_fit_twelve_parameters_with_one_campaign_per_group_per_jacobian(tmp_path):
    campaign = SyntheticCampaign()
    result = calibration(tmp_path, campaign, groups=("friction", "static"), max_evaluations=3, optimiser="trf",
                         base_plant="uncalibrated").run()
    assert result.evaluations == 3 == campaign.candidates  # the start and one perturbation per group
    assert campaign.calls == 2  # both groups' perturbations in ONE campaign call
    assert len(result.before.x) == 12 and result.plant.joint_static_scale != ()
    assert "joint_static_scale" in result.provenance["fitted"]


# -- torque cells (Tables 7.x' full-model row) --------------------------------------------------
TORQUE_SUBSET = Subset(tables=("E.1", "E.5"), controllers=("PD", "W-B_FULL"), duration_s=20.0, seed=0,
                       torque_tables=("7.3", "7.4"))


class SyntheticTorque:
    """torque WMISE of joint j = the real full-model cell x (s_j / t_true_j)^2; fails the tables in ``fail``."""

    def __init__(self, true_scales=TRUE_SCALES, fail: set[str] = frozenset()):
        self.true_scales, self.fail, self.candidates = true_scales, fail, 0

    def __call__(self, plant_files, subset, real):
        out = []
        for path in plant_files:
            self.candidates += 1
            scales = load_plant(str(path)).joint_friction_scale
            out.append({(t, joint): real.value(t, "full model", joint) * (scales[j] / self.true_scales[j]) ** 2
                        for t in subset.torque_tables if t not in self.fail for j, joint in enumerate(JOINTS)})
        return out


def torque_calibration(tmp_path, torque, **kwargs):
    return Calibration(TORQUE_SUBSET, state_path=tmp_path / "state.json", budget_s=600.0,
                       campaign=kwargs.pop("campaign", SyntheticCampaign()), torque=torque, **kwargs)


def test_torque_cells_follow_the_angle_cells_and_weigh_half_the_loss(tmp_path):
    # angle cells exact, every torque cell a factor 10 off: loss = 0.5 x soft_l1(1 decade)
    far = SyntheticTorque(true_scales=tuple(s / math.sqrt(10.0) for s in TRUE_SCALES))
    start = tmp_path / "true.yaml"
    replace(PlantConfig.default(), joint_friction_scale=TRUE_SCALES).save(start, "test: the synthetic arm's friction")
    result = torque_calibration(tmp_path, far, base_plant=str(start), max_evaluations=1).run()
    residuals = np.array(result.before.residuals)
    assert residuals.size == 2 * 2 * 6 + 2 * 6  # angle cells (2 tables x 2 controllers x 6), then torque
    np.testing.assert_allclose(residuals[:24], 0.0, atol=1e-9)
    np.testing.assert_allclose(residuals[24:], 1.0, atol=1e-9)
    assert result.before.loss == pytest.approx(0.5 * soft_l1_loss(np.array([1.0])))
    assert result.before.median_factor == pytest.approx(1.0) and result.before.torque_median_factor == pytest.approx(10.0)


def test_the_fit_with_torque_cells_recovers_a_consistent_synthetic_arm(tmp_path):
    result = torque_calibration(tmp_path, SyntheticTorque()).run()
    np.testing.assert_allclose(result.plant.joint_friction_scale, TRUE_SCALES, rtol=0.02)
    assert result.best.torque_median_factor == pytest.approx(1.0, abs=0.02)
    assert result.provenance["torque_tables"] == ["7.3 (sin_r0p2/sine), row 'full model'",
                                                  "7.4 (sin_r0p2/ssine), row 'full model'"]
    assert result.provenance["loss"]["torque_cells"] == 12


def test_angle_and_torque_cells_that_disagree_pull_the_fit_between_them(tmp_path):
    # the torque cells' arm has the identified friction (1.0); the angle cells' arm TRUE_SCALES
    result = torque_calibration(tmp_path, SyntheticTorque(true_scales=(1.0,) * 6)).run()
    fitted = np.array(result.plant.joint_friction_scale)
    low, high = np.minimum(1.0, TRUE_SCALES), np.maximum(1.0, TRUE_SCALES)
    assert np.all(fitted >= low * 0.97) and np.all(fitted <= high * 1.03)
    assert np.all(np.abs(np.log(fitted / np.sqrt(low * high))) < np.log(high / low) / 2 + 0.03)  # near the middle
    assert 1.0 < result.best.median_factor and 1.0 < result.best.torque_median_factor


def test_the_state_file_keeps_the_torque_figures_and_a_resume_replays_them(tmp_path):
    first = SyntheticTorque()
    torque_calibration(tmp_path, first, max_evaluations=8).run()
    state = json.loads((tmp_path / "state.json").read_text())
    assert state["settings"]["subset"]["torque_tables"] == ["7.3", "7.4"] and state["settings"]["torque_weight"] == 0.5
    assert all(e["torque_median_factor"] > 0 for e in state["evaluations"])
    second = SyntheticTorque()
    resumed = torque_calibration(tmp_path, second, max_evaluations=8).run()
    assert first.candidates == 8 and second.candidates == 0 and resumed.resumed == 8


def test_a_failed_torque_run_counts_as_far_off(tmp_path):
    result = torque_calibration(tmp_path, SyntheticTorque(fail={"7.4"}), max_evaluations=1).run()
    assert sum(r == 2.0 for r in result.before.residuals[24:]) == len(JOINTS)


def test_the_gradient_fit_refuses_torque_cells(tmp_path):
    with pytest.raises(CalibrationError, match="trf optimiser fits the Appendix E cells only"):
        torque_calibration(tmp_path, SyntheticTorque(), optimiser="trf")


@pytest.mark.parametrize("torque_tables, error, message", [
    (["7.5"], CalibrationError, r"7.5 \(sin_r2p2/sine\) is held out"),
    (["E.3"], UnknownNameError, "not one of Tables 7.1-7.12"),
    (["7.99"], UnknownNameError, "unknown table '7.99'"),
])
def test_the_subset_takes_training_torque_tables_only(torque_tables, error, message):
    with pytest.raises(error, match=message):
        checked_subset(["E.1"], ["PD"], torque_tables=torque_tables)


def test_the_torque_tables_of_the_training_motions_are_found_from_the_angle_tables():
    assert auto_torque_tables(["E.1", "E.2", "E.3", "E.4", "E.5", "E.6"]) == ("7.1", "7.2", "7.3", "7.4")
    assert auto_torque_tables(["E.5"]) == ("7.3",)
    assert auto_torque_tables(["E.1", "E.2"]) == ()  # the fixed base has no Table 7.x
