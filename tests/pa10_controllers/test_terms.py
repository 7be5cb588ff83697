"""The terms laws are composed of: their equations, and the batch (N, 6) form of the elementwise
ones equal to the per-state form row by row."""
from __future__ import annotations

import numpy as np
import pytest

import pa10_controllers as pc
from pa10_controllers import terms

RNG = np.random.default_rng(3)
KP, KI, KD = RNG.uniform(100, 4000, 6), RNG.uniform(10, 500, 6), RNG.uniform(10, 400, 6)
LAM, PHI, K = RNG.uniform(5, 50, 6), RNG.uniform(0.3, 2.0, 6), RNG.uniform(10, 200, 6)
FEEDBACKS = {
    "pd": terms.pd(KP, KD), "pid": terms.pid(KP, KI, KD), "sat_sliding": terms.sat_sliding(LAM, PHI, K),
    "sliding": terms.sliding(LAM, KD), "linearised_pd": terms.linearised_pd(KP, KD),
}


@pytest.mark.parametrize("name", list(FEEDBACKS))
def test_feedback_terms_take_a_batch(name: str) -> None:
    e, ed, qdd, integral = (RNG.standard_normal((50, 6)) for _ in range(4))
    term = FEEDBACKS[name]
    batch = term(e, ed, qdd, integral)
    assert batch.shape == (50, 6)
    for i in range(50):
        assert term(e[i], ed[i], qdd[i], integral[i]).tolist() == batch[i].tolist()


def test_the_feedback_equations() -> None:
    e, ed, qdd, integral = (RNG.standard_normal(6) for _ in range(4))
    np.testing.assert_allclose(FEEDBACKS["pd"](e, ed, qdd, integral), -KP * e - KD * ed, rtol=1e-14)        # 5.3
    np.testing.assert_allclose(FEEDBACKS["pid"](e, ed, qdd, integral), -KP * e - KD * ed - KI * integral,
                               rtol=1e-14)                                                               # 5.5
    np.testing.assert_allclose(FEEDBACKS["sat_sliding"](e, ed, qdd, integral),
                               -K * np.clip((ed + LAM * e) / PHI, -1, 1), rtol=1e-14)                    # 5.8
    np.testing.assert_allclose(FEEDBACKS["sliding"](e, ed, qdd, integral), -KD * (ed + LAM * e), rtol=1e-14)
    np.testing.assert_allclose(FEEDBACKS["linearised_pd"](e, ed, qdd, integral), qdd - KD * ed - KP * e,
                               rtol=1e-14)                                                               # 5.12


def test_adaptation_errors_and_limits_take_a_batch() -> None:
    e, ed = RNG.standard_normal((20, 6)), RNG.standard_normal((20, 6))
    for adaptation in (terms.pd_adaptation(KP / KD), terms.sat_sliding_adaptation(LAM, PHI),
                       terms.sliding_adaptation(LAM)):
        batch, _ = adaptation(e, ed)
        for i in range(20):
            assert adaptation(e[i], ed[i])[0].tolist() == batch[i].tolist()
    limit = np.full(6, 50.0)
    u = RNG.normal(0, 60, (20, 6))
    clipped, flags = terms.clip_torque(u, limit)
    saturate = terms.torque_saturation(limit)
    for i in range(20):
        row, row_flags, any_flag = saturate(u[i])
        assert row.tolist() == clipped[i].tolist() and row_flags.tolist() == flags[i].tolist()
        assert any_flag == bool(flags[i].any())
    command, clipped_v = terms.velocity_limiter(np.ones(6))(RNG.normal(0, 2, (20, 6)))
    assert np.all(np.abs(command) <= 1.0) and clipped_v.shape == (20, 6)


def test_push_back_and_anti_windup() -> None:
    lower, upper, limit = np.full(6, -1.0), np.full(6, 1.0), np.arange(1.0, 7.0)
    push = terms.joint_limit_push_back(lower, upper, limit)
    u = np.zeros(6)
    assert push(np.zeros(6), u, terms.NOT_SATURATED) is None
    pushed = push(np.array([1.0, -1.0, 0.0, 2.0, 0.0, 0.0]), u, terms.NOT_SATURATED)
    assert pushed is not None
    assert pushed[0].tolist() == [-1.0, 2.0, 0.0, -4.0, 0.0, 0.0]
    assert pushed[1].tolist() == [True, True, False, True, False, False]
    integrate = terms.anti_windup_integrator(np.full(6, 1.0))
    e = np.full(6, 0.1)
    assert integrate(np.zeros(6), e, np.zeros(6), 0.002, terms.NOT_SATURATED, False).tolist() == (e * 0.002).tolist()
    held = integrate(np.zeros(6), e, np.array([2.0, 0, 0, 0, 0, 0]), 0.002,
                     np.array([False, True, False, False, False, False]), True)
    assert held.tolist() == [0.0, 0.0] + [0.1 * 0.002] * 4


def test_registry_names_and_make() -> None:
    assert pc.names() == pc.controller_names() and len(pc.names()) == 40
    assert pc.make("Wen-Bayard").name == "W-B_FULL"
    with pytest.raises(pc.ControllerError, match="valid: PD, PID"):
        pc.make("W-B_FULL_adapt")
