"""ControlLoop, the controller node's policy, without DDS: IMU pairing, switching (through
PA10_vel too), stamps, the safe command for bad or absurd input, the watchdog."""
from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

import pa10_controllers as pc
from pa10_controllers.loop import MAX_VELOCITY_RADPS, Command, ControlLoop, LoopSettings

pytestmark = pytest.mark.parallel

Q0 = np.array([0.0, 0.5, 0.6, 0.0, 0.3, 0.0])
MS = 1_000_000
FORCE = np.array([0.5, -0.4, 9.7])
LEVEL_FORCE = np.array([0.0, 0.0, 9.81])


def make(model: Any, log: list[tuple[str, str]] | None = None, **settings: Any) -> ControlLoop:
    sink = (lambda level, text: log.append((level, text))) if log is not None else None
    return ControlLoop(LoopSettings.defaults(**settings), model, sink)


def only(commands: list[Command]) -> Command:
    assert len(commands) == 1, commands
    return commands[0]


def test_each_state_is_answered_with_its_stamp(model: Any) -> None:
    loop = make(model)
    command = only(loop.on_state(0.0, 3000 * MS, Q0, np.zeros(6)))
    assert command.stamp_ns == 3000 * MS and command.safe_reason is None and command.velocity_radps is None
    np.testing.assert_allclose(command.torque_nm, model.gravity(Q0), atol=1e-9)      # grv_PD holding
    assert command.result is not None and command.result.gravity_base_mps2.tolist() == [0.0, 0.0, -9.81]
    assert loop.controller is not None and loop.controller.name == "grv_PD"


def test_the_loop_gives_the_numbers_of_the_law_itself(model: Any) -> None:
    """What the in-process lab computes with LawSwitch: the same torques through the loop."""
    loop = make(model, controller="W-B_FULL_s_acc", trajectory="sine", sim_time=True)
    rng = np.random.default_rng(1)
    law = None
    for k in range(40):
        stamp = k * 2 * MS
        q, qd = Q0 + 0.01 * rng.standard_normal(6), 0.01 * rng.standard_normal(6)
        force = LEVEL_FORCE + 0.1 * rng.standard_normal(3)
        command = loop.step(stamp, q, qd, None, force, np.zeros(2))
        if law is None:
            law = pc.LawSwitch(pc.make_controller("W-B_FULL_s_acc", model, pc.make_trajectory("sine", q0_rad=q)))
        expected = law.compute(stamp * 1e-9, q, qd, force, np.zeros(2)).torque_nm
        assert command is not None and command.torque_nm is not None
        assert command.torque_nm.tolist() == expected.tolist()


def test_stamp_pairing_waits_for_the_imu_sample_of_the_state(model: Any) -> None:
    loop = make(model, controller="grv_frc_PD_s_acc", sim_time=True)
    assert loop.on_imu(0.0, 998 * MS, LEVEL_FORCE, np.zeros(2)) == []   # an older sample: not the state's
    assert loop.on_state(0.0, 1000 * MS, Q0, np.zeros(6)) == []         # waiting
    command = only(loop.on_imu(0.01, 1000 * MS, FORCE, np.zeros(2)))
    assert command.stamp_ns == 1000 * MS
    np.testing.assert_allclose(command.torque_nm, model.gravity(Q0, -FORCE), atol=1e-9)


def test_a_state_that_waits_too_long_gets_the_safe_command(model: Any) -> None:
    loop = make(model, controller="W-B_FULL_s_rp", sim_time=True, sensor_timeout_s=0.05)
    answered = loop.step(1998 * MS, Q0, np.zeros(6), None, LEVEL_FORCE, np.zeros(2))  # the run's first state
    assert answered is not None and answered.safe_reason is None
    assert loop.on_state(10.0, 2000 * MS, Q0, np.zeros(6)) == []
    assert loop.tick(10.04) == []
    command = only(loop.tick(10.06))
    assert command.stamp_ns == 2000 * MS and "IMU" in (command.safe_reason or "")
    np.testing.assert_allclose(command.torque_nm, model.gravity(Q0), atol=1e-9)     # gravity hold
    # the next state ends a wait of its predecessor with the safe command, then waits itself
    assert loop.on_state(10.1, 2002 * MS, Q0, np.zeros(6)) == []
    commands = loop.on_state(10.2, 2004 * MS, Q0, np.zeros(6))
    assert [c.stamp_ns for c in commands] == [2002 * MS] and commands[0].safe_reason


