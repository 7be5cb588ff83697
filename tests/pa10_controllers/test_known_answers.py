"""Per law, a check with a known answer (closed loop on PA10Model, or exact algebra)."""
import numpy as np
import pytest
import scipy.linalg

import pa10_controllers as pc

pytestmark = pytest.mark.parallel

K = 50.0                                                        # gear ratio
KP = np.array([61.30, 92.00, 33.00, 7.780, 17.50, 7.875]) * K   # Table 5.1 at the joint
KI = np.array([9.00, 11.0, 6.00, 3.00, 7.00, 4.00]) * K
KD = np.array([7.67, 9.20, 2.00, 0.36, 0.35, 0.35]) * K
LAM = np.array([8.0, 10.0, 10.0, 50.0, 50.0, 22.5])             # Table 5.2
PHI = np.array([0.6, 0.5, 0.6, 1.8, 0.8, 0.8])
KSL = np.array([4.60, 4.60, 1.98, 0.28, 0.28, 0.28]) * K
KP_LIN = np.array([500.0, 1600.0, 1500.0, 2000.0, 3000.0, 3000.0])   # Table 5.4
KD_LIN = np.array([40.0, 40.0, 35.0, 45.0, 75.0, 75.0])
LEVEL = np.array([0.0, 0.0, -9.81])
Q0 = np.array([0.0, 0.5, 0.6, 0.0, 0.3, 0.0])                   # S2, E1 carry gravity here


def state_near(traj, t, rng, spread=0.002):
    q_d, qd_d, _ = traj.sample(t)
    return q_d + spread * rng.standard_normal(6), qd_d + spread * rng.standard_normal(6)


# -- robust laws: the feedback formulas of eqs. 5.3-5.8 ------------------------------------------
def test_pd_pid_and_sliding_feedback_are_the_thesis_formulas():
    rng = np.random.default_rng(3)
    traj = pc.make_trajectory("sine")
    q, qd = state_near(traj, 2.5, rng)
    q_d, qd_d, _ = traj.sample(2.5)
    e, ed = q - q_d, qd - qd_d
    u = pc.make_controller("PD", trajectory=traj).compute(2.5, q, qd).torque_nm
    np.testing.assert_allclose(u, -KP * e - KD * ed, rtol=1e-12)                       # eq. 5.3
    u = pc.make_controller("slid", trajectory=traj).compute(2.5, q, qd).torque_nm
    np.testing.assert_allclose(u, -KD * (ed + LAM * e), rtol=1e-12)                    # eq. 5.20
    u = pc.make_controller("sat_sl", trajectory=traj).compute(2.5, q, qd).torque_nm
    np.testing.assert_allclose(u, -KSL * np.clip((ed + LAM * e) / PHI, -1, 1), rtol=1e-12)  # eq. 5.8


def test_pd_leaves_the_gravity_sag_that_grv_pd_removes(model_nofriction, simulate):
    hold = pc.make_trajectory("hold", q0_rad=Q0)
    _, q_pd, qd_pd, _ = simulate(pc.make_controller("PD", model_nofriction, hold), model_nofriction, Q0, 3.0)
    _, q_g, _, _ = simulate(pc.make_controller("grv_PD", model_nofriction, hold), model_nofriction, Q0, 3.0)
    sag = q_pd[-1] - Q0
    # eq. 5.3 at rest: Kp e = -g(q) (to first order); S2 and E1 sag by about a centimetre-radian
    np.testing.assert_allclose(sag[1:3], (-model_nofriction.gravity(Q0) / KP)[1:3], rtol=0.05)
    assert sag[1] > 0.01 and np.abs(qd_pd[-1]).max() < 1e-6
    assert np.abs(q_g[-1] - Q0).max() < 1e-9                           # eq. 5.9: no error left


