"""The plant's integration against an independent fine reference, and clean == the model."""
from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from pa10_dynamics import BaseMotion, PA10Model
from pa10_sim import ArmCommand, ArmPlant, PlantConfig

pytestmark = pytest.mark.parallel

DT = 0.002
STEPS = 150  # 0.3 s
Q0 = np.array([0.2, 0.5, 0.8, 0.1, 0.6, 0.1])
# Moving base at constant angular acceleration: extrapolate() is then exact at every time.
BASE0 = BaseMotion.from_roll_pitch(0.05, -0.03, 0.3, -0.2, 0.5, 0.4)
MODEL = PA10Model().with_terms(friction=False)  # smooth: no stiction, the reference is exact


def torque(k):
    t = k * DT
    return (0.9 * MODEL.gravity(Q0)
            + np.sin(2 * np.pi * t * np.array([1.0, 1.5, 2, 3, 2.5, 4])) * [30, 30, 15, 3, 3, 3])


def reference_positions():
    q, v, out = Q0.copy(), np.zeros(6), []
    for k in range(STEPS):
        u, base = torque(k), BASE0.extrapolate(k * DT)

        def rhs(t, x):
            return np.concatenate([x[6:], MODEL.forward_dynamics(x[:6], x[6:], u,
                                                                 base.extrapolate(t))])
        solution = solve_ivp(rhs, (0.0, DT), np.concatenate([q, v]), method="DOP853",
                             rtol=1e-10, atol=1e-12)
        q, v = solution.y[:6, -1], solution.y[6:, -1]
        out.append(q)
    return np.array(out)


def plant_positions(substeps, split=1):
    """The clean plant on the test's motion; ``split`` plant steps of DT / split per DT (a finer
    step for every part of the scheme: the rigid-body terms too)."""
    config = replace(PlantConfig.clean(), substeps_min=substeps)
    plant = ArmPlant(MODEL, config, np.random.default_rng(0))
    plant.reset(Q0)
    out = []
    for k in range(STEPS):
        base = BASE0.extrapolate(k * DT)
        for j in range(split):
            plant.step(torque(k), base.extrapolate(j * DT / split), DT / split)
        out.append(plant.position)
    return np.array(out)


def test_default_scheme_tracks_the_fine_reference_and_converges_in_the_step():
    reference = reference_positions()
    assert np.abs(reference[-1] - Q0).max() > 0.5  # a real motion, not a still arm
    errors = {n: np.abs(plant_positions(n) - reference).max() for n in (2, 8)}
    # measured 8.4e-5 rad (the previous semi-implicit scheme: 2.0e-3 at 2 sub-steps, 1.0e-3 at 4)
    assert errors[2] < 1.0e-4
    # without friction the sub-steps see the same step terms and the trapezoid positions are exact
    # for their velocity ramps: the error is the once-per-step rigid-body terms' (taken at the
    # step-start velocity, first order), and halving the step halves it (measured: 0.50)
    assert abs(errors[8] - errors[2]) < 0.05 * errors[2]
    assert np.abs(plant_positions(2, split=2) - reference).max() < 0.55 * errors[2]


def test_clean_plant_step_is_the_models_terms():
    # One sub-step, a fast arm (no joint near rest: stiction cannot act), friction on:
    # v' = v + dt (Q + Q_M + dt F'(v))^-1 (u - bias - F(v)) with the model's own bias, inertia and
    # friction at the step-midpoint configuration, and q' by the trapezoid rule.
    model = PA10Model()
    plant = ArmPlant(model, replace(PlantConfig.clean(), substeps_min=1, substeps_max=1),
                     np.random.default_rng(0))
    qd0 = np.array([0.3, -0.2, 0.25, 0.5, -0.4, 0.6])
    plant.reset(Q0, qd0)
    u = np.array([10.0, -40.0, -20.0, 1.0, 0.5, -0.5])
    plant.step(u, BASE0, DT)
    midpoint, base = Q0 + DT / 2 * qd0, BASE0.extrapolate(DT / 2)
    eps = 1e-5
    slope = (model.friction(qd0 + eps) - model.friction(qd0)) / eps
    assert slope.min() > 0.0  # the implicit friction is really there
    lhs = model.mass_matrix(midpoint) + DT * np.diag(slope)
    qdd = np.linalg.solve(lhs, u - model.inverse_dynamics(midpoint, qd0, np.zeros(6), base) - model.friction(qd0))
    np.testing.assert_allclose(plant.velocity, qd0 + DT * qdd, rtol=0, atol=1e-7)
    np.testing.assert_allclose(plant.position, Q0 + DT * (qd0 + DT * qdd / 2), rtol=0, atol=1e-9)
    # the once-per-step terms are the forward dynamics at the midpoint, to the implicit friction
    np.testing.assert_allclose(model.forward_dynamics(midpoint, qd0, u, base), qdd, rtol=0.05)


