"""The contract every registered law keeps: shapes, finite and saturated output, reset,
state transfer on a switch, loud refusal of bad input (parametrized over EVERY name)."""
import numpy as np
import pytest

import pa10_controllers as pc

pytestmark = pytest.mark.parallel

NAMES = pc.controller_names()
SENSORS = {"specific_force": np.array([0.4, -0.3, 9.7]), "roll_pitch": np.array([0.1, -0.05])}


def inputs(rng, scale=1.0):
    return scale * rng.uniform(-2.0, 2.0, 6), scale * rng.uniform(-3.0, 3.0, 6)


@pytest.fixture(scope="module")
def trajectory():
    return pc.make_trajectory("sine")


@pytest.mark.parametrize("name", NAMES)
def test_output_is_finite_typed_and_within_the_limits(model, trajectory, name):
    law = pc.make_controller(name, model, trajectory)
    rng = np.random.default_rng(11)
    rated = model.params.rated_torque
    for k in range(25):
        q, qd = inputs(rng, scale=3.0 if k % 5 == 0 else 1.0)
        r = law.compute(0.3 * k, q, qd, **SENSORS)
        assert isinstance(r, pc.ControlResult) and r.name == name
        for array, shape in ((r.torque_nm, (6,)), (r.q_desired_rad, (6,)), (r.qd_desired_radps, (6,)),
                             (r.qdd_desired_radps2, (6,)), (r.gravity_base_mps2, (3,)), (r.saturated, (6,))):
            assert array.shape == shape and np.isfinite(array).all()
        assert r.saturated.dtype == bool
        assert np.all(np.abs(r.torque_nm) <= rated + 1e-12)
        if pc.spec(name).command == "velocity":
            assert np.all(np.abs(r.velocity_command_radps) <= model.params.rated_velocity + 1e-12)
        else:
            assert r.velocity_command_radps is None


@pytest.mark.parametrize("name", NAMES)
def test_same_inputs_give_the_same_outputs_after_reset(model, trajectory, name):
    law = pc.make_controller(name, model, trajectory)
    rng = np.random.default_rng(5)
    sequence = [inputs(rng, 0.2) for _ in range(6)]
    first = [law.compute(0.002 * k + 0.5, q, qd, **SENSORS).torque_nm for k, (q, qd) in enumerate(sequence)]
    law.reset()
    again = [law.compute(0.002 * k + 0.5, q, qd, **SENSORS).torque_nm for k, (q, qd) in enumerate(sequence)]
    np.testing.assert_array_equal(np.array(first), np.array(again))


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("bad", ["q", "qd", "t", "shape"])
def test_non_finite_input_raises_and_leaves_the_state(model, trajectory, name, bad):
    law = pc.make_controller(name, model, trajectory)
    q, qd = np.full(6, 0.01), np.zeros(6)
    law.compute(0.5, q, qd, **SENSORS)
    before = law.state()
    args = {"q": q.copy(), "qd": qd.copy(), "t": 0.502}
    if bad == "shape":
        args["q"] = np.zeros(5)
    elif bad == "t":
        args["t"] = float("nan")
    else:
        args[bad][2] = np.nan
    with pytest.raises(pc.ControllerError, match="q|t"):
        law.compute(args["t"], args["q"], args["qd"], **SENSORS)
    after = law.state()
    assert after.t_prev_s == before.t_prev_s
    np.testing.assert_array_equal(after.integral_error_rad_s, before.integral_error_rad_s)
    np.testing.assert_array_equal(after.gravity_base_mps2, before.gravity_base_mps2)
    law.compute(0.502, q, qd, **SENSORS)     # and it goes on


@pytest.mark.parametrize("name", [n for n in NAMES if pc.spec(n).needs])
def test_laws_with_base_sensors_require_them(model, trajectory, name):
    law = pc.make_controller(name, model, trajectory)
    need = pc.spec(name).needs
    with pytest.raises(pc.ControllerError, match=need):
        law.compute(0.1, np.zeros(6), np.zeros(6))
    bad = dict(SENSORS)
    bad[need] = np.array([np.inf] * len(SENSORS[need]))
    with pytest.raises(pc.ControllerError, match=need):
        law.compute(0.1, np.zeros(6), np.zeros(6), **bad)