# -- model-based laws ----------------------------------------------------------------------------
def test_feedback_linearisation_gives_the_linear_error_dynamics_of_eq_5_15(model):
    rng = np.random.default_rng(7)
    traj = pc.make_trajectory("sine")
    for name in ("lin_FULL", "lin_noCC"):
        law = pc.make_controller(name, model if name == "lin_FULL" else model.with_terms(coriolis=False), traj)
        plant = model if name == "lin_FULL" else model.with_terms(coriolis=False)
        for t in (1.2, 2.6, 3.9):
            q, qd = state_near(traj, t, rng)
            result = law.compute(t, q, qd)
            assert not result.saturated.any()
            q_d, qd_d, qdd_d = traj.sample(t)
            qdd = plant.forward_dynamics(q, qd, result.torque_nm)
            np.testing.assert_allclose(qdd, qdd_d - KD_LIN * (qd - qd_d) - KP_LIN * (q - q_d), atol=1e-8)


def test_feedback_linearisation_error_decays_like_the_linear_system(model_nofriction, simulate):
    e0 = np.full(6, 0.01)
    hold = pc.make_trajectory("hold", q0_rad=Q0)
    times, q, _, _ = simulate(pc.make_controller("lin_FULL", model_nofriction, hold), model_nofriction,
                              Q0 + e0, 0.3, substeps=8)
    for j in range(6):
        a = np.array([[0.0, 1.0], [-KP_LIN[j], -KD_LIN[j]]])
        expected = np.array([(scipy.linalg.expm(a * t) @ [e0[j], 0.0])[0] for t in times])
        # 500 Hz zero-order hold against the continuous eq. 5.15: within 15 % of the start error
        assert np.abs((q[:, j] - Q0[j]) - expected).max() < 0.15 * e0[j]
    assert np.abs(q[-1] - Q0).max() < 1e-3


def test_wen_bayard_evaluates_the_model_along_the_reference(model):
    traj = pc.make_trajectory("sine")
    t = 2.7
    q_d, qd_d, qdd_d = traj.sample(t)
    result = pc.make_controller("W-B_FULL", model, traj).compute(t, q_d + 0.003, qd_d)
    feedforward = model.inverse_dynamics(q_d, qd_d, qdd_d) + model.friction(qd_d)   # eq. 5.17
    np.testing.assert_allclose(result.torque_nm, feedforward - KP * 0.003, atol=1e-9)
    nocc = pc.make_controller("W-B_noCC", model, traj).compute(t, q_d, qd_d).torque_nm
    np.testing.assert_allclose(nocc, feedforward - model.coriolis(q_d, qd_d), atol=1e-9)


def test_slotine_li_uses_the_reference_velocity_of_eq_5_19(model):
    traj = pc.make_trajectory("sine")
    t = 3.3
    q_d, qd_d, qdd_d = traj.sample(t)
    q, qd = q_d + 0.002, qd_d - 0.01
    e, ed = q - q_d, qd - qd_d
    qd_r, qdd_r = qd_d - LAM * e, qdd_d - LAM * ed
    expected = (model.mass_matrix(q) @ qdd_r + model.coriolis_matrix(q, qd) @ qd_r + model.gravity(q)
                + model.friction(qd) - KD * (ed + LAM * e))                                # eq. 5.21
    result = pc.make_controller("S-L_FULL", model, traj).compute(t, q, qd)
    np.testing.assert_allclose(result.torque_nm, np.clip(expected, -model.params.rated_torque,
                                                          model.params.rated_torque), atol=1e-9)
    # with qd = qd_r the Coriolis term is exactly C(q, qd) qd
    assert np.allclose(model.coriolis_matrix(q, qd) @ qd, model.coriolis(q, qd), atol=1e-9)


def test_gravity_friction_pd_is_eq_5_10(model):
    traj = pc.make_trajectory("hold", q0_rad=Q0)
    qd = np.array([0.2, -0.1, 0.05, 0.3, -0.4, 0.1])
    u = pc.make_controller("grv_frc_PD", model, traj).compute(0.1, Q0, qd).torque_nm
    np.testing.assert_allclose(u, model.gravity(Q0) + model.friction(qd) - KD * qd, atol=1e-9)


