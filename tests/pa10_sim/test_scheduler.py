"""SimLoop without DDS: lockstep waiting, timeouts, /clock resend, motion buffering, real-time
accounting and the SAFE STOP of a dead controller (issue 14)."""
from __future__ import annotations

import numpy as np
import pytest

from pa10_controllers.trajectories import make_trajectory
from pa10_dynamics import BaseMotion, PA10Model
from pa10_sim.plant import ArmCommand, ArmMeasurement, ArmPlant, PlantConfig, PlantError
from pa10_sim.scheduler import CLOCK_RESEND_S, MOTION_BUFFER_SIZE, SimLoop, SimLoopConfig

pytestmark = pytest.mark.parallel

PERIOD_NS = 2_000_000
MODEL = PA10Model()


class Outputs:
    """Records what the loop publishes and logs."""

    def __init__(self) -> None:
        self.states: list[tuple[int, ArmMeasurement]] = []
        self.clocks: list[int] = []
        self.logs: list[tuple[str, str]] = []

    def publish_state(self, t_ns: int, measurement: ArmMeasurement) -> None:
        self.states.append((t_ns, measurement))

    def publish_clock(self, t_ns: int) -> None:
        self.clocks.append(t_ns)

    def log(self, level: str, text: str) -> None:
        self.logs.append((level, text))


def make_loop(q0: tuple[float, ...] = (0.0, 0.6, 0.8, 0.0, 0.5, 0.0), config: PlantConfig | None = None,
              **settings: object) -> tuple[SimLoop, Outputs]:
    plant = ArmPlant(MODEL, config or PlantConfig.clean(), np.random.default_rng(1))
    plant.reset(np.array(q0))
    outputs = Outputs()
    settings = {"discovery_settle_s": 0.0, **settings}
    return SimLoop(plant, SimLoopConfig(**settings), outputs), outputs  # type: ignore[arg-type]


def pd_gravity(m: ArmMeasurement, q_desired: np.ndarray, qd_desired: np.ndarray) -> ArmCommand:
    gains_p, gains_d = np.array([900.0, 1500, 700, 100, 100, 60]), np.array([60.0, 90, 40, 6, 6, 3])
    return ArmCommand.torque(MODEL.gravity(m.position) - gains_p * (m.position - q_desired)
                             - gains_d * (m.velocity - qd_desired))


def test_lockstep_waits_for_command_and_motion_then_steps_and_finishes() -> None:
    loop, out = make_loop(duration_s=0.01, clock_every=2)
    loop.tick(0.0)
    # primed: /clock t_0 first, the state t_0 once the platform motion of t_0 is here
    assert out.states == [] and out.clocks == [0] and loop.state == "priming"
    loop.on_motion(0, BaseMotion.fixed(), 0.0)
    assert [t for t, _ in out.states] == [0] and out.clocks == [0] and loop.state == "waiting"
    loop.on_command(0, pd_gravity(out.states[-1][1], np.zeros(6), np.zeros(6)), 0.0)
    assert loop.t_ns == PERIOD_NS   # the motion of t_0 was here: the command steps at once
    now = 0.0
    while not loop.finished:
        t = loop.t_ns
        loop.on_command(t, pd_gravity(out.states[-1][1], np.zeros(6), np.zeros(6)), now)
        assert loop.t_ns == t  # no step without the platform motion of t_k
        loop.on_motion(t, BaseMotion.fixed(), now)
        now += 0.001
    assert loop.exit_code == 0 and loop.counters["cycles"] == 6 and loop.index == 6
    assert [t for t, _ in out.states] == [k * PERIOD_NS for k in range(6)] and out.clocks == [0, 4e6, 8e6]
    assert loop.counters["stale_messages"] == loop.counters["missing_commands"] == 0
    assert "run complete at t = 0.010 s" in out.logs[-1][1]