def test_the_first_state_waits_for_the_platform_sides_start_up_then_the_timeout_applies(model: Any) -> None:
    """A lockstep run's first state may come before the platform side's nodes have matched their
    readers (their start-up gates hold the IMU samples): it waits up to FIRST_SENSOR_TIMEOUT_S,
    so that the run's numbers do not depend on the start-up's wall time; later states wait
    sensor_timeout_s."""
    from pa10_controllers.loop import FIRST_SENSOR_TIMEOUT_S

    loop = make(model, controller="grv_frc_PD_s_acc", sim_time=True, sensor_timeout_s=0.05)
    assert loop.on_state(10.0, 0, Q0, np.zeros(6)) == []
    assert loop.tick(10.0 + FIRST_SENSOR_TIMEOUT_S - 0.1) == []          # still waiting, long past 0.05 s
    first = only(loop.on_imu(10.0 + FIRST_SENSOR_TIMEOUT_S - 0.05, 0, FORCE, np.zeros(2)))
    assert first.safe_reason is None and first.stamp_ns == 0              # the law's answer
    assert loop.on_state(30.0, 2 * MS, Q0, np.zeros(6)) == []
    assert only(loop.tick(30.06)).safe_reason                             # later states: sensor_timeout_s
    # a first state whose sample never comes still ends on the safe command
    never = make(model, controller="grv_frc_PD_s_acc", sim_time=True)
    assert never.on_state(0.0, 0, Q0, np.zeros(6)) == []
    assert only(never.tick(FIRST_SENSOR_TIMEOUT_S + 0.01)).safe_reason


def test_latest_pairing_takes_the_newest_sample_at_or_before_the_state(model: Any) -> None:
    loop = make(model, controller="grv_frc_PD_s_acc", imu_pairing="latest", sensor_timeout_s=0.1)
    loop.on_imu(0.0, 998 * MS, LEVEL_FORCE, np.zeros(2))
    loop.on_imu(0.0, 999 * MS, FORCE, np.zeros(2))
    loop.on_imu(0.0, 1004 * MS, LEVEL_FORCE, np.zeros(2))                # ahead of the state: not its
    command = only(loop.on_state(0.0, 1002 * MS, Q0, np.zeros(6)))
    np.testing.assert_allclose(command.torque_nm, model.gravity(Q0, -FORCE), atol=1e-9)
    stale = only(loop.on_state(0.0, 1200 * MS, Q0, np.zeros(6)))         # newest sample 0.196 s old
    assert stale.safe_reason == "no recent IMU sample"


def test_auto_pairing_is_stamp_under_sim_time_and_latest_in_wall_time(model: Any) -> None:
    assert make(model, controller="grv_frc_PD_s_acc", sim_time=True).on_state(0.0, MS, Q0, np.zeros(6)) == []
    wall = only(make(model, controller="grv_frc_PD_s_acc").on_state(0.0, MS, Q0, np.zeros(6)))
    assert wall.safe_reason == "no recent IMU sample"


def test_wall_time_watchdog_stamps_in_the_time_base_of_the_states(model: Any) -> None:
    log: list[tuple[str, str]] = []
    loop = make(model, log, state_timeout_s=0.05, safe_command="zero")
    assert loop.tick(0.0) == []                                          # nothing before the first state
    loop.on_state(100.0, 5000 * MS, Q0, np.zeros(6))
    assert loop.tick(100.04) == []
    command = only(loop.tick(100.08))
    assert command.stamp_ns == 5000 * MS + 80 * MS and command.torque_nm.tolist() == [0.0] * 6
    assert loop.stale and "no joint state" in (loop.fault or "")
    assert len(loop.tick(100.1)) == 1                                    # on every tick
    loop.on_state(100.12, 5120 * MS, Q0, np.zeros(6))
    assert not loop.stale and loop.fault is None
    assert ("info", "joint states are back") in log


def test_sim_time_watchdog_never_publishes(model: Any) -> None:
    loop = make(model, sim_time=True, state_timeout_s=0.05)
    loop.on_state(0.0, 5000 * MS, Q0, np.zeros(6))
    assert loop.tick(1000.0) == []


