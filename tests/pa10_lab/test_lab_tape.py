"""The platform tape: the open-loop platform side of a run, computed once and shared by runs."""
import hashlib

import numpy as np
import pytest

from pa10_dynamics import BaseMotion, PA10Model
from pa10_lab import campaign
from pa10_lab.lab import (
    ExperimentConfig,
    ExperimentError,
    platform_side,
    run_in_process,
    run_interleaved,
)

pytestmark = pytest.mark.parallel

FIELDS = ("position", "velocity", "applied_torque", "reference_position", "reference_velocity", "command_torque",
          "gravity_estimate", "imu_acceleration")


def assert_same_run(run, expected):
    for name in FIELDS:
        actual = getattr(run, name)
        assert actual.shape == expected[name].shape, name
        assert np.array_equal(actual, expected[name]), f"{name} differs"


def digest(tape):
    """Hash of every number the tape holds, the plant's memoised midpoint motions included."""
    h = hashlib.sha256()
    h.update(tape.specific_force_platform.tobytes())
    h.update(tape.roll_pitch_rad.tobytes())
    for base in tape.base:
        motions = [base] + ([base._extrapolated[1]] if base._extrapolated is not None else [])
        for motion in motions:
            for name in BaseMotion.__slots__[:6]:
                h.update(getattr(motion, name).tobytes())
    return h.hexdigest()


@pytest.mark.parametrize("controller, platform, arm", [
    ("grv_frc_PD_s_acc", "sin_r0p2", "sine"),     # accelerometer gravity
    ("W-B_FULL_s_rp", "sea_all_2", "ssine"),       # clinometer gravity
    ("PA10_vel", "sin2_s20", "sine"),              # velocity mode
])
def test_a_run_on_the_tape_is_bit_identical_to_the_interleaved_lockstep_cycle(controller, platform, arm):
    config = ExperimentConfig(controller=controller, platform=platform, arm=arm, duration_s=0.6, seed=3)
    interleaved = run_interleaved(config)   # the platform side stepped in every cycle, as the graph does
    assert_same_run(run_in_process(config), {name: getattr(interleaved, name) for name in FIELDS})


def test_one_tape_shared_by_several_runs_gives_each_its_own_numbers_and_stays_unchanged():
    configs = [ExperimentConfig(controller=c, platform="sin_r2p0", arm=a, duration_s=0.5, seed=2)
               for c, a in (("grv_frc_PD_s_acc", "sine"), ("S-L_FULL_adap", "ssine"), ("PID", "sine"))]
    model = PA10Model()
    tape = platform_side(configs[0], model.params.offset_x)
    alone = [run_in_process(config, model) for config in configs]   # each on its own fresh tape
    before = None
    for config, expected in zip(configs + configs[:1], alone + alone[:1]):
        run = run_in_process(config, model, tape)
        assert_same_run(run, {name: getattr(expected, name) for name in FIELDS})
        if before is None:
            before = digest(tape)     # after the first run: its memoised midpoints are in the tape
        assert digest(tape) == before, "a run changed the shared tape"
    assert tape.base[5]._extrapolated is not None  # the plant's midpoint motion was computed once


def test_the_tape_is_read_only():
    tape = platform_side(ExperimentConfig(platform="sin_r0p2", duration_s=0.1, seed=1))
    with pytest.raises(ValueError, match="read-only"):
        tape.specific_force_platform[0, 0] = 1.0
    with pytest.raises(ValueError, match="read-only"):
        tape.roll_pitch_rad[0, 0] = 1.0
    base = tape.base[3]
    assert base.frozen
    with pytest.raises(ValueError, match="read-only"):
        base.position_base_in_world[0] = 1.0
    with pytest.raises(ValueError, match="read-only"):
        base.extrapolate(0.001).rotation_base_in_world[0, 0] = 1.0
    with pytest.raises(ValueError, match="read-only"):
        base.ff_acceleration[0] = 1.0


def test_a_tape_of_another_platform_or_length_is_refused():
    config = ExperimentConfig(platform="sin_r0p2", duration_s=0.2, seed=1)
    with pytest.raises(ExperimentError, match="does not belong"):
        run_in_process(config, tape=platform_side(ExperimentConfig(platform="sin_r2p0", duration_s=0.2, seed=1)))
    with pytest.raises(ExperimentError, match="does not belong"):
        run_in_process(config, tape=platform_side(ExperimentConfig(platform="sin_r0p2", duration_s=0.2, seed=2)))
    with pytest.raises(ExperimentError, match="does not belong"):
        run_in_process(config, tape=platform_side(config, offset_x=0.5))


def test_the_worker_keeps_a_bounded_cache_of_tapes(monkeypatch):
    monkeypatch.setattr(campaign, "TAPE_CACHE_SIZE", 2)
    monkeypatch.setattr(campaign, "_TAPES", type(campaign._TAPES)())
    a, b, c = (ExperimentConfig(platform=p, duration_s=0.05, seed=0) for p in ("zero", "sin_r2p0", "sin_r0p2"))
    tape_a = campaign.worker_tape(a, 0.1)
    assert campaign.worker_tape(ExperimentConfig(controller="PID", arm="ssine", platform="zero", duration_s=0.05),
                                0.1) is tape_a      # another controller and arm: the same platform side
    campaign.worker_tape(b, 0.1)
    campaign.worker_tape(a, 0.1)                     # a is now the most recently used
    campaign.worker_tape(c, 0.1)                     # evicts b
    assert len(campaign._TAPES) == 2
    assert campaign.worker_tape(a, 0.1) is tape_a
    assert [key[0] for key in campaign._TAPES] == ["sin_r0p2", "zero"]


def test_a_campaign_in_any_order_gives_the_rows_of_single_runs():
    configs = campaign.make_matrix(["PD", "grv_frc_PD_s_rp"], ["sin_r2p0", "zero"], ["sine"], 0.3, 1)
    per_run = campaign.run_campaign(configs, jobs=1, progress=False, per_run=True)
    batched = campaign.run_campaign(configs, jobs=1, progress=False)
    assert [o.config for o in per_run] == [o.config for o in batched] == configs
    for outcome, in_batch in zip(per_run, batched):
        single = campaign.analyze_run(run_in_process(outcome.config))
        # the per-run path bit for bit; batches to the contract of issue 11 (1e-9 relative)
        assert [(r.joint, r.wmise, r.wmcnr) for r in outcome.rows] == [(r.joint, r.wmise, r.wmcnr) for r in single]
        for row, wanted in zip(in_batch.rows, single):
            assert row.joint == wanted.joint
            assert row.wmise == pytest.approx(wanted.wmise, rel=1e-9) and row.wmcnr == pytest.approx(wanted.wmcnr, rel=1e-9)