@pytest.mark.parametrize("mode", ["lockstep", "realtime"])
def test_a_held_start_sends_nothing_and_its_start_up_timeout_runs_only_after_the_hold(mode: str) -> None:
    plant = ArmPlant(MODEL, PlantConfig.clean(), np.random.default_rng(1))
    plant.reset(np.zeros(6))
    out, hold, discovered = Outputs(), [True], [False]
    loop = SimLoop(plant, SimLoopConfig(mode=mode, platform=False, duration_s=0.01, startup_timeout_s=5.0,
                                        discovery_settle_s=0.5), out,
                   graph_ready=lambda: discovered[0], held=lambda: hold[0])
    for now in (0.0, 1.0, 10.0, 100.0):  # held far past startup_timeout: still nothing, no warning
        loop.tick(now)
    assert out.states == out.clocks == [] and out.logs == [] and loop.state == "starting"
    discovered[0] = True
    loop.tick(100.2)  # discovered during the hold: the settle starts now, the hold still stops it
    loop.tick(101.0)
    assert out.states == out.clocks == []
    hold[0] = False
    loop.tick(101.001)  # released after the settle: the first cycle goes out at once
    assert (out.clocks or out.states) and not out.logs
    # released with nobody discovered: the start-up timeout runs from the release
    loop2, out2 = make_loop(duration_s=0.01, platform=False, startup_timeout_s=5.0)
    hold2 = [True]
    loop2.graph_ready, loop2.held = (lambda: False), (lambda: hold2[0])
    loop2.tick(0.0)
    loop2.tick(199.0)
    hold2[0] = False
    loop2.tick(200.0)
    loop2.tick(204.9)
    assert out2.states == out2.logs == []
    loop2.tick(205.1)
    assert "not discovered within startup_timeout" in out2.logs[0][1] and out2.states


def test_a_motion_of_t0_already_here_at_the_start_is_not_waited_for_again() -> None:
    loop, out = make_loop(duration_s=0.01)
    loop.on_motion(0, BaseMotion.fixed(), 0.0)   # before the start-up wait is over
    loop.tick(0.0)
    assert [t for t, _ in out.states] == [0] and out.clocks == [0] and loop.state == "waiting"
    loop.on_command(0, pd_gravity(out.states[-1][1], np.zeros(6), np.zeros(6)), 0.0)
    assert loop.t_ns == PERIOD_NS


def test_lockstep_missing_command_times_out_to_the_safe_command_logged_once() -> None:
    loop, out = make_loop(duration_s=0.01, platform=False, command_timeout_s=0.02)
    now = 0.0
    while not loop.finished:
        loop.tick(now)
        now += 0.03
    assert loop.exit_code == 0 and loop.counters["missing_commands"] == 6
    assert sum("within command_timeout" in text for _, text in out.logs) == 1
    assert np.abs(out.states[-1][1].position - out.states[0][1].position).max() < 1e-3  # hold


def test_the_first_states_command_may_wait_for_the_platform_sides_start_up() -> None:
    """t_0's answer waits for the IMU sample of t_0, which the base sensors' start-up gate may
    still hold: the first command waits FIRST_COMMAND_TIMEOUT_S, the later ones command_timeout_s."""
    from pa10_sim.scheduler import FIRST_COMMAND_TIMEOUT_S

    loop, out = make_loop(duration_s=0.01, command_timeout_s=0.02)
    loop.tick(0.0)
    loop.on_motion(0, BaseMotion.fixed(), 0.0)  # the state t_0 goes out
    loop.tick(FIRST_COMMAND_TIMEOUT_S - 0.1)   # long past command_timeout: still waiting for t_0's answer
    assert loop.counters["missing_commands"] == 0 and loop.index == 0
    loop.on_command(0, ArmCommand.torque(np.zeros(6)), FIRST_COMMAND_TIMEOUT_S - 0.05)
    assert loop.index == 1
    loop.on_motion(PERIOD_NS, BaseMotion.fixed(), FIRST_COMMAND_TIMEOUT_S - 0.05)
    loop.tick(FIRST_COMMAND_TIMEOUT_S + 0.1)   # t_1 unanswered for 0.15 s > command_timeout
    assert loop.counters["missing_commands"] == 1 and loop.index == 2
    # a fixed base has no platform side to wait for: t_0 gets command_timeout_s too
    fixed, _ = make_loop(duration_s=0.01, platform=False, command_timeout_s=0.02)
    fixed.tick(0.0)
    fixed.tick(0.05)
    assert fixed.counters["missing_commands"] == 1


def test_lockstep_missing_motion_resends_the_clock_then_fails() -> None:
    loop, out = make_loop(duration_s=0.01, platform_timeout_s=CLOCK_RESEND_S * 2.5)
    loop.tick(0.0)
    loop.on_command(0, ArmCommand.torque(np.zeros(6)), 0.0)
    for now in (1.0, CLOCK_RESEND_S + 0.1, 2 * CLOCK_RESEND_S + 0.2):
        loop.tick(now)
    assert loop.counters["clock_resends"] == 2 and out.clocks == [0, 0, 0] and not loop.finished
    loop.tick(CLOCK_RESEND_S * 2.6)
    assert loop.finished and loop.exit_code == 1 and "within platform_timeout" in out.logs[-1][1]