def test_a_re_sent_state_gets_the_same_answer_and_a_backwards_stamp_restarts(model: Any) -> None:
    log: list[tuple[str, str]] = []
    loop = make(model, log, controller="PD", trajectory="sine")
    first = only(loop.on_state(0.0, 1000 * MS, Q0, np.zeros(6)))
    loop.on_state(0.0, 1400 * MS, Q0, np.zeros(6))
    again = only(loop.on_state(0.0, 1400 * MS, Q0 + 0.1, np.zeros(6)))
    assert again.result is None and again.stamp_ns == 1400 * MS
    restarted = only(loop.on_state(0.0, 500 * MS, Q0, np.zeros(6)))     # answered once
    assert restarted.torque_nm.tolist() == first.torque_nm.tolist()      # the trajectory starts again
    assert any("backwards" in text for _, text in log)


def test_switching_is_blended_and_a_bad_request_changes_nothing(model: Any) -> None:
    log: list[tuple[str, str]] = []
    loop = make(model, log)
    loop.on_state(0.0, 1000 * MS, Q0 + 0.01, np.zeros(6))
    with pytest.raises(pc.ControllerError, match="valid: PD"):
        loop.request_switch("W-B_FULL_adapt")
    with pytest.raises(pc.ControllerError, match="kd_motor"):
        loop.request_switch("PD", {"kd_motor": [1.0] * 5 + [0.0]})
    assert loop.settings.controller == "grv_PD"
    before = only(loop.on_state(0.0, 1002 * MS, Q0 + 0.01, np.zeros(6)))
    loop.request_switch("Slotine-Li")
    after = only(loop.on_state(0.0, 1004 * MS, Q0 + 0.01, np.zeros(6)))
    assert loop.controller is not None and loop.controller.name == "S-L_FULL"
    np.testing.assert_allclose(after.torque_nm, before.torque_nm, atol=1e-6)   # the blend starts at the old law
    assert ("info", "controller grv_PD -> S-L_FULL at t = 1.004 s") in log  # the first cycle of the new law


def test_leaving_pa10_vel_blends_from_the_applied_torque(model: Any) -> None:
    """Issue 14: back to a torque law from PA10_vel the blend starts from the torque the servo
    applied, not from the velocity law's zero torque field (S2 stepped from -58.5 to -10 N m)."""
    def run(tau_given: bool) -> np.ndarray:
        loop = make(model, controller="grv_PD", trajectory="hold")
        torques = []
        applied = model.gravity(Q0)                 # what the servo applies holding the arm
        for k in range(60):
            if k == 10:
                loop.request_switch("PA10_vel")
            if k == 30:
                loop.request_switch("grv_PD")
            command = only(loop.on_state(0.0, (1000 + 2 * k) * MS, Q0, np.zeros(6), applied if tau_given else None))
            if command.torque_nm is not None:
                applied = command.torque_nm if k < 10 or k > 30 else applied
                torques.append(command.torque_nm)
        return np.array(torques)
    torques = run(True)
    steps = np.abs(np.diff(torques[9:], axis=0)).max()
    assert steps < 1e-6, steps                       # gravity hold -> applied gravity -> gravity hold: no step
    legacy = run(False)                              # no measured torque: from zero, as before
    assert np.abs(np.diff(legacy[9:], axis=0)).max() > 1.0


def test_blend_out_of_pa10_vel_starts_at_the_applied_torque_and_ramps(model: Any) -> None:
    loop = make(model, controller="PA10_vel", trajectory="hold")
    loop.on_state(0.0, 1000 * MS, Q0, np.zeros(6), np.zeros(6))
    applied = np.array([1.0, -58.5, -20.0, 0.5, 1.0, 0.1])
    loop.request_switch("grv_PD")
    first = only(loop.on_state(0.0, 1002 * MS, Q0, np.zeros(6), applied))
    assert first.torque_nm.tolist() == applied.tolist()
    torques = [first.torque_nm] + [only(loop.on_state(0.0, (1004 + 2 * k) * MS, Q0, np.zeros(6), applied)).torque_nm
                                   for k in range(30)]
    steps = np.abs(np.diff(np.array(torques), axis=0)).max(axis=0)
    assert np.all(steps <= np.abs(model.gravity(Q0) - applied) / 25.0 + 1e-9)   # 2 ms of a 50 ms blend
    np.testing.assert_allclose(torques[-1], model.gravity(Q0), atol=1e-9)


@pytest.mark.parametrize("field, value", [("q", math.nan), ("qd", math.inf), ("qd", 1e300), ("q", -1e300),
                                          ("q", 7.0), ("qd", 2 * MAX_VELOCITY_RADPS)])