def compliant_reference_and_plant(substeps):
    """The compliant plant (friction off, every non-noise effect on) against DOP853 (rtol 1e-10) on
    the two-mass equations B th'' = u - tau_s, Q(q) q'' + bias(q, q') = tau_s: the motor and link
    positions (STEPS, 12) of both."""
    config = replace(PlantConfig.default().without("torque_noise", "velocity_noise", "encoder_quantisation"),
                     substeps_min=substeps)
    plant = ArmPlant(MODEL, config, np.random.default_rng(0))
    plant.reset(Q0)
    true = plant.true_model
    link = true.with_terms(motor_inertia=False)
    k, b = np.array(config.stiffness), true.params.motor_inertia
    d = plant._damping  # (derived from the data file's damping ratio)
    hold = true.gravity(Q0)
    state = np.concatenate([Q0, np.zeros(6), plant.link_position, np.zeros(6)])
    want, got = [], []
    for step in range(STEPS):
        u, base = torque(step) - MODEL.gravity(Q0) * 0.9 + 0.9 * hold, BASE0.extrapolate(step * DT)

        def rhs(t, x):
            th, w, q, v = x[:6], x[6:12], x[12:18], x[18:]
            spring = k * (th - q) + d * (w - v)
            bias = true.inverse_dynamics(q, v, np.zeros(6), base.extrapolate(t))
            return np.concatenate([w, (u - spring) / b, v, np.linalg.solve(link.mass_matrix(q), spring - bias)])
        state = solve_ivp(rhs, (0.0, DT), state, method="DOP853", rtol=1e-10, atol=1e-12).y[:, -1]
        plant.step(u, base, DT)
        want.append(np.concatenate([state[:6], state[12:18]]))
        got.append(np.concatenate([plant.position, plant.link_position]))
    return np.array(want), np.array(got)


def test_compliant_plant_tracks_the_two_mass_reference():
    want, got = compliant_reference_and_plant(2)
    assert np.abs(want[-1, :6] - Q0).max() > 0.5
    # measured 1.7e-4 rad on motor and link (the previous scheme: 9.3e-4 at its default 4 sub-steps)
    assert np.abs(got - want).max() < 2.5e-4


def test_substeps_double_when_a_state_jumps_past_the_tolerance_and_halve_after():
    # E2 from 5 rad/s under 14 N m: ~160 rad/s^2 on its ~0.08 kg m^2.
    plant = ArmPlant(PA10Model(), replace(PlantConfig.clean(), substep_tolerance=0.03),
                     np.random.default_rng(0))
    plant.reset(np.zeros(6), np.array([0.0, 0.0, 0.0, 5.0, 0.0, 0.0]))
    plant.step(np.array([0.0, 0.0, 0.0, 14.0, 0.0, 0.0]))
    assert plant.stats.last_substeps == 16  # 0.04 rad/s per sub-step at 8, 0.02 at 16
    plant.step(np.zeros(6))  # C.1: the next step starts from half the count that worked
    assert plant.stats.last_substeps == 8
    assert plant.stats.substep_limit_hits == 0


def test_substep_limit_is_counted_when_even_128_is_not_enough():
    plant = ArmPlant(PA10Model(), replace(PlantConfig.clean(), substep_tolerance=1e-4),
                     np.random.default_rng(0))
    plant.reset(np.zeros(6), np.array([0.0, 0.0, 0.0, 5.0, 0.0, 0.0]))
    plant.step(np.array([0.0, 0.0, 0.0, 14.0, 0.0, 0.0]))
    assert plant.stats.last_substeps == 128 and plant.stats.substep_limit_hits == 1