def test_motions_ahead_are_kept_for_their_cycle_and_stale_ones_counted() -> None:
    loop, _ = make_loop(duration_s=0.1)
    loop.tick(0.0)
    for k in range(5):  # a leading platform: five cycles ahead
        loop.on_motion(k * PERIOD_NS, BaseMotion.fixed(), 0.0)
    for k in range(5):
        loop.on_command(k * PERIOD_NS, ArmCommand.torque(np.zeros(6)), 0.0)
    assert loop.index == 5 and loop.counters["stale_messages"] == 0
    loop.on_motion(0, BaseMotion.fixed(), 0.0)  # a cycle already done
    loop.on_command(3 * PERIOD_NS, ArmCommand.torque(np.zeros(6)), 0.0)
    assert loop.counters["stale_messages"] == 2
    for k in range(6, 6 + MOTION_BUFFER_SIZE + 1):
        loop.on_motion(k * PERIOD_NS, BaseMotion.fixed(), 0.0)
    assert loop.counters["stale_messages"] == 3  # the one beyond the buffer


def test_a_malformed_command_is_counted_and_answered_with_the_safe_command() -> None:
    loop, out = make_loop(duration_s=0.1, platform=False)
    loop.tick(0.0)
    loop.on_bad_command(0, PlantError("NaN"), 0.0)
    loop.on_bad_command(0, PlantError("NaN"), 0.0)  # now stale: t_0 is answered
    assert loop.index == 1 and loop.counters["bad_commands"] == 2 and loop.counters["stale_messages"] == 1
    assert sum("malformed" in text for _, text in out.logs) == 1


def test_realtime_accounting() -> None:
    loop, out = make_loop(mode="realtime", duration_s=0.02, platform=False)
    now = 0.0
    for k in range(11):
        loop.tick(now)
        if k not in (4, 5):  # the answers to states 4 and 5 come late (1.5 periods)
            loop.on_command(k * PERIOD_NS, ArmCommand.torque(MODEL.gravity(out.states[-1][1].position)), now + 5e-4)
        if k == 6:
            loop.on_command(4 * PERIOD_NS, ArmCommand.torque(np.zeros(6)), now + 1e-3)
        now += 0.002 if k != 8 else 0.0045  # tick 9 comes more than a period late
    assert loop.finished and loop.counters["cycles"] == 11
    assert loop.counters["late_answers"] == 1 and loop.counters["overruns"] == 1
    assert loop.counters["deadline_misses"] == 2 and loop.counters["held_ticks"] == 3
    assert loop.counters["lost_periods"] == 1  # 20.5 ms of wall time for 10 periods: one had no tick
    assert loop.counters["safe_stops"] == 0 and loop.counters["missing_commands"] == 1  # tick 0: none yet
    assert loop.counters["loop_latency_p50_us"] == 500 and len(loop.loop_latencies_s) == 10


def test_a_real_time_loop_that_cannot_keep_up_counts_every_period_it_lost() -> None:
    """Ticks 2.5 periods apart: every tick is an overrun, and the simulated time falls 1.5 periods
    behind the wall clock per tick (the overruns alone would say one miss per tick)."""
    loop, out = make_loop(mode="realtime", duration_s=0.04, platform=False)
    now = 0.0
    for _ in range(21):
        loop.tick(now)
        loop.on_command(loop.t_ns - PERIOD_NS, ArmCommand.torque(np.zeros(6)), now)
        now += 2.5 * PERIOD_NS * 1e-9
    assert loop.finished and loop.counters["overruns"] == 20
    assert loop.counters["lost_periods"] == 30  # 50 periods of wall time for 20 ticks after the first


def run_and_kill(kill_s: float, after_s: float = 0.5, **settings: object) -> tuple[SimLoop, Outputs, float, np.ndarray]:
    """Real time, default plant, PD + gravity on the thesis' sine (eq. 5.25); the controller dies
    at kill_s (no command answers a state from then on). Returns (loop, outputs, the fastest
    joint's speed at the kill, positions from the kill on (rows))."""
    loop, out = make_loop(q0=(0.0,) * 6, config=PlantConfig.default(), mode="realtime",
                          duration_s=kill_s + after_s, platform=False, **settings)
    reference = make_trajectory("sine")
    now = 0.0
    while not loop.finished:
        loop.tick(now)
        t_ns, m = out.states[-1]
        if t_ns < kill_s * 1e9:
            q_desired, qd_desired, _ = reference.sample(t_ns / 1e9)
            loop.on_command(t_ns, pd_gravity(m, q_desired, qd_desired), now + 4e-4)
        now += 0.002
    after = [(t, m) for t, m in out.states if t >= kill_s * 1e9]
    return loop, out, float(np.abs(after[0][1].velocity).max()), np.array([m.position for _, m in after])