def test_time_must_increase(model, trajectory):
    law = pc.make_controller("PD", model, trajectory)
    law.compute(1.0, np.zeros(6), np.zeros(6))
    with pytest.raises(pc.ControllerError, match="increase"):
        law.compute(1.0, np.zeros(6), np.zeros(6))


@pytest.mark.parametrize("name", NAMES)
def test_switch_from_a_running_adaptive_pid_state_carries_what_the_laws_share(model, trajectory, name):
    rng = np.random.default_rng(2)
    source = pc.make_controller("grv_frc_PD_adap", model, trajectory, velocity_filter="mean",
                                velocity_filter_length=4)
    for k in range(10):
        q, qd = inputs(rng, 0.05)
        source.compute(0.5 + 0.002 * k, q, qd)
    new = pc.make_controller(name, model, trajectory, velocity_filter="mean", velocity_filter_length=4)
    new.reset_from(source)
    state, old = new.state(), source.state()
    assert state.t_prev_s == old.t_prev_s                             # the clock goes on
    np.testing.assert_array_equal(state.filter_samples, old.filter_samples)
    if pc.spec(name).gravity == "adaptive":                          # the estimate carries over
        np.testing.assert_array_equal(state.gravity_base_mps2, old.gravity_base_mps2)
    np.testing.assert_array_equal(state.integral_error_rad_s, np.zeros(6))   # source has none
    r = new.compute(0.5 + 0.002 * 10, *inputs(rng, 0.05), **SENSORS)
    assert np.isfinite(r.torque_nm).all()


def test_pid_integrator_carries_over_between_pid_laws(model):
    trajectory = pc.make_trajectory("hold")
    a = pc.make_controller("PID", model, trajectory)
    for k in range(5):
        a.compute(0.5 + 0.002 * k, np.full(6, 0.001), np.zeros(6))
    b = pc.make_controller("PID", model, trajectory, ki_motor=[1.0] * 6).reset_from(a)
    np.testing.assert_array_equal(b.state().integral_error_rad_s, a.state().integral_error_rad_s)
    assert np.any(a.state().integral_error_rad_s != 0.0)


@pytest.mark.parametrize("target", ["W-B_FULL_adap", "PD", "S-L_noCC_s_acc", "PA10_vel", "lin_FULL"])
def test_blended_switch_has_no_torque_step(model, target):
    traj = pc.make_trajectory("sine")
    switch = pc.LawSwitch(pc.make_controller("grv_frc_PD", model, traj), blend_time_s=0.05)
    q, qd = np.zeros(6), np.zeros(6)
    torques = []
    for k in range(60):
        # eq. 5.25 at phase 1.0 s (t - lag: the reference's gentle start delays it by lag_s)
        t = 1.0 + traj.lag_s + 0.002 * k
        q_d, qd_d, _ = traj.sample(t)
        q, qd = q_d + 0.001, qd_d                 # a state close to the reference
        if k == 20:
            switch.switch(pc.make_controller(target, model, traj))
        torques.append(switch.compute(t, q, qd, **SENSORS).torque_nm)
    torques = np.array(torques)
    steps = np.abs(np.diff(torques, axis=0))
    # the largest cycle-to-cycle change around the switch stays within the blend's share of the
    # difference between the two laws (1/25 per cycle) plus the trajectory's own motion
    assert steps[18:22].max() <= steps[:18].max() + np.abs(torques[45] - torques[19]).max() / 25 + 1e-6
    assert switch.active.name == target and not switch.blending
    instant = pc.LawSwitch(pc.make_controller("grv_frc_PD", model, traj), blend_time_s=0.0)
    instant.compute(1.0, np.zeros(6), np.zeros(6))
    instant.switch(pc.make_controller(target, model, traj))
    assert not instant.blending