def test_non_finite_or_absurd_input_gets_the_safe_command(model: Any, field: str, value: float) -> None:
    loop = make(model, controller="PD", trajectory="hold")
    loop.on_state(0.0, 1000 * MS, Q0, np.zeros(6))
    q, qd = Q0.copy(), np.zeros(6)
    (q if field == "q" else qd)[1] = value
    command = only(loop.on_state(0.0, 1002 * MS, q, qd))
    assert command.safe_reason is not None and field in command.safe_reason
    np.testing.assert_allclose(command.torque_nm, model.gravity(Q0), atol=1e-9)   # held at the last sane q
    good = only(loop.on_state(0.0, 1004 * MS, Q0, np.zeros(6)))                    # and it recovers
    assert good.safe_reason is None and loop.fault is None


def test_absurd_imu_for_a_sensor_law_gets_the_safe_command(model: Any) -> None:
    loop = make(model, controller="grv_frc_PD_s_acc", sim_time=True)
    loop.on_imu(0.0, 1000 * MS, np.array([0.0, 1e300, 9.81]), np.zeros(2))
    command = only(loop.on_state(0.0, 1000 * MS, Q0, np.zeros(6)))
    assert "specific_force" in (command.safe_reason or "")
    loop.on_imu(0.0, 1002 * MS, np.array([0.0, math.nan, 9.81]), np.zeros(2))
    assert "specific_force" in (only(loop.on_state(0.0, 1002 * MS, Q0, np.zeros(6))).safe_reason or "")


def test_bad_states_get_the_safe_command_and_nothing_comes_before_the_first(model: Any) -> None:
    loop = make(model)
    assert loop.tick(5.0) == []
    zero = only(loop.on_state(0.0, MS, np.full(6, math.nan), np.zeros(6)))
    assert zero.torque_nm.tolist() == [0.0] * 6 and "before the first cycle" in (zero.safe_reason or "")
    assert "bad joint state" in (only(loop.on_bad_state(0.0, 2 * MS, "names lack W2")).safe_reason or "")
    assert "bad joint state" in (only(loop.on_state(0.0, 3 * MS, Q0[:5], np.zeros(6))).safe_reason or "")


@pytest.mark.parametrize("name", ["PD", "PID", "grv_frc_PD_s_acc", "W-B_FULL_adap", "S-L_FULL_s_rp", "PA10_vel"])
def test_no_garbage_ever_reaches_the_actuator(model: Any, name: str) -> None:
    """Fuzz: NaN, Inf, 1e300, huge and tiny values in every input; every command is finite and
    within the rated torques (velocity limits for PA10_vel)."""
    rng = np.random.default_rng(7)
    loop = make(model, controller=name, trajectory="sine", sim_time=True)
    specials = np.array([math.nan, math.inf, -math.inf, 1e300, -1e300, 1e6, 50.0, -7.0])
    rated, vel = model.params.rated_torque, model.params.rated_velocity
    for k in range(300):
        q, qd = Q0 + 0.05 * rng.standard_normal(6), 0.2 * rng.standard_normal(6)
        force, rp, tau = LEVEL_FORCE + 0.2 * rng.standard_normal(3), 0.05 * rng.standard_normal(2), rng.normal(0, 50, 6)
        for array in (q, qd, force, rp, tau):
            if rng.random() < 0.08:
                array[rng.integers(array.size)] = rng.choice(specials)
        if k % 50 == 25:
            loop.request_switch(["PA10_vel", "grv_PD", name][k // 50 % 3])
        command = loop.step(2 * MS * k, q, qd, tau, force, rp)
        assert command is not None
        if command.velocity_radps is not None:
            assert np.isfinite(command.velocity_radps).all() and np.all(np.abs(command.velocity_radps) <= vel + 1e-9)
        else:
            assert np.isfinite(command.torque_nm).all() and np.all(np.abs(command.torque_nm) <= rated * (1 + 1e-9))


def test_run_time_settings_are_validated_together(model: Any) -> None:
    loop = make(model)
    loop.update(safe_command="zero", sensor_timeout_s=0.2)
    assert loop.settings.safe_command == "zero" and loop.settings.sensor_timeout_s == 0.2
    with pytest.raises(pc.ControllerError, match="state_timeout_s"):
        loop.update(safe_command="gravity_hold", state_timeout_s=20.0)
    assert loop.settings.safe_command == "zero"
    with pytest.raises(pc.ControllerError, match="not changeable"):
        loop.update(trajectory="sine")