# -- gravity sources (eqs. 8.2, 8.3) -------------------------------------------------------------
def test_roll_pitch_and_accelerometer_gravity_sources(model):
    from pa10_dynamics import BaseMotion
    roll, pitch = 0.2, -0.15
    expected = BaseMotion.from_roll_pitch(roll, pitch).gravity_in_base((0.0, 0.0, -model.params.gravity))
    traj = pc.make_trajectory("hold", q0_rad=Q0)
    result = pc.make_controller("grv_frc_PD_s_rp", model, traj).compute(0.0, Q0, np.zeros(6),
                                                                        roll_pitch=(roll, pitch))
    np.testing.assert_allclose(result.gravity_base_mps2, expected, atol=1e-12)
    np.testing.assert_allclose(result.torque_nm, model.gravity(Q0, expected), atol=1e-9)
    specific_force = np.array([0.3, -0.2, 9.7])
    result = pc.make_controller("W-B_FULL_s_acc", model, traj).compute(0.0, Q0, np.zeros(6),
                                                                       specific_force=specific_force)
    np.testing.assert_allclose(result.gravity_base_mps2, -specific_force)              # eq. 8.3
    np.testing.assert_allclose(result.torque_nm, model.gravity(Q0, -specific_force), atol=1e-9)


# -- adaptive gravity (sections 8.2.2-8.2.4) -----------------------------------------------------
@pytest.mark.parametrize("name", ["W-B_FULL_adap", "S-L_FULL_adap"])
def test_adaptive_estimate_converges_from_the_wrong_start(model, simulate, name):
    start = pc.load_data()["adaptive_gravity"]["wrong_start_example_mps2"]       # (5.66, -5.66, -5.66)
    traj = pc.make_trajectory("sine")
    law = pc.make_controller(name, model, traj, adaptation_start_mps2=start)
    times, _, _, g = simulate(law, model, np.zeros(6), 2.4 + traj.lag_s, record=lambda r: r.gravity_base_mps2)
    error = np.linalg.norm(np.array(g) - LEVEL, axis=1)
    assert error[0] > 8.0
    # the estimate converges with the motion, so on the reference's own clock (t - lag_s: the
    # gentle start delays eq. 5.25 by lag_s = 0.5 s): 1.39 s, as with the pure equations
    # (ramp_time_s = 0: 1.39 s); 1.89 s from t = 0. The thesis (from its motion's start): within 1.5 s.
    reached = times[np.argmax(error < 1.0)] - traj.lag_s
    assert 1.2 < reached < 1.6
    assert error[times >= 2.0 + traj.lag_s].max() < 0.2


def test_adaptive_gravity_friction_pd_moves_close_to_gravity(model, simulate):
    law = pc.make_controller("grv_frc_PD_adap", model, pc.make_trajectory("sine"),
                             adaptation_start_mps2=(5.66, -5.66, -5.66))
    times, _, _, g = simulate(law, model, np.zeros(6), 2.4, record=lambda r: r.gravity_base_mps2)
    error = np.linalg.norm(np.array(g) - LEVEL, axis=1)
    # the simpler law's estimate wanders more, compensating missing dynamics (section 8.4.3)
    assert error[times >= 1.8].max() < 2.5 < error[0]


def test_adaptation_update_is_the_appendix_d_formula(model):
    traj = pc.make_trajectory("hold", q0_rad=Q0)
    law = pc.make_controller("grv_frc_PD_adap", model, traj)
    q, qd = Q0 + 0.001, np.full(6, 0.01)
    result = law.compute(0.0, q, qd)
    assert result.adaptation_updated and not result.saturated.any()
    err = qd + (KP / KD) * (q - Q0)                                   # e' + K_A e (eq. 8.13)
    expected = LEVEL - 6400.0 * 0.002 * (model.gravity_matrix(q) / K).T @ err
    np.testing.assert_allclose(law.gravity_estimate_mps2, expected, rtol=1e-12)
    np.testing.assert_allclose(result.gravity_base_mps2, LEVEL)      # the command used the old value