def test_a_dead_controller_stops_the_arm_within_0_01_rad() -> None:
    """Killed mid-run with the joints at ~0.3 rad/s: on the safe hold 3 periods (6 ms) later,
    moved < 0.01 rad in all, then held."""
    loop, out, speed, after = run_and_kill(0.6)  # the sine's time-warp start: ~0.37 rad/s at 0.6 s
    assert 0.2 < speed < 0.6  # it was moving
    assert np.abs(after - after[0]).max() < 0.01
    assert np.abs(out.states[-1][1].velocity).max() < 0.05  # held
    assert loop.counters["safe_stops"] == 1 and loop.safe_holding
    assert sum("SAFE STOP" in text for _, text in out.logs) == 1


def test_a_dead_controller_at_full_speed_is_stopped_in_milliseconds() -> None:
    """Killed at 1 s (issue 14's case: it swung 1.4-1.7 rad with the old 1 s timeout), joints at
    ~1.8 rad/s: the arm covers speed x 4 periods before the hold engages (physics: the 0.01 rad
    target needs a speed under ~0.6 rad/s at 3 periods) and stops within 0.03 rad in all."""
    loop, out, speed, after = run_and_kill(1.0)
    assert speed > 1.5
    window = 4  # the last command answered state k-1; the hold applies from tick k + 3
    assert np.abs(after[window] - after[0]).max() < speed * window * 0.002 * 1.1
    assert np.abs(after - after[0]).max() < 0.03
    assert np.abs(out.states[-1][1].velocity).max() < 0.05 and loop.counters["safe_stops"] == 1
    _, _, _, after_one = run_and_kill(1.0, command_timeout_periods=1)  # the range's other end
    assert np.abs(after_one - after_one[0]).max() < np.abs(after - after[0]).max()


def test_commands_coming_back_release_the_safe_hold() -> None:
    loop, out = make_loop(mode="realtime", duration_s=0.1, platform=False, command_timeout_periods=2)
    now = 0.0
    for k in range(30):
        loop.tick(now)
        if not 5 <= k < 10:
            loop.on_command(k * PERIOD_NS, ArmCommand.torque(MODEL.gravity(out.states[-1][1].position)), now)
        now += 0.002
    assert loop.counters["safe_stops"] == 1 and not loop.safe_holding
    assert any("safe hold released" in text for _, text in out.logs)


def test_config_refusals() -> None:
    for bad in ({"mode": "turbo"}, {"safe_command": "brake"}, {"command_timeout_periods": 0}):
        with pytest.raises(PlantError):
            SimLoopConfig(**bad)  # type: ignore[arg-type]
    assert SimLoopConfig(duration_s=2.151).last_index == 1076 and SimLoopConfig().last_index is None


def test_a_lab_driving_the_loop_per_cycle_gets_the_plant_loop_bit_for_bit() -> None:
    """What the in-process lab does (plant.step per cycle on the tape's motion) through SimLoop."""
    q0 = np.array([0.0, 0.6, 0.8, 0.0, 0.5, 0.0])
    bases = [BaseMotion.from_roll_pitch(0.05 * np.sin(0.01 * k), 0.0, 0.005 * np.cos(0.01 * k)) for k in range(51)]
    direct = ArmPlant(MODEL, PlantConfig.default(), np.random.default_rng(7))
    direct.reset(q0)
    expected = []
    for k in range(51):
        m = direct.measure()
        expected.append(m.position.copy())
        if k < 50:
            direct.step(pd_gravity(m, np.zeros(6), np.zeros(6)), bases[k], 0.002)
    plant = ArmPlant(MODEL, PlantConfig.default(), np.random.default_rng(7))
    plant.reset(q0)
    out = Outputs()
    loop = SimLoop(plant, SimLoopConfig(duration_s=0.1), out)
    loop.start()
    while not loop.finished:
        t_ns, m = out.states[-1]
        loop.on_motion(t_ns, bases[loop.index], 0.0)
        loop.on_command(t_ns, pd_gravity(m, np.zeros(6), np.zeros(6)), 0.0)
    assert len(out.states) == 51
    for (_, m), position in zip(out.states, expected):
        assert np.array_equal(m.position, position)
