"""The plant's integration against an independent fine reference, and clean == the model."""
import numpy as np
from dataclasses import replace
from pa10_dynamics import BaseMotion, PA10Model
from pa10_sim import ArmPlant, PlantConfig
from scipy.integrate import solve_ivp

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


def plant_positions(substeps):
    config = replace(PlantConfig.clean(), substeps_min=substeps)
    plant = ArmPlant(MODEL, config, np.random.default_rng(0))
    plant.reset(Q0)
    out = []
    for k in range(STEPS):
        plant.step(torque(k), BASE0.extrapolate(k * DT), DT)
        out.append(plant.position)
    return np.array(out)


def test_default_substeps_track_the_fine_reference_and_converge_at_first_order():
    reference = reference_positions()
    assert np.abs(reference[-1] - Q0).max() > 0.5  # a real motion, not a still arm
    errors = [np.abs(plant_positions(n) - reference).max() for n in (4, 8, 16)]
    assert errors[0] < 1.2e-3  # measured 1.0e-3 rad
    # first order: every doubling of the sub-steps halves the error
    assert 1.8 < errors[0] / errors[1] < 2.2 and 1.8 < errors[1] / errors[2] < 2.2


def test_clean_plant_step_is_the_models_forward_dynamics():
    # One sub-step, a fast arm (no joint near rest: stiction cannot act), friction on.
    model = PA10Model()
    plant = ArmPlant(model, replace(PlantConfig.clean(), substeps_min=1, substeps_max=1),
                     np.random.default_rng(0))
    qd0 = np.array([0.3, -0.2, 0.25, 0.5, -0.4, 0.6])
    plant.reset(Q0, qd0)
    u = np.array([10.0, -40.0, -20.0, 1.0, 0.5, -0.5])
    plant.step(u, BASE0, DT)
    qdd = model.forward_dynamics(Q0, qd0, u, BASE0.extrapolate(DT / 2))
    np.testing.assert_allclose(plant.velocity, qd0 + DT * qdd, rtol=0, atol=1e-12)
    np.testing.assert_allclose(plant.position, Q0 + DT * (qd0 + DT * qdd), rtol=0, atol=1e-12)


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


def closed_loop_errors(config, seconds=1.0):
    """PD + model gravity (Table 5.1 gains x 50) on the sine trajectory (eq. 5.25), pitching
    platform (sin_r0p2 amplitude and period): the joint tracking errors, rad, per cycle."""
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
        u = -kp * (m.position - q_d) - kd * (m.velocity - v_d) + model.gravity(
            m.position, base.gravity_in_base())
        plant.step(u, base)
        errors.append(m.position - q_d)
    return np.array(errors)


def test_closed_loop_integration_error_is_small_against_the_tracking_error():
    config = PlantConfig.default().without("torque_noise", "velocity_noise", "encoder_quantisation")
    fine = closed_loop_errors(replace(config, substeps_min=32))
    default = closed_loop_errors(config)
    rms = np.sqrt((fine ** 2).mean(axis=0))
    assert np.all(rms > 1e-3)  # a real tracking error to compare with
    # measured: at most 1.5 % of the rms tracking error on any joint
    assert np.all(np.abs(default - fine).max(axis=0) < 0.05 * rms)
