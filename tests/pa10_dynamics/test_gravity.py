"""Gravity: eq. 4.1 (with the erratum corrected) and the generic gravity matrix of eq. 8.1."""
import numpy as np
import pytest

from pa10_dynamics import PA10Model, PA10Parameters

pytestmark = pytest.mark.parallel


def eq_4_1(q, p: PA10Parameters, g=9.81):
    """Eq. 4.1 as printed, with (q2 + q3) in place of the misprinted (q2 - q3) (reference sheet)."""
    m = p.masses
    (rx2, ry2, _), r3, r4, r5, r6 = p.coms[1], p.coms[2], p.coms[3], p.coms[4], p.coms[5]
    a2, d4, d6 = p.dh_a[1], p.dh_d[3], p.dh_d[5]
    s23, c23 = np.sin(q[1] + q[2]), np.cos(q[1] + q[2])
    wrist = m[4] * r5[2] + m[5] * (d6 + r6[2])
    arm = d4 * m[3:].sum() + m[3] * r4[1] + m[2] * r3[2]
    g2 = -g * (a2 * np.sin(q[1]) * m[1:].sum() + m[1] * (ry2 * np.cos(q[1]) + rx2 * np.sin(q[1]))
               + (arm + np.cos(q[4]) * wrist) * s23 + c23 * np.cos(q[3]) * np.sin(q[4]) * wrist)
    g3 = -g * ((arm + wrist * np.cos(q[4])) * s23 + c23 * np.cos(q[3]) * np.sin(q[4]) * wrist)
    g4 = g * s23 * np.sin(q[3]) * np.sin(q[4]) * wrist
    g5 = -g * (s23 * np.cos(q[3]) * np.cos(q[4]) + c23 * np.sin(q[4])) * wrist
    return np.array([0.0, g2, g3, g4, g5, 0.0])


def test_gravity_equals_corrected_eq_4_1_at_random_configurations():
    model = PA10Model()
    rng = np.random.default_rng(1)
    for q in rng.uniform(-np.pi, np.pi, (200, 6)):
        np.testing.assert_allclose(model.gravity(q, g=(0.0, 0.0, -9.81)), eq_4_1(q, model.params), atol=1e-9, rtol=0)


def test_printed_eq_4_1_with_q2_minus_q3_is_wrong():
    # the erratum is real: the misprinted sign does not describe this DH chain
    model = PA10Model()
    q = np.array([0.0, 0.4, 0.7, 0.3, 0.5, 0.0])
    q_flipped = q.copy()
    q_flipped[2] = -q[2]  # evaluates (q2 - q3) where the corrected formula has (q2 + q3)
    assert np.abs(eq_4_1(q_flipped, model.params) - model.gravity(q)).max() > 1.0


def test_gravity_matrix_is_linear_in_the_gravity_vector():
    model = PA10Model()
    rng = np.random.default_rng(2)
    for _ in range(20):
        q, g = rng.uniform(-np.pi, np.pi, 6), rng.normal(size=3) * 5.0
        assert model.gravity_matrix(q).shape == (6, 3)
        np.testing.assert_allclose(model.gravity(q, g), model.gravity_matrix(q) @ g, atol=1e-12)


def test_level_gravity_loads_no_torque_on_s1_and_w2():
    model = PA10Model()
    tau = model.gravity(np.array([0.3, 0.8, -0.5, 1.0, 0.7, 0.2]))
    assert tau[0] == pytest.approx(0.0, abs=1e-12) and tau[5] == pytest.approx(0.0, abs=1e-12)
    assert abs(tau[1]) > 10.0  # S2 carries the arm


def test_payload_adds_its_weight_at_the_flange():
    base = PA10Model()
    loaded = PA10Model(PA10Parameters.load(payload_mass=2.0, payload_com=(0.0, 0.0, 0.05)))
    q = np.array([0.0, np.pi / 2, 0.0, 0.0, 0.0, 0.0])  # upper arm horizontal, forearm horizontal too
    extra = loaded.gravity(q) - base.gravity(q)
    lever = np.linalg.norm(loaded.tool_pose(q)[:2, 3]) + 0.05  # flange distance + payload com along z6
    assert abs(extra[1]) == pytest.approx(2.0 * 9.81 * lever, rel=1e-6)


def test_gravity_switched_off_is_zero():
    model = PA10Model().with_terms(gravity=False)
    np.testing.assert_array_equal(model.gravity(np.ones(6)), np.zeros(6))