def closed_loop_errors(config, seconds=1.0, split=1, velocity_mode=False):
    """PD + model gravity (Table 5.1 gains x 50) on the sine trajectory (eq. 5.25), pitching
    platform (sin_r0p2 amplitude and period): the joint tracking errors, rad, per cycle. With
    ``velocity_mode`` the command is PA10_vel's (v_d - 20 (q - q_d), the servo's PI loop); with
    ``split`` the plant makes that many steps of DT / split per control period (command held)."""
    model = PA10Model()
    r = np.array([-1.0, -0.7, 0.7, -1.2, -1.0, 1.2])
    w = 2 * np.pi / np.array([5, 4.5, 4, 4.2, 3, 4.1])
    kp = 50 * np.array([61.3, 92, 33, 7.78, 17.5, 7.875])
    kd = 50 * np.array([7.67, 9.2, 2.0, 0.36, 0.35, 0.35])
    plant = ArmPlant(model, config, np.random.default_rng(1))
    plant.reset(np.zeros(6))
    a, wp = 0.274, 2 * np.pi / 2.25
    errors = []
    for k in range(round(seconds / DT)):
        t = k * DT
        q_d, v_d = r * (np.cos(w * t) - 1), -r * w * np.sin(w * t)
        base = BaseMotion.from_roll_pitch(0.0, a * np.sin(wp * t), 0.0, a * wp * np.cos(wp * t),
                                          0.0, -a * wp * wp * np.sin(wp * t))
        m = plant.measure()
        if velocity_mode:
            u = ArmCommand.velocity(v_d - 20.0 * (m.position - q_d))
        else:
            u = -kp * (m.position - q_d) - kd * (m.velocity - v_d) + model.gravity(
                m.position, base.gravity_in_base())
        for j in range(split):
            plant.step(u, base.extrapolate(j * DT / split), DT / split)
        errors.append(m.position - q_d)
    return np.array(errors)


NO_NOISE = PlantConfig.default().without("torque_noise", "velocity_noise", "encoder_quantisation")


@pytest.mark.parametrize("config", [NO_NOISE, PlantConfig.clean()], ids=["default", "clean"])
def test_closed_loop_tracking_error_and_ise_match_a_fine_step_run(config):
    # fine: 16 plant steps per control period, 4 sub-steps each (h = 31 us)
    fine = closed_loop_errors(replace(config, substeps_min=4), split=16)
    default = closed_loop_errors(config)
    rms, fine_rms = np.sqrt((default ** 2).mean(axis=0)), np.sqrt((fine ** 2).mean(axis=0))
    assert np.all(fine_rms > 1e-3)  # a real tracking error to compare with
    # measured: rms within 0.1 %, ISE (the integral of e^2 the WMISE weights) within 0.2 % on
    # every joint, the error trajectories within 2 % of the rms (the previous scheme at 4
    # sub-steps: 0.75 %, 1.5 %, 1.6 %)
    assert np.all(np.abs(rms / fine_rms - 1.0) < 0.003)
    assert np.all(np.abs((rms / fine_rms) ** 2 - 1.0) < 0.006)
    assert np.all(np.abs(default - fine).max(axis=0) < 0.03 * fine_rms)


def test_closed_loop_velocity_mode_matches_a_fine_step_run_within_its_servo_discretisation():
    # The servo's PI loop is explicit in each sub-step: first order in h, so PA10_vel runs stay
    # further from the fine run (measured: rms within 4.8 %, as the previous scheme at 4 sub-steps)
    fine = closed_loop_errors(replace(NO_NOISE, substeps_min=4), split=16, velocity_mode=True)
    default = closed_loop_errors(NO_NOISE, velocity_mode=True)
    rms, fine_rms = np.sqrt((default ** 2).mean(axis=0)), np.sqrt((fine ** 2).mean(axis=0))
    assert np.all(fine_rms > 1e-4)
    assert np.all(np.abs(rms / fine_rms - 1.0) < 0.06)
