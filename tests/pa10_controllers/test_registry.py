"""The registry: every thesis name, the composition behind it, aliases and loud failures."""
import pytest

import pa10_controllers as pc

pytestmark = pytest.mark.parallel

# Table 8.1 (38 controllers) + chapter 5's PD+gravity + the native velocity mode
TABLE_8_1 = [
    "PD", "sat_sl", "slid", "PID",
    "grv_frc_PD", "grv_frc_PD_s_rp", "grv_frc_PD_s_acc", "grv_frc_PD_adap",
    "grv_frc_sat_sl", "grv_frc_sat_sl_s_rp", "grv_frc_sat_sl_s_acc", "grv_frc_sat_sl_adap",
    "grv_frc_slid", "grv_frc_slid_s_rp", "grv_frc_slid_s_acc", "grv_frc_slid_adap",
    "lin_FULL", "lin_FULL_s_rp", "lin_FULL_s_acc", "lin_noCC", "lin_noCC_s_rp", "lin_noCC_s_acc",
    "W-B_FULL", "W-B_FULL_s_rp", "W-B_FULL_s_acc", "W-B_FULL_adap",
    "W-B_noCC", "W-B_noCC_s_rp", "W-B_noCC_s_acc", "W-B_noCC_adap",
    "S-L_FULL", "S-L_FULL_s_rp", "S-L_FULL_s_acc", "S-L_FULL_adap",
    "S-L_noCC", "S-L_noCC_s_rp", "S-L_noCC_s_acc", "S-L_noCC_adap",
]


def test_every_thesis_name_is_registered_once():
    names = pc.controller_names()
    assert len(TABLE_8_1) == 38
    assert sorted(names) == sorted(TABLE_8_1 + ["grv_PD", "PA10_vel"])
    assert len(set(names)) == len(names) == 40


@pytest.mark.parametrize("name, parts", [
    ("PD", ("pd", "none", "measured", "constant")),
    ("PID", ("pid", "none", "measured", "constant")),
    ("sat_sl", ("sat_sliding", "none", "measured", "constant")),
    ("slid", ("sliding", "none", "measured", "constant")),
    ("grv_PD", ("pd", "gravity", "measured", "constant")),
    ("grv_frc_PD_s_rp", ("pd", "gravity_friction", "measured", "roll_pitch")),
    ("grv_frc_sat_sl_adap", ("sat_sliding", "gravity_friction", "measured", "adaptive")),
    ("grv_frc_slid_s_acc", ("sliding", "gravity_friction", "measured", "accelerometer")),
    ("lin_FULL_s_acc", ("linearised_pd", "full", "measured", "accelerometer")),
    ("lin_noCC", ("linearised_pd", "no_cc", "measured", "constant")),
    ("W-B_FULL_adap", ("pd", "full", "reference", "adaptive")),
    ("W-B_noCC_s_rp", ("pd", "no_cc", "reference", "roll_pitch")),
    ("S-L_FULL", ("sliding", "full", "sliding", "constant")),
    ("S-L_noCC_adap", ("sliding", "no_cc", "sliding", "adaptive")),
    ("PA10_vel", ("velocity", "none", "measured", "constant")),
])
def test_a_name_is_a_composition_as_in_table_8_1(name, parts):
    law = pc.spec(name)
    assert (law.feedback, law.model, law.model_state, law.gravity) == parts


def test_composition_values_are_from_the_documented_sets():
    for name in pc.controller_names():
        law = pc.spec(name)
        assert law.feedback in pc.FEEDBACKS and law.model in pc.MODELS
        assert law.model_state in pc.MODEL_STATES and law.gravity in pc.GRAVITY_SOURCES
    # Table 8.1: no adaptive feedback linearisation (section 8.2.2)
    assert not any(n.startswith("lin_") and n.endswith("_adap") for n in pc.controller_names())


@pytest.mark.parametrize("alias, name", [
    ("grv_frc_PD_rp", "grv_frc_PD_s_rp"), ("grv_frc_PD_acc", "grv_frc_PD_s_acc"),
    ("PD+gravity", "grv_PD"), ("PD+grav+frict", "grv_frc_PD"), ("Wen-Bayard", "W-B_FULL"),
    ("Wen-B (no C+C)", "W-B_noCC"), ("Slotine-Li", "S-L_FULL"), ("S-Li (no C+C)", "S-L_noCC"),
    ("linearisation", "lin_FULL"), ("lin (no C+C)", "lin_noCC"), ("PA10 velocity", "PA10_vel"),
    ("w-b_full_adap", "W-B_FULL_adap"), ("s-l noCC s acc", "S-L_noCC_s_acc"), ("pid", "PID"),
])
def test_thesis_spellings_are_aliases(alias, name):
    assert pc.canonical_name(alias) == name
    assert pc.make_controller(alias).name == name


def test_every_canonical_name_maps_to_itself():
    assert all(pc.canonical_name(n) == n for n in pc.controller_names())
    assert all(target in pc.controller_names() for target in pc.aliases().values())


@pytest.mark.parametrize("bad", ["PDX", "", "W-B_FULL_adapt", None, 3])
def test_unknown_name_fails_listing_the_valid_ones(bad):
    with pytest.raises(pc.ControllerError) as info:
        pc.canonical_name(bad)
    assert "W-B_FULL_adap" in str(info.value) and "PA10_vel" in str(info.value)
    assert isinstance(info.value, ValueError)


def test_unknown_parameter_fails_listing_the_valid_ones():
    with pytest.raises(pc.ControllerError, match="kp_motor"):
        pc.make_controller("PD", kp=[1.0] * 6)


@pytest.mark.parametrize("params, fragment", [
    ({"kp_motor": [1.0] * 5}, "kp_motor"),
    ({"kd_motor": [1.0, 1.0, 1.0, 1.0, 1.0, -1.0]}, "kd_motor"),
    ({"sliding_phi": [0.0] * 6}, "sliding_phi"),
    ({"lin_kp": [float("nan")] * 6}, "lin_kp"),
    ({"adaptation_start_mps2": [0.0, 0.0]}, "adaptation_start_mps2"),
    ({"velocity_filter": "kalman"}, "velocity_filter"),
    ({"velocity_filter_length": 21}, "velocity_filter_length"),
    ({"torque_limit_nm": [300.0] * 6}, "rated"),
    ({"pushback_upper_rad": [-4.0] * 6}, "pushback"),
    ({"anti_windup": "yes"}, "anti_windup"),
])
def test_bad_parameter_values_are_refused_naming_the_parameter(params, fragment):
    with pytest.raises(pc.ControllerError, match=fragment):
        pc.make_controller("PID", **params)


def test_data_file_holds_the_thesis_tables():
    d = pc.load_data()
    assert d["pid"]["kp_motor"] == [61.30, 92.00, 33.00, 7.780, 17.50, 7.875]        # Table 5.1
    assert d["sliding"]["lambda_per_s"] == [8.0, 10.0, 10.0, 50.0, 50.0, 22.5]         # Table 5.2
    assert d["linearisation"]["kd_per_s"] == [40.0, 40.0, 35.0, 45.0, 75.0, 75.0]      # Table 5.4
    assert d["adaptive_gravity"]["gain_motor"] == [6400.0] * 3                         # 8.3.1


def test_registry_names_and_make() -> None:
    assert pc.names() == pc.controller_names() and len(pc.names()) == 40
    assert pc.make("Wen-Bayard").name == "W-B_FULL"
    with pytest.raises(pc.ControllerError, match="valid: PD, PID"):
        pc.make("W-B_FULL_adapt")