@pytest.mark.parametrize("name", ["grv_frc_PD_adap", "W-B_noCC_adap", "S-L_FULL_adap", "grv_frc_slid_adap"])
def test_no_adaptation_in_a_saturated_cycle(model, name):
    traj = pc.make_trajectory("hold", q0_rad=Q0)
    law = pc.make_controller(name, model, traj)
    result = law.compute(0.0, Q0 + 0.5, np.zeros(6))                 # far away: torques saturate
    assert result.saturated.any() and not result.adaptation_updated
    np.testing.assert_array_equal(law.gravity_estimate_mps2, LEVEL)
    # the thesis' skip can be switched off: then the estimate moves
    law = pc.make_controller(name, model, traj, skip_adaptation_when_saturated=False)
    assert law.compute(0.0, Q0 + 0.5, np.zeros(6)).adaptation_updated
    assert not np.allclose(law.gravity_estimate_mps2, LEVEL)


def test_no_adaptation_while_the_sliding_term_saturates(model):
    traj = pc.make_trajectory("hold", q0_rad=Q0)
    law = pc.make_controller("grv_frc_sat_sl_adap", model, traj)
    qd = np.zeros(6)
    qd[5] = 2.0 * PHI[5]                      # |s / phi| = 2 on W2 only; no torque saturation
    result = law.compute(0.0, Q0, qd)
    assert not result.saturated.any() and not result.adaptation_updated
    qd[5] = 0.5 * PHI[5]
    assert law.compute(0.002, Q0, qd).adaptation_updated


# -- saturation, anti-windup, push-back, filter, velocity mode -----------------------------------
@pytest.mark.parametrize("name", ["PD", "grv_frc_PD", "lin_FULL", "W-B_FULL"])
def test_commands_saturate_at_the_rated_torques(model, name):
    law = pc.make_controller(name, model, pc.make_trajectory("hold", q0_rad=Q0))
    result = law.compute(0.0, Q0 - np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0]), np.zeros(6))
    np.testing.assert_allclose(np.abs(result.torque_nm), model.params.rated_torque)
    assert result.saturated.all()
    limit = np.array([50.0, 60.0, 20.0, 5.0, 5.0, 5.0])
    law = pc.make_controller(name, model, pc.make_trajectory("hold", q0_rad=Q0), torque_limit_nm=limit)
    np.testing.assert_allclose(np.abs(law.compute(0.0, Q0 + 1.0, np.zeros(6)).torque_nm), limit)


def test_pid_integrates_the_error_with_anti_windup(model):
    traj = pc.make_trajectory("hold", q0_rad=Q0)
    law = pc.make_controller("PID", model, traj)
    e = np.array([0.001, -0.002, 0.001, 0.5, 0.0, 0.0])     # E2 far off: saturated
    law.compute(0.0, Q0 + e, np.zeros(6))
    law.compute(0.002, Q0 + e, np.zeros(6))
    integral = law.state().integral_error_rad_s
    np.testing.assert_allclose(integral[:3], 2 * 0.002 * e[:3])                      # eq. 5.5
    assert integral[3] == 0.0                                                         # eq. 5.6
    u = law.compute(0.004, Q0 + e, np.zeros(6)).torque_nm
    np.testing.assert_allclose(u[:3], (-KP * e - KI * 2 * 0.002 * e)[:3], rtol=1e-12)
    # above the rated velocity the integration stops as well (eq. 5.6)
    fast = np.zeros(6)
    fast[0] = 1.5 * model.params.rated_velocity[0]
    before = law.state().integral_error_rad_s
    law.compute(0.006, Q0 + e, fast)
    after = law.state().integral_error_rad_s
    assert after[0] == before[0] and after[1] != before[1]
    # without anti-windup the saturated joint integrates too
    free = pc.make_controller("PID", model, traj, anti_windup=False)
    free.compute(0.0, Q0 + e, np.zeros(6))
    assert free.state().integral_error_rad_s[3] == pytest.approx(0.002 * 0.5)


