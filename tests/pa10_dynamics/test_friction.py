"""The eq. 3.19 friction look-up table and its file format."""
import numpy as np
import pytest

from pa10_dynamics import FrictionTable, JointFriction, PA10Model, ParameterError

pytestmark = pytest.mark.parallel


def simple_table():
    joints = [JointFriction(np.array([-1.0, -0.1, 0.1, 1.0]), np.array([-3.0, -1.5, 1.0, 2.0]) * (i + 1),
                            static_positive=1.2 * (i + 1), static_negative=-1.6 * (i + 1)) for i in range(6)]
    return FrictionTable(joints, stick_velocity=0.01)


def test_interpolates_linearly_inside_the_measured_range():
    table = simple_table()
    f = table(np.full(6, 0.55))  # halfway between 0.1 (1.0) and 1.0 (2.0)
    np.testing.assert_allclose(f, 1.5 * np.arange(1, 7))


def test_extrapolates_the_two_boundary_points_outside():
    table = simple_table()
    # slope above 1.0 is (2 - 1) / 0.9; below -1.0 it is (-1.5 + 3) / 0.9
    np.testing.assert_allclose(table(np.full(6, 2.8)), (2.0 + 1.8 / 0.9) * np.arange(1, 7))
    np.testing.assert_allclose(table(np.full(6, -1.9)), (-3.0 - 0.9 * 1.5 / 0.9) * np.arange(1, 7))


def test_is_zero_at_zero_and_linear_to_the_first_point():
    table = simple_table()
    np.testing.assert_array_equal(table(np.zeros(6)), np.zeros(6))
    np.testing.assert_allclose(table(np.full(6, 0.05)), 0.5 * np.arange(1, 7))
    np.testing.assert_allclose(table(np.full(6, -0.05)), -0.75 * np.arange(1, 7))


def test_is_asymmetric_where_the_data_are():
    table = simple_table()
    assert table(np.full(6, -0.5))[0] != -table(np.full(6, 0.5))[0]
    default = FrictionTable.default()
    w1 = 4
    assert abs(default(np.full(6, -0.5))[w1]) > 1.2 * default(np.full(6, 0.5))[w1]  # W1 the most asymmetric


def test_joints_are_evaluated_independently():
    table = simple_table()
    qd = np.array([0.55, -0.05, 0.0, 2.8, -1.9, 0.1])
    expected = [table(np.full(6, v))[i] for i, v in enumerate(qd)]
    np.testing.assert_allclose(table(qd), expected)


def test_round_trips_through_the_file_format(tmp_path):
    table = FrictionTable.default()
    path = tmp_path / "friction.yaml"
    table.save(path, header="round trip")
    again = FrictionTable.load(path)
    qd = np.random.default_rng(0).uniform(-6, 6, (50, 6))
    for v in qd:
        np.testing.assert_array_equal(again(v), table(v))
    np.testing.assert_array_equal(again.static_negative, table.static_negative)
    assert path.read_text().startswith("# round trip")


def test_a_loaded_table_drops_into_the_model(tmp_path):
    path = tmp_path / "scaled.yaml"
    FrictionTable.default().scaled(2.0).save(path)
    model = PA10Model(friction=FrictionTable.load(path))
    qd = np.full(6, 0.3)
    np.testing.assert_allclose(model.friction(qd), 2.0 * PA10Model().friction(qd))


def test_default_static_friction_lets_the_table_4_8_experiments_move():
    # static friction below the open-loop sine amplitudes (S1, E2, W2) and the step torques (all)
    table = FrictionTable.default()
    step = np.array([4.64 / 10.0, 4.64 / 8.57, 2.00 / 8.33, 0.29 / 5.00, 0.29 / 2.31, 0.29 / 6.00]) * 50
    sine = np.array([0.55, 0.0, 0.0, 0.08, 0.0, 0.08]) * 50
    assert np.all(table.static_positive < step) and np.all(-table.static_negative < step)
    assert np.all(table.static_positive[[0, 3, 5]] < sine[[0, 3, 5]])


@pytest.mark.parametrize("mutate, message", [
    (lambda d: d.pop("format"), "format"),
    (lambda d: d["joints"].pop("E1"), "E1"),
    (lambda d: d["joints"]["S1"].update(velocity=[0.1, 0.05]), "increasing"),
    (lambda d: d["joints"]["S2"].update(velocity=[0.0, 0.1], torque=[0.0, 1.0]), "implicit"),
    (lambda d: d["joints"]["W1"].update(torque=[1.0]), "equal length"),
    (lambda d: d["joints"]["W2"].update(static_positive=-1.0), "static_positive"),
    (lambda d: d["joints"]["E2"].update(torque=[-1.0, -1.0]), "sign"),
    (lambda d: d["joints"]["S1"].pop("static_negative"), "static_negative"),
])
def test_bad_files_are_refused_with_a_clear_message(tmp_path, mutate, message):
    import yaml

    good = {"format": "pa10-friction-table/1", "joints": {
        n: {"velocity": [0.1, 1.0], "torque": [1.0, 2.0], "static_positive": 1.0, "static_negative": -1.0}
        for n in ("S1", "S2", "E1", "E2", "W1", "W2")}}
    mutate(good)
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(good))
    with pytest.raises(ParameterError, match=message) as error:
        FrictionTable.load(path)
    assert str(path) in str(error.value)


def test_unreadable_file_is_refused(tmp_path):
    with pytest.raises(ParameterError, match="cannot read"):
        FrictionTable.load(tmp_path / "missing.yaml")
    (tmp_path / "junk.yaml").write_text(": : [")
    with pytest.raises(ParameterError, match="cannot read"):
        FrictionTable.load(tmp_path / "junk.yaml")


def test_wrong_velocity_shape_is_refused():
    with pytest.raises(ParameterError, match=r"shape \(6,\)"):
        FrictionTable.default()(np.zeros(5))
