"""Table 4.4 kinematics, the geometric Jacobian, and bad input on every entry point."""
import numpy as np
import pytest

from pa10_dynamics import BaseMotion, DynamicsError, PA10Model

pytestmark = pytest.mark.parallel


@pytest.fixture(scope="module")
def model():
    return PA10Model()


def test_zero_configuration_stands_straight_up(model):
    frames = model.forward_kinematics(np.zeros(6))
    assert len(frames) == 7
    np.testing.assert_allclose(frames[0], np.eye(4))
    np.testing.assert_allclose(model.tool_pose(np.zeros(6))[:3, 3], [0.0, 0.0, 0.317 + 0.45 + 0.48 + 0.07], atol=1e-12)


def test_s2_positive_leans_the_arm_towards_base_x(model):
    # section 4.2.1: base x points along positive S2 angles with S1 at zero
    assert model.tool_pose(np.array([0.0, 0.5, 0.0, 0.0, 0.0, 0.0]))[0, 3] > 0.4


def test_geometric_jacobian_matches_finite_differences(model):
    q = np.array([0.3, -0.4, 0.8, 0.2, -0.6, 1.0])
    jac, h = model.jacobian(q), 1e-7
    for j in range(6):
        dq = np.zeros(6)
        dq[j] = h
        plus, minus = model.tool_pose(q + dq), model.tool_pose(q - dq)
        np.testing.assert_allclose((plus[:3, 3] - minus[:3, 3]) / (2 * h), jac[:3, j], atol=1e-7)
        w_hat = (plus[:3, :3] - minus[:3, :3]) / (2 * h) @ model.tool_pose(q)[:3, :3].T
        np.testing.assert_allclose([w_hat[2, 1], w_hat[0, 2], w_hat[1, 0]], jac[3:, j], atol=1e-7)


GOOD = np.zeros(6)
BASE = BaseMotion.from_roll_pitch(0.1, 0.1)


@pytest.mark.parametrize("bad, label", [(np.zeros(5), "shape"), ([0, 0, np.nan, 0, 0, 0], "finite"),
                                        (np.array([0, 0, 0, np.inf, 0, 0]), "finite"), ("abcdef", ""), (0.3, "shape")])
@pytest.mark.parametrize("call, argument", [
    (lambda m, x: m.gravity(x), "q"),
    (lambda m, x: m.gravity_matrix(x), "q"),
    (lambda m, x: m.mass_matrix(x), "q"),
    (lambda m, x: m.coriolis(GOOD, x), "qd"),
    (lambda m, x: m.friction(x), "qd"),
    (lambda m, x: m.inverse_dynamics(GOOD, GOOD, x), "qdd"),
    (lambda m, x: m.inverse_dynamics(x, GOOD, GOOD, BASE), "q"),
    (lambda m, x: m.forward_dynamics(GOOD, GOOD, x), "u"),
    (lambda m, x: m.forward_dynamics(GOOD, x, GOOD, BASE), "qd"),
    (lambda m, x: m.platform_terms(GOOD, x, BASE), "qd"),
    (lambda m, x: m.tool_pose(x), "q"),
])
def test_bad_input_raises_naming_the_argument(model, call, argument, bad, label):
    with pytest.raises(ValueError, match=rf"{argument}\b.*{label}") as error:
        call(model, bad)
    assert isinstance(error.value, DynamicsError)


def test_bad_gravity_vector_and_base_are_refused(model):
    with pytest.raises(DynamicsError, match="g must have shape"):
        model.gravity(GOOD, g=(0, -9.81))
    with pytest.raises(DynamicsError, match="base must be a BaseMotion"):
        model.inverse_dynamics(GOOD, GOOD, GOOD, base=(0.1, 0.2))


def test_unknown_term_lists_the_valid_ones(model):
    with pytest.raises(DynamicsError, match="unknown model term.*coriolis"):
        model.with_terms(corriolis=False)
    with pytest.raises(DynamicsError, match="unity_inertia"):
        model.with_terms(link_inertia=False, motor_inertia=False)
