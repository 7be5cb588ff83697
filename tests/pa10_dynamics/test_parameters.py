"""PA10Parameters: the thesis numbers, overrides, and refusal of bad values."""
import numpy as np
import pytest
import yaml

from pa10_dynamics import PA10Model, PA10Parameters, ParameterError
from pa10_dynamics.parameters import DEFAULT_FILE

pytestmark = pytest.mark.parallel


def test_loads_the_thesis_values():
    p = PA10Parameters.load()
    assert p.joint_names == ("S1", "S2", "E1", "E2", "W1", "W2")
    assert p.masses.sum() == pytest.approx(32.78)                         # Table 4.2 total
    np.testing.assert_allclose(p.rated_torque, [232, 232, 100, 14.5, 14.5, 14.5])
    np.testing.assert_allclose(p.motor_inertia, [2.5, 2.5, 0.8, 0.06, 0.16, 0.16])  # Table 4.9
    np.testing.assert_allclose(p.dh_d, [0.317, 0, 0, 0.48, 0, 0.07])
    assert p.gravity == 9.81 and p.gear_ratio == 50.0


def test_link_inertia_is_converted_about_the_table_4_2_centre():
    p = PA10Parameters.load()
    s1 = p.links()[0]
    np.testing.assert_allclose(s1.com, [0, -0.178526, 0])
    c47 = np.array([0, -0.15705, 0])
    expected = np.diag([0.329, 0.0476, 0.313]) - 9.29 * (c47 @ c47 * np.eye(3) - np.outer(c47, c47))
    np.testing.assert_allclose(s1.inertia_com, expected)


def test_overrides_change_single_values():
    p = PA10Parameters.load(offset_x=0.5, gravity=9.81585, payload_mass=1.5, payload_inertia=0.01)
    assert p.offset_x == 0.5 and p.gravity == 9.81585
    assert p.links()[5].mass == pytest.approx(1.05 + 1.5)
    q = np.array([0.0, 1.0, 0.0, 0.0, 0.0, 0.0])
    assert abs(PA10Model(p).gravity(q)[1]) > abs(PA10Model().gravity(q)[1])  # heavier and stronger gravity


def test_unknown_override_lists_the_valid_names():
    with pytest.raises(ParameterError, match="unknown parameter override.*valid:.*offset_x"):
        PA10Parameters.load(ofset_x=0.3)


def _write(tmp_path, mutate):
    doc = yaml.safe_load(DEFAULT_FILE.read_text())
    mutate(doc)
    doc["friction_table"] = str(DEFAULT_FILE.parent / "friction_default.yaml")
    path = tmp_path / "params.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


@pytest.mark.parametrize("mutate, message", [
    (lambda d: d["links"].update(mass=[9.29, -12.43, 4.86, 3.08, 2.07, 1.05]), r"masses must be positive.*S2"),
    (lambda d: d["links"].update(mass=[9.29, 12.43, 4.86]), r"masses must have shape \(6,\)"),
    (lambda d: d["links"]["com"].pop(), r"coms must have shape \(6, 3\)"),
    (lambda d: d["links"]["inertia_origin"].__setitem__(2, [[0.0485, 0, 0], [0, -0.0471, 0], [0, 0, 0.00817]]), "link E1 inertia.*positive definite"),
    (lambda d: d["links"]["inertia_origin"].__setitem__(4, [[0.0102, 0.02, 0], [0, 0.0102, 0], [0, 0, 0.00281]]), "link W1 inertia.*symmetric"),
    (lambda d: d.update(motor_inertia=[2.5, 2.5, 0.8, 0.06, 0.16, float("nan")]), "motor_inertia must be finite"),
    (lambda d: d.pop("gear_ratio"), "gear_ratio"),
    (lambda d: d.update(format="other/1"), "format"),
])
def test_bad_values_are_refused_naming_the_field(tmp_path, mutate, message):
    path = _write(tmp_path, mutate)
    with pytest.raises(ParameterError, match=message) as error:
        PA10Parameters.load(path)
    assert str(path) in str(error.value)


def test_negative_payload_mass_is_refused():
    with pytest.raises(ParameterError, match="payload_mass"):
        PA10Parameters.load(payload_mass=-1.0)


def test_a_user_file_loads_like_the_shipped_one(tmp_path):
    path = _write(tmp_path, lambda d: d.update(offset_x=0.42))
    assert PA10Parameters.load(path).offset_x == 0.42
