"""PlantConfig: the documented default, the clean plant, switches and bad values."""
import numpy as np
import pytest

from pa10_dynamics import PA10Model
from pa10_sim import EFFECTS, ArmCommand, ArmPlant, PlantConfig, PlantError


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
                               model.friction_table.static_positive * 1.1)
    q = np.array([0.0, 0.6, 0.8, 0.0, 0.5, 0.0])
    assert abs(plant.true_model.gravity(q)[1]) > abs(model.gravity(q)[1]) + 1.0
    clean = ArmPlant(model, PlantConfig.clean(), np.random.default_rng(0))
    assert clean.true_model is model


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
