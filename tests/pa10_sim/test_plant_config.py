"""PlantConfig: the documented default, the clean plant, switches and bad values."""
from dataclasses import replace

import numpy as np
import pytest
import yaml

from pa10_dynamics import PA10Model
from pa10_sim import (
    EFFECTS,
    PARAMETER_BOUNDS,
    PLANT_PRESETS,
    ArmCommand,
    ArmPlant,
    PlantConfig,
    PlantError,
    load_plant,
)

pytestmark = pytest.mark.parallel


def test_default_turns_every_effect_on_with_the_data_file_numbers():
    config = PlantConfig.default()
    assert config.active_effects() == EFFECTS
    assert config.payload_mass == 0.5
    assert config.link_mass_scale == 1.05 and config.friction_scale == 1.1
    assert config.stiffness == (5.0e4, 5.0e4, 2.5e4, 5.0e3, 2.5e3, 5.0e3)
    assert config.encoder_resolution == pytest.approx(2 * np.pi / (8192 * 50))
    assert (config.substeps_min, config.substeps_max, config.substep_tolerance) == (2, 128, 0.1)


def test_clean_turns_every_effect_off_and_keeps_the_integrator():
    clean = PlantConfig.clean()
    assert clean.active_effects() == ()
    assert clean.substeps_min == PlantConfig.default().substeps_min
    assert PlantConfig.default().without("compliance").active_effects() == tuple(
        e for e in EFFECTS if e != "compliance")


def test_unknown_effect_lists_the_valid_ones():
    with pytest.raises(PlantError, match="valid: .*payload.*encoder_quantisation"):
        PlantConfig.default().without("backlash")


@pytest.mark.parametrize("field, value, message", [
    ("payload_mass", -1.0, "payload_mass"),
    ("link_mass_scale", 0.0, "link_mass_scale"),
    ("friction_scale", float("nan"), "friction_scale"),
    ("stiffness", (1.0, 1.0, 0.0, 1.0, 1.0, 1.0), "stiffness"),
    ("torque_noise_std", (1.0,) * 5, "torque_noise_std"),
    ("velocity_noise_std", (-1.0,) * 6, "velocity_noise_std"),
    ("substeps_min", 0, "substeps"),
    ("payload_com", (0.0, 0.0), "payload_com"),
])
def test_bad_values_are_refused_by_name(field, value, message):
    with pytest.raises(PlantError, match=message):
        PlantConfig(**{field: value})


def test_true_model_carries_payload_and_parameter_errors():
    model = PA10Model()
    plant = ArmPlant(model, PlantConfig.default(), np.random.default_rng(0))
    assert plant.true_model.params.payload_mass == 0.5
    np.testing.assert_allclose(plant.true_model.params.masses, model.params.masses * 1.05)
    np.testing.assert_allclose(plant.true_model.friction_table.static_positive,
                               model.friction_table.static_positive * np.array(PlantConfig.default().static_scales))
    q = np.array([0.0, 0.6, 0.8, 0.0, 0.5, 0.0])
    assert abs(plant.true_model.gravity(q)[1]) > abs(model.gravity(q)[1]) + 1.0
    clean = ArmPlant(model, PlantConfig.clean(), np.random.default_rng(0))
    assert clean.true_model is model


def test_plants_of_one_setting_share_their_true_model_and_step_as_with_a_fresh_one():
    """A campaign's plants share the true model of their (nominal model, model-changing settings):
    the same numbers as a plant on a model built afresh, and another setting gets its own."""
    from pa10_sim import plant as plant_module

    model, config = PA10Model(), PlantConfig.default()
    first, second = (ArmPlant(model, config, np.random.default_rng(0)) for _ in range(2))
    assert second.true_model is first.true_model is not model
    heavier = ArmPlant(model, replace(config, link_mass_scale=1.2), np.random.default_rng(0))
    assert heavier.true_model is not first.true_model
    plant_module._true_model.cache_clear()
    plant_module._link_model.cache_clear()
    fresh = ArmPlant(model, config, np.random.default_rng(0))
    assert fresh.true_model is not first.true_model
    for k in range(200):
        command = ArmCommand.torque(np.array([5.0, 30.0, 10.0, 1.0, 1.0, 0.5]) * np.sin(0.05 * k))
        second.step(command, None, 0.002)
        first.step(ArmCommand.torque(np.zeros(6)), None, 0.002)   # a plant sharing the model, between
        fresh.step(command, None, 0.002)
    assert second.measure().position.tolist() == fresh.measure().position.tolist()


def test_plant_inputs_are_checked():
    with pytest.raises(PlantError, match="rng"):
        ArmPlant(PA10Model(), PlantConfig.clean(), rng=None)
    plant = ArmPlant(PA10Model(), PlantConfig.clean(), np.random.default_rng(0))
    with pytest.raises(PlantError, match="q0"):
        plant.reset([0.0] * 5)
    with pytest.raises(PlantError, match="torque command must be finite"):
        plant.step([0.0, 0.0, float("nan"), 0.0, 0.0, 0.0])
    with pytest.raises(PlantError, match="dt"):
        plant.step(np.zeros(6), dt=0.0)
    with pytest.raises(PlantError, match="base"):
        plant.step(np.zeros(6), base="level")
    with pytest.raises(PlantError, match="mode"):
        ArmCommand("position", np.zeros(6))