def test_a_switch_during_a_blend_blends_from_the_running_blend(model):
    traj = pc.make_trajectory("hold", q0_rad=np.array([0.0, 0.5, 0.6, 0.0, 0.3, 0.0]))
    q = traj.sample(0.0)[0] + 0.01

    def blending_pd_to_grv_pd():
        switch = pc.LawSwitch(pc.make_controller("PD", model, traj), blend_time_s=0.05)
        switch.compute(0.0, q, np.zeros(6))
        switch.switch(pc.make_controller("grv_PD", model, traj))   # adds about 80 N m of gravity
        return switch

    running, switched = blending_pd_to_grv_pd(), blending_pd_to_grv_pd()
    torques = []
    for i in range(1, 60):
        if i == 8:                                   # mid-blend: PD -> grv_PD is at 14 %
            switched.switch(pc.make_controller("lin_FULL", model, traj))
        reference = running.compute(0.002 * i, q, np.zeros(6)).torque_nm
        torque = switched.compute(0.002 * i, q, np.zeros(6)).torque_nm
        if i <= 8:   # up to the switch instant both give the running blend's torque exactly
            np.testing.assert_allclose(torque, reference, atol=1e-9)
        torques.append(torque)
    lin = pc.make_controller("lin_FULL", model, traj).compute(0.0, q, np.zeros(6)).torque_nm
    np.testing.assert_allclose(torques[-1], lin, atol=1e-6)    # ends on the new law alone
    steps = np.abs(np.diff(np.array(torques), axis=0)).max(axis=0)
    # never more than one 25th (2 ms / 50 ms) of the largest gap between the laws per cycle
    assert np.all(steps <= np.abs(lin - pc.make_controller("PD", model, traj).compute(
        0.0, q, np.zeros(6)).torque_nm) / 25.0 + np.abs(model.gravity(q)) / 25.0 + 1e-6)
    assert switched.active.name == "lin_FULL" and not switched.blending


def test_safe_torque(model):
    q = np.array([0.0, 0.5, 0.6, 0.0, 0.3, 0.0])
    np.testing.assert_array_equal(pc.safe_torque("zero", model, q), np.zeros(6))
    np.testing.assert_allclose(pc.safe_torque("gravity_hold", model, q), model.gravity(q))
    np.testing.assert_array_equal(pc.safe_torque("gravity_hold", model, np.full(6, np.nan)), np.zeros(6))
    np.testing.assert_array_equal(pc.safe_torque("gravity_hold", model, None), np.zeros(6))
    with pytest.raises(pc.ControllerError, match="gravity_hold"):
        pc.safe_torque("brake", model, q)


def test_pd_command_is_the_clipped_feedback_with_exact_saturation_flags(model, trajectory):
    """The saturation decided on floats: inside the limits the command is the raw feedback itself,
    outside it is np.clip's value, and the flags name exactly the clipped joints."""
    law = pc.make_controller("PD", model, trajectory)
    k = float(model.params.gear_ratio)
    kp, kd = np.array(pc.load_data()["pid"]["kp_motor"]) * k, np.array(pc.load_data()["pid"]["kd_motor"]) * k
    limit = np.asarray(model.params.rated_torque, dtype=float)
    rng = np.random.default_rng(4)
    clipped_cycles = 0
    for step in range(60):
        t = 1.0 + 0.002 * step
        q_d, qd_d, _ = trajectory.sample(t)
        q = q_d + rng.normal(0.0, 0.5 if step % 3 == 0 else 0.002, 6)     # every third cycle saturates
        qd = qd_d + rng.normal(0.0, 0.01, 6)
        raw = -kp * (q - q_d) + -kd * (qd - qd_d)
        expected = np.minimum(np.maximum(raw, -limit), limit)
        r = law.compute(t, q, qd)
        assert r.torque_nm.tolist() == expected.tolist()
        assert r.saturated.tolist() == (expected != raw).tolist()
        clipped_cycles += bool(r.saturated.any())
    assert 10 <= clipped_cycles <= 30


def test_roll_pitch_gravity_is_eq_8_2():
    law = pc.make_controller("grv_frc_PD_s_rp", trajectory=pc.make_trajectory("hold"))
    g0 = float(law.model.params.gravity)
    for k, (roll, pitch) in enumerate(((0.1, -0.05), (-0.4, 0.3), (0.0, 0.0))):
        g = law.compute(0.002 * k, np.zeros(6), np.zeros(6), roll_pitch=[roll, pitch]).gravity_base_mps2
        expected = g0 * np.array([np.sin(pitch), -np.sin(roll) * np.cos(pitch), -np.cos(roll) * np.cos(pitch)])
        np.testing.assert_allclose(g, expected, rtol=1e-15, atol=1e-15)