def test_joint_limit_push_back(model):
    law = pc.make_controller("PD", model, pc.make_trajectory("hold", q0_rad=np.zeros(6)),
                             pushback_upper_rad=[0.5] * 6, pushback_lower_rad=[-0.5] * 6)
    q = np.array([0.6, -0.6, 0.0, 0.0, 0.0, 0.0])
    u = law.compute(0.0, q, np.array([-5.0, 5.0, 0, 0, 0, 0])).torque_nm
    rated = model.params.rated_torque
    assert u[0] == -rated[0] and u[1] == rated[1]          # full torque back into the range
    off = pc.make_controller("PD", model, pc.make_trajectory("hold"), pushback=False,
                             pushback_upper_rad=[0.5] * 6, pushback_lower_rad=[-0.5] * 6)
    assert off.compute(0.0, q, np.array([-5.0, 5.0, 0, 0, 0, 0])).torque_nm[0] > 0.0


def test_velocity_filter_feeds_the_model_terms_only(model):
    samples = [np.full(6, v) for v in (0.1, 0.5, 0.2)]
    traj = pc.make_trajectory("hold", q0_rad=Q0)
    for kind, filtered in (("mean", 0.8 / 3), ("median", 0.2), ("mean_median", (0.8 / 3 + 0.2) / 2),
                           ("none", 0.2)):
        law = pc.make_controller("grv_frc_PD", model, traj, velocity_filter=kind, velocity_filter_length=3)
        for k, s in enumerate(samples):
            u = law.compute(0.002 * k, Q0, s).torque_nm
        # friction sees the filtered velocity, the D term the raw 0.2 rad/s of the last sample
        np.testing.assert_allclose(u, model.gravity(Q0) + model.friction(np.full(6, filtered)) - KD * 0.2,
                                   atol=1e-9, err_msg=kind)
    # the ring buffer starts full of the first sample: a second cycle's mean of 3 is (2 x 0.1 + 0.2) / 3
    law = pc.make_controller("grv_frc_PD", model, traj, velocity_filter="mean", velocity_filter_length=3)
    for k, s in enumerate((samples[0], samples[2])):
        u = law.compute(0.002 * k, Q0, s).torque_nm
    np.testing.assert_allclose(u, model.gravity(Q0) + model.friction(np.full(6, 0.4 / 3)) - KD * 0.2, atol=1e-9)


def test_pa10_velocity_mode_sends_the_clipped_desired_velocity(model):
    traj = pc.make_trajectory("sine")
    law = pc.make_controller("PA10_vel", model, traj)
    t = 1.25                                         # S1 peaks at 1.257 rad/s > rated 1.0 (Table 8.2)
    result = law.compute(t, np.zeros(6), np.zeros(6))
    _, qd_d, _ = traj.sample(t)
    rated = model.params.rated_velocity
    np.testing.assert_allclose(result.velocity_command_radps, np.clip(qd_d, -rated, rated))
    assert result.saturated[0] and abs(result.velocity_command_radps[0]) == rated[0]
    np.testing.assert_array_equal(result.torque_nm, np.zeros(6))


def test_a_diverging_adaptation_is_refused_and_the_estimate_kept(model):
    law = pc.make_controller("grv_frc_PD_adap", model, pc.make_trajectory("hold", q0_rad=Q0),
                             adaptation_gain_motor=[1e308] * 3, skip_adaptation_when_saturated=False)
    with pytest.raises(pc.ControllerError, match="diverged"), np.errstate(over="ignore"):
        law.compute(0.0, Q0 + 0.001, np.full(6, 1e6))
    np.testing.assert_array_equal(law.gravity_estimate_mps2, LEVEL)
