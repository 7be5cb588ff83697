"""BatchControlLoop: row i of every cycle equals ControlLoop(settings[i]).step of the same inputs
(1e-12), for every registered law, both thesis sines, fixed and moving base inputs, the safe
commands included, whatever the other rows are."""
from __future__ import annotations

import os
import subprocess
import sys
from typing import Any

import numpy as np
import pytest

from pa10_controllers import ControllerError, controller_names
from pa10_controllers.batch import BatchCommand, BatchControlLoop
from pa10_controllers.loop import Command, ControlLoop, LoopSettings

pytestmark = pytest.mark.parallel

MS = 1_000_000
PERIOD_NS = 2 * MS
Q0 = np.array([0.1, 0.5, 0.6, -0.2, 0.3, 0.1])
LEVEL_FORCE = np.array([0.0, 0.0, 9.81])
TOL = 1e-12


class Inputs:
    """Per-row states near the reference and IMU samples: a level fixed base, or a moving one
    (specific force and clinometer varying per row and cycle)."""

    def __init__(self, n: int, moving: bool, seed: int = 0):
        self.rng = np.random.default_rng(seed)
        self.n, self.moving = n, moving
        self.q = Q0 + 0.01 * self.rng.standard_normal((n, 6))

    def cycle(self, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        rng, n = self.rng, self.n
        self.q = self.q + 0.004 * rng.standard_normal((n, 6))
        qd = 0.2 * rng.standard_normal((n, 6))
        tau = 20.0 * rng.standard_normal((n, 6))
        if self.moving:
            force = LEVEL_FORCE + 0.8 * rng.standard_normal((n, 3))
            roll_pitch = 0.1 * rng.standard_normal((n, 2))
        else:
            force, roll_pitch = np.tile(LEVEL_FORCE, (n, 1)), np.zeros((n, 2))
        return self.q.copy(), qd, tau, force, roll_pitch


def assert_row_equals(batch: BatchCommand, i: int, expected: Command | None) -> None:
    assert expected is not None
    assert batch.safe_reason[i] == expected.safe_reason, i
    if expected.velocity_radps is not None:
        assert batch.velocity_mode[i]
        np.testing.assert_allclose(batch.velocity_radps[i], expected.velocity_radps, rtol=TOL, atol=TOL)
        assert batch.torque_nm[i].tolist() == [0.0] * 6
    else:
        assert not batch.velocity_mode[i] and np.isnan(batch.velocity_radps[i]).all()
        assert expected.torque_nm is not None
        np.testing.assert_allclose(batch.torque_nm[i], expected.torque_nm, rtol=TOL, atol=TOL)
    result = expected.result
    assert batch.answered[i] == (result is not None), i
    if result is None:
        assert np.isnan(batch.q_desired_rad[i]).all() and np.isnan(batch.gravity_base_mps2[i]).all()
    if result is not None:
        np.testing.assert_allclose(batch.q_desired_rad[i], result.q_desired_rad, rtol=TOL, atol=TOL)
        np.testing.assert_allclose(batch.qd_desired_radps[i], result.qd_desired_radps, rtol=TOL, atol=TOL)
        np.testing.assert_allclose(batch.gravity_base_mps2[i], result.gravity_base_mps2, rtol=TOL, atol=TOL)


def words(reason: str | None) -> str | None:
    """A reason without the numbers it quotes."""
    return None if reason is None else reason.split("[")[0]


def run_both(model: Any, settings: list[LoopSettings], inputs: Inputs, cycles: int,
             spoil: Any = None, loose: tuple[int, ...] = ()) -> tuple[BatchControlLoop, list[ControlLoop], list[list[tuple[int, str, str]]]]:
    """Step the batch and one ControlLoop per row on the same inputs, comparing every row of
    every cycle; `spoil(k, q, qd, force, roll_pitch)` may corrupt some rows' inputs in place; rows
    `loose` are compared on their reasons and answers only (numbers past 1e300 round apart)."""
    batch_log: list[tuple[int, str, str]] = []
    scalar_logs: list[list[tuple[str, str]]] = [[] for _ in settings]
    batch = BatchControlLoop(settings, model, lambda row, level, text: batch_log.append((row, level, text)))
    loops = [ControlLoop(s, model, (lambda log: lambda level, text: log.append((level, text)))(scalar_logs[i]))
             for i, s in enumerate(settings)]
    for k in range(cycles):
        q, qd, tau, force, roll_pitch = inputs.cycle(k)
        if spoil is not None:
            spoil(k, q, qd, force, roll_pitch)
        command = batch.step(k * PERIOD_NS, q, qd, tau, force, roll_pitch)
        for i, loop in enumerate(loops):
            expected = loop.step(k * PERIOD_NS, q[i], qd[i], tau[i], force[i], roll_pitch[i])
            if i in loose:
                assert expected is not None and words(command.safe_reason[i]) == words(expected.safe_reason)
                assert command.answered[i] == (expected.result is not None)
            else:
                assert_row_equals(command, i, expected)
    for i, log in enumerate(scalar_logs):
        mine = [(level, text) for row, level, text in batch_log if row == i]
        if i in loose:
            assert [(level, words(text)) for level, text in mine] == [(level, words(text)) for level, text in log]
        else:
            assert mine == log
    return batch, loops, [[entry for entry in batch_log if entry[0] == i] for i in range(len(settings))]


@pytest.mark.parametrize("moving", [False, True], ids=["fixed_base", "moving_base"])
def test_every_row_equals_its_control_loop(model: Any, moving: bool) -> None:
    settings = [LoopSettings.defaults(controller=name, trajectory=trajectory, sim_time=True, ramp_time_s=0.02)
                for name in controller_names() for trajectory in ("sine", "ssine")]
    batch, _, _ = run_both(model, settings, Inputs(len(settings), moving), cycles=25)
    assert len(batch.groups) == 12       # the law families: the gravity source and C+C are chosen per row



@pytest.mark.parametrize("switched_off", [
    {"coriolis": False}, {"unity_inertia": True}, {"link_inertia": False}, {"gravity": False},
    {"friction": False}, {"motor_inertia": False}], ids=lambda terms: next(iter(terms)))
def test_a_law_model_with_terms_switched_off_gives_the_loops_numbers(model: Any, switched_off: dict[str, bool]) -> None:
    reduced = model.with_terms(**switched_off)
    settings = [LoopSettings.defaults(controller=name, trajectory="sine", sim_time=True, ramp_time_s=0.02)
                for name in controller_names()]
    run_both(reduced, settings, Inputs(len(settings), moving=True, seed=13), cycles=8)

def test_a_bad_row_gets_the_safe_command_of_its_loop_and_leaves_the_others_untouched(model: Any) -> None:
    names = ["grv_frc_PD_s_acc", "W-B_FULL_s_rp", "S-L_FULL_adap", "PID", "PA10_vel", "lin_FULL_s_acc"]
    settings = [LoopSettings.defaults(controller=name, trajectory="sine", sim_time=True) for name in names * 2]

    def spoil(k: int, q: np.ndarray, qd: np.ndarray, force: np.ndarray, roll_pitch: np.ndarray) -> None:
        if k == 0:
            q[3] = np.nan                 # PID: no plausible position before the first cycle
        if 5 <= k < 8:
            q[4, 2] = np.nan              # PA10_vel: a non-finite position
            qd[2, 0] = 50.0               # S-L_FULL_adap: an absurd velocity
        if 6 <= k < 9:
            force[0] = [0.0, 0.0, 1e3]    # grv_frc_PD_s_acc: an absurd IMU sample
            force[5, 1] = np.nan          # lin_FULL_s_acc: a non-finite one
            roll_pitch[1, 0] = np.nan     # W-B_FULL_s_rp: a law error (non-finite clinometer)
    _, _, logs = run_both(model, settings, Inputs(len(settings), moving=True), cycles=14, spoil=spoil)
    for i in (0, 1, 2, 3, 4, 5):
        assert any(level == "warn" for _, level, _ in logs[i]), i          # the spoiled rows
        assert not any(level == "warn" for _, level, _ in logs[i + 6]), i  # their twins untouched


def test_runs_of_one_law_with_different_parameters_share_a_group(model: Any) -> None:
    params: list[dict[str, Any]] = [
        {}, {"kp_motor": [300.0] * 6}, {"velocity_filter": "median", "velocity_filter_length": 5},
        {"velocity_filter": "mean", "velocity_filter_length": 4}, {"torque_limit_nm": [20.0, 20.0, 20.0, 5.0, 5.0, 5.0]},
        {"adaptation_gain_motor": [20000.0, 100.0, 9000.0], "skip_adaptation_when_saturated": False},
        {"pushback_upper_rad": [0.2] * 6, "pushback_lower_rad": [-0.2] * 6}]
    settings = [LoopSettings.defaults(controller=name, law_params=p, trajectory=trajectory, sim_time=True)
                for name in ("grv_frc_sat_sl_adap", "PID", "W-B_noCC_adap") for p in params
                for trajectory in ("sine", "asinestep")]
    batch, _, _ = run_both(model, settings, Inputs(len(settings), moving=True, seed=3), cycles=30)
    assert len(batch.groups) < len(settings)
    assert (("PID",), 8) in batch.groups                  # defaults, kp, torque limit, push-back range


def test_every_trajectory_and_origin_shares_one_batch(model: Any) -> None:
    settings = [LoopSettings.defaults(controller=name, trajectory=trajectory, trajectory_origin=origin,
                                      trajectory_joint=joint, ramp_time_s=ramp, sim_time=True)
                for name in ("grv_PD", "lin_noCC_s_rp", "PA10_vel")
                for trajectory, origin, joint, ramp in (("hold", "start", "E1", 1.0), ("sstep", "zero", "E1", 0.0),
                                                        ("dstep", "start", "E1", 0.01), ("asinestep", "zero", "W1", 0.0),
                                                        ("ssine", "zero", "E1", 0.0), ("sine", "start", "S2", 0.5))]
    run_both(model, settings, Inputs(len(settings), moving=True, seed=11), cycles=40)


@pytest.mark.filterwarnings("ignore:overflow:RuntimeWarning")  # the estimate overflows on purpose
def test_a_diverging_adaptive_estimate_is_a_law_error_of_its_row_only(model: Any) -> None:
    wild = {"adaptation_gain_motor": [1.7e308] * 3, "skip_adaptation_when_saturated": False}
    settings = [LoopSettings.defaults(controller="grv_frc_PD_adap", law_params=p, trajectory="sine", sim_time=True)
                for p in (wild, {})]

    def far_and_fast(k: int, q: np.ndarray, qd: np.ndarray, force: np.ndarray, roll_pitch: np.ndarray) -> None:
        q[0] += 2.0     # a large, steady adaptation error: the estimate's steps add up past 1e308
        qd[0] = 29.0
    _, loops, logs = run_both(model, settings, Inputs(2, moving=False, seed=5), cycles=320, spoil=far_and_fast,
                              loose=(0,))
    assert any("diverged" in text for _, _, text in logs[0]) and loops[1].fault is None


def test_stamps_repeat_and_restart_per_row_as_the_loop(model: Any) -> None:
    settings = [LoopSettings.defaults(controller=name, trajectory="sine", sim_time=True)
                for name in ("grv_PD", "S-L_noCC_s_rp")]
    batch = BatchControlLoop(settings, model)
    loops = [ControlLoop(s, model) for s in settings]
    inputs = Inputs(2, moving=True, seed=7)
    for stamp in (0, 2, 4, 4, 6, 2, 4, 6):
        q, qd, tau, force, roll_pitch = inputs.cycle(0)
        command = batch.step(stamp * MS, q, qd, tau, force, roll_pitch)
        for i, loop in enumerate(loops):
            assert_row_equals(command, i, loop.step(stamp * MS, q[i], qd[i], tau[i], force[i], roll_pitch[i]))


def test_inactive_rows_are_not_stepped(model: Any) -> None:
    settings = [LoopSettings.defaults(controller="PID", trajectory="sine", sim_time=True)] * 2
    batch = BatchControlLoop(settings, model)
    loop = ControlLoop(settings[0], model)
    inputs = Inputs(2, moving=False, seed=9)
    for k in range(6):
        q, qd, tau, force, roll_pitch = inputs.cycle(k)
        command = batch.step(k * PERIOD_NS, q, qd, tau, force, roll_pitch, active=[True, k % 2 == 0])
        assert_row_equals(command, 0, loop.step(k * PERIOD_NS, q[0], qd[0], tau[0], force[0], roll_pitch[0]))
        assert command.answered[1] == (k % 2 == 0)
        assert np.isnan(command.torque_nm[1]).all() == (k % 2 == 1)


def test_the_batch_refuses_run_time_switching_and_bad_shapes(model: Any) -> None:
    batch = BatchControlLoop([LoopSettings.defaults(controller="PD")] * 3, model)
    with pytest.raises(ControllerError, match="switching"):
        batch.request_switch("PID")
    with pytest.raises(ControllerError, match=r"q: expected shape \(3, 6\)"):
        batch.step(0, np.zeros((2, 6)), np.zeros((3, 6)), None, np.zeros((3, 3)), np.zeros((3, 2)))
    with pytest.raises(ControllerError, match=r"roll_pitch: expected shape \(3, 2\)"):
        batch.step(0, np.zeros((3, 6)), np.zeros((3, 6)), None, np.zeros((3, 3)), np.zeros(3))
    with pytest.raises(ControllerError, match=r"active: expected shape \(3,\)"):
        batch.step(0, np.zeros((3, 6)), np.zeros((3, 6)), None, np.zeros((3, 3)), np.zeros((3, 2)), [True])
    with pytest.raises(ControllerError, match="no run"):
        BatchControlLoop([], model)


_UNCOMPILED_SCRIPT = """
import numpy as np
from pa10_controllers import controller_names
from pa10_controllers.batch import BatchControlLoop
from pa10_controllers.loop import LoopSettings
from pa10_dynamics import PA10Model
settings = [LoopSettings.defaults(controller=name, trajectory="ssine", sim_time=True, ramp_time_s=0.02)
            for name in controller_names()]
rng = np.random.default_rng(17)
n = len(settings)
batch = BatchControlLoop(settings, PA10Model())
q = np.array([0.1, 0.5, 0.6, -0.2, 0.3, 0.1]) + 0.01 * rng.standard_normal((n, 6))
out = []
for k in range(12):
    q = q + 0.004 * rng.standard_normal((n, 6))
    command = batch.step(k * 2_000_000, q, 0.2 * rng.standard_normal((n, 6)), None,
                         np.array([0.0, 0.0, 9.81]) + 0.8 * rng.standard_normal((n, 3)),
                         0.1 * rng.standard_normal((n, 2)))
    out.append(np.where(command.velocity_mode[:, None], command.velocity_radps, command.torque_nm))
print(repr(np.array(out).tolist()))
"""


def test_the_uncompiled_kernel_gives_the_compiled_commands() -> None:
    """law_kernel.law_rows as plain Python (PA10_NO_JIT=1, the debugging mode) and compiled give
    the same commands for every law: the source read is the code run."""
    out = {}
    for jit in ("0", "1"):
        env = dict(os.environ, PA10_NO_JIT="1" if jit == "0" else "0")
        done = subprocess.run([sys.executable, "-c", _UNCOMPILED_SCRIPT], env=env, capture_output=True, text=True,
                              timeout=500)
        assert done.returncode == 0, done.stderr
        out[jit] = np.array(eval(done.stdout))
    assert out["1"].shape == (12, len(controller_names()), 6) and np.abs(out["1"]).max() > 1.0
    np.testing.assert_allclose(out["0"], out["1"], rtol=1e-12, atol=1e-12)