# -- per-joint friction (issue 12) and plant files ---------------------------------------------
def test_the_uncalibrated_preset_has_the_scalar_on_every_joint_and_the_default_the_fit():
    config = load_plant("uncalibrated")
    assert config.joint_friction_scale == (1.0,) * 6 and config.joint_static_scale == (1.0,) * 6
    assert config.friction_scales == (1.1,) * 6 and config.static_scales == pytest.approx((1.1,) * 6)
    default = PlantConfig.default()
    assert default == replace(config, joint_friction_scale=default.joint_friction_scale,
                              joint_static_scale=default.joint_static_scale)
    # the fit (issue 12): the base joints below the identified table x 1.1, the wrist above it
    assert min(default.joint_friction_scale[3:]) > 1.0 > max(default.joint_friction_scale[:3])


def test_the_torque_fit_preset_differs_from_the_default_only_in_the_fitted_friction_and_says_where_it_came_from():
    from importlib import resources

    config, default = load_plant("torque_fit"), PlantConfig.default()
    assert config == replace(default, joint_friction_scale=config.joint_friction_scale,
                             joint_static_scale=config.joint_static_scale)
    assert config.joint_friction_scale != default.joint_friction_scale
    text = resources.files("pa10_sim").joinpath(PLANT_PRESETS["torque_fit"]).read_text()
    assert text.startswith("# PRESET 'torque_fit'") and "torque_tables:" in text and "split: train" in text


def test_joint_friction_scale_scales_each_joints_table_and_static_levels():
    model = PA10Model()
    scales = (0.5, 1.0, 1.5, 2.0, 2.5, 3.0)
    config = replace(PlantConfig.clean(), joint_friction_scale=scales)
    true = ArmPlant(model, config, np.random.default_rng(0)).true_model.friction_table
    qd = np.array([0.3, -0.2, 0.1, -0.4, 0.5, 0.05])
    np.testing.assert_allclose(true(qd), model.friction_table(qd) * np.array(scales))
    np.testing.assert_allclose(true.static_negative, model.friction_table.static_negative * np.array(scales))


def test_joint_static_scale_changes_only_the_breakaway_levels():
    model = PA10Model()
    config = replace(PlantConfig.clean(), friction_scale=1.2, joint_static_scale=(2.0, 1.0, 1.0, 1.0, 1.0, 0.5))
    true = ArmPlant(model, config, np.random.default_rng(0)).true_model.friction_table
    qd = np.array([0.3, -0.2, 0.1, -0.4, 0.5, 0.05])
    np.testing.assert_allclose(true(qd), model.friction_table(qd) * 1.2)
    np.testing.assert_allclose(true.static_positive,
                               model.friction_table.static_positive * 1.2 * np.array([2.0, 1, 1, 1, 1, 0.5]))
    assert "parameter_errors" in replace(PlantConfig.clean(), joint_static_scale=(2.0,) * 6).active_effects()
    assert replace(config, compliance=True).without("parameter_errors").static_scales == (1.0,) * 6


@pytest.mark.parametrize("field, value", [
    ("joint_friction_scale", (1.0, 1.0, 1.0, 1.0, 1.0, 3.5)),
    ("joint_friction_scale", (0.4,) * 6),
    ("joint_static_scale", (1.0, 2.6, 1.0, 1.0, 1.0, 1.0)),
])
def test_per_joint_parameters_outside_their_physical_bounds_are_refused(field, value):
    low, high = PARAMETER_BOUNDS[field]
    with pytest.raises(PlantError, match=rf"{field} must lie in \[{low:g}, {high:g}\]"):
        PlantConfig(**{field: value})


def test_a_saved_plant_file_loads_back_equal_with_its_provenance(tmp_path):
    config = replace(PlantConfig.default(), joint_friction_scale=(1.2, 0.8, 1.0, 2.0, 2.5, 1.7),
                     joint_static_scale=(1.0, 1.0, 1.5, 1.0, 1.0, 1.0))
    path = tmp_path / "fitted.yaml"
    config.save(path, "a header\nof two lines", {"split": "train", "loss": {"before": 0.3, "after": 0.1}})
    text = path.read_text()
    assert text.startswith("# a header\n# of two lines\n") and "provenance:" in text
    assert PlantConfig.load(path) == config
    assert load_plant(str(path)) == config


def test_load_plant_takes_a_preset_or_a_file_and_names_a_bad_one(tmp_path):
    assert load_plant(None) == load_plant("default") == PlantConfig.default()
    assert set(PLANT_PRESETS) >= {"default"}
    with pytest.raises(PlantError, match="neither a preset .*default.* nor a file"):
        load_plant(str(tmp_path / "missing.yaml"))
    bad = tmp_path / "bad.yaml"
    bad.write_text("parameter_errors: [1, 2\n")
    with pytest.raises(PlantError, match="bad.yaml: not YAML"):
        load_plant(str(bad))
    bad.write_text("integrator: {}\n")
    with pytest.raises(PlantError, match="bad.yaml: bad or missing field"):
        load_plant(str(bad))
    document = PlantConfig.default().to_document()
    document["parameter_errors"]["joint_friction_scale"] = [9.0] * 6
    bad.write_text(yaml.safe_dump(document))
    with pytest.raises(PlantError, match="bad.yaml: joint_friction_scale must lie in"):
        load_plant(str(bad))


def test_an_older_plant_file_without_per_joint_fields_reads_as_the_scalar(tmp_path):
    document = PlantConfig.default().to_document()
    del document["parameter_errors"]["joint_friction_scale"], document["parameter_errors"]["joint_static_scale"]
    document["parameter_errors"]["friction_scale"] = 1.3
    path = tmp_path / "old.yaml"
    path.write_text(yaml.safe_dump(document))
    assert PlantConfig.load(path).friction_scales == (1.3,) * 6
