"""The batched lab cycle (pa10_lab.batch): N runs stepped together give each run's own numbers."""
import dataclasses

import numpy as np
import pytest

from pa10_dynamics import PA10Model
from pa10_lab.batch import (
    DEFAULT_ENGINE,
    REFERENCE,
    BatchFailure,
    batch_bytes,
    iter_batch,
    run_batch,
)
from pa10_lab.batch_reference import ReferenceBatchControlLoop
from pa10_lab.lab import ExperimentConfig, ExperimentError, platform_side, run_in_process
from pa10_metrics.run import analyze_run

pytestmark = pytest.mark.parallel

ENGINES = [REFERENCE] if DEFAULT_ENGINE is REFERENCE else [REFERENCE, DEFAULT_ENGINE]
# different controllers (torque, velocity mode, accelerometer, clinometer, adaptive), platforms,
# arms, seeds, plant effects and durations in one batch
MIXED = [
    ExperimentConfig(controller="PD", platform="zero", arm="sine", duration_s=0.3, seed=1),
    ExperimentConfig(controller="grv_frc_PD_s_acc", platform="sin_r0p2", arm="ssine", duration_s=0.5, seed=2),
    ExperimentConfig(controller="PA10_vel", platform="sea_all_2", arm="sine", duration_s=0.4, seed=3, plant_effects=()),
    ExperimentConfig(controller="W-B_FULL_s_rp", platform="sin_r0p2", arm="sine", duration_s=0.5, seed=2,
                     plant_effects=("compliance", "torque_noise")),
    ExperimentConfig(controller="S-L_FULL_adap", platform="sin2_s20", arm="ssine", duration_s=0.5, seed=0),
]
STATE = ("position", "velocity", "applied_torque")
OTHER = ("reference_position", "reference_velocity", "command_torque", "gravity_estimate", "imu_acceleration",
         "reference_stamp_s", "state_stamp_s")


@pytest.fixture(scope="module")
def model():
    return PA10Model()


@pytest.fixture(scope="module")
def alone(model):
    return {config.name: run_in_process(config, model) for config in MIXED}


def assert_equal_run(run, expected):
    """Positions and every other array to 1e-12, the metrics to 1e-9 relative (issue 11)."""
    for name in STATE + OTHER:
        actual, wanted = getattr(run, name), getattr(expected, name)
        assert actual.shape == wanted.shape, name
        np.testing.assert_allclose(actual, wanted, rtol=0.0, atol=1e-12, err_msg=name)
    assert (run.command_velocity is None) == (expected.command_velocity is None)
    if run.command_velocity is not None:
        np.testing.assert_allclose(run.command_velocity, expected.command_velocity, rtol=0.0, atol=1e-12)
    for row, wanted in zip(analyze_run(run), analyze_run(expected)):
        assert row.wmise == pytest.approx(wanted.wmise, rel=1e-9)
        assert row.wmcnr == pytest.approx(wanted.wmcnr, rel=1e-9)


@pytest.mark.parametrize("engine", ENGINES, ids=lambda e: e.name)
def test_every_run_of_a_mixed_batch_equals_the_run_alone(model, alone, engine):
    runs = run_batch(MIXED, model, engine=engine)
    for config, run in zip(MIXED, runs):
        assert not isinstance(run, BatchFailure), run
        assert run.name == config.name
        assert_equal_run(run, alone[config.name])


def test_the_reference_engine_is_bit_identical_to_the_run_alone(model, alone):
    for config, run in zip(MIXED, run_batch(MIXED, model, engine=REFERENCE)):
        for name in STATE + OTHER:
            assert np.array_equal(getattr(run, name), getattr(alone[config.name], name)), name


@pytest.mark.parametrize("engine", ENGINES, ids=lambda e: e.name)
def test_a_runs_numbers_do_not_depend_on_its_batch_or_its_position_in_it(model, alone, engine):
    probe = MIXED[1]
    others = [ExperimentConfig(controller=c, platform="sin_r0p2", arm="ssine", duration_s=0.5, seed=s)
              for c, s in (("PID", 2), ("grv_frc_PD_s_acc", 5), ("grv_frc_sat_sl_s_rp", 2))]
    for batch in ([probe], others[:1] + [probe] + others[1:], [*others, probe], [MIXED[3], probe, MIXED[0]]):
        runs = run_batch(batch, model, engine=engine)
        assert_equal_run(runs[batch.index(probe)], alone[probe.name])


def test_runs_come_back_as_they_finish_each_once(model):
    durations = [0.3, 0.1, 0.2]
    configs = [dataclasses.replace(MIXED[0], duration_s=d, name=f"d{d}") for d in durations]
    order = [index for index, _ in iter_batch(configs, model)]
    assert order == [1, 2, 0]


def test_shared_tapes_are_used_and_a_foreign_tape_is_refused(model, alone):
    config = MIXED[1]
    tape = platform_side(config, model.params.offset_x)
    twin = dataclasses.replace(config, controller="PID", name="")
    runs = run_batch([config, twin], model, [tape, tape])
    assert_equal_run(runs[0], alone[config.name])
    with pytest.raises(ExperimentError, match="does not belong to"):
        run_batch([MIXED[0]], model, [tape])


class _LawBreaksAt(ReferenceBatchControlLoop):
    """A controller loop whose law raises (not a ValueError: the loop cannot turn it into its
    safe command) for the W-B_FULL_s_rp run from 0.2 s on."""

    def __init__(self, settings, model, log=None):
        super().__init__(settings, model, log)
        self.broken = [s.controller == "W-B_FULL_s_rp" for s in settings]

    def step(self, stamp_ns, q, qd, tau, specific_force, roll_pitch, active=None):
        if stamp_ns >= 200_000_000 and any(b and (active is None or a) for b, a in
                                           zip(self.broken, active if active is not None else self.broken)):
            raise ZeroDivisionError("the law divided by zero")
        return super().step(stamp_ns, q, qd, tau, specific_force, roll_pitch, active)


def test_a_run_whose_law_raises_fails_with_its_reason_and_the_others_finish(model, alone):
    engine = dataclasses.replace(REFERENCE, name="broken law", control=_LawBreaksAt)
    runs = run_batch(MIXED, model, engine=engine)
    failed = [run for run in runs if isinstance(run, BatchFailure)]
    assert [f.config.controller for f in failed] == ["W-B_FULL_s_rp"]
    assert failed[0].reason == "ZeroDivisionError: the law divided by zero" and failed[0].cycle == 100
    for config, run in zip(MIXED, runs):
        if not isinstance(run, BatchFailure):
            assert_equal_run(run, alone[config.name])


def test_a_run_whose_state_turns_non_finite_fails_and_the_others_finish(model, alone, monkeypatch):
    from pa10_lab import batch

    original = batch.arm_plant

    def plant_that_blows_up(config, model):
        plant = original(config, model)
        if config.controller == "PID":
            step = plant.step

            def step_to_nan(command, base=None, dt=0.002):
                m = step(command, base, dt)
                if plant.stats.steps >= 30:
                    m.velocity[2] = np.inf
                return m
            plant.step = step_to_nan
        return plant

    monkeypatch.setattr(batch, "arm_plant", plant_that_blows_up)
    configs = [MIXED[0], dataclasses.replace(MIXED[0], controller="PID", name=""), MIXED[2]]
    runs = run_batch(configs, model, engine=REFERENCE)
    assert isinstance(runs[1], BatchFailure)
    assert runs[1].reason == "non-finite arm state at t = 0.060 s (cycle 30)" and runs[1].cycle == 30
    assert_equal_run(runs[0], alone[MIXED[0].name])
    assert_equal_run(runs[2], alone[MIXED[2].name])


def test_a_batch_over_the_memory_limit_is_refused_up_front_with_the_number(model):
    configs = [dataclasses.replace(MIXED[0], duration_s=20.0, seed=s) for s in range(100)]
    need = batch_bytes(configs)
    assert 300 * 2**20 < need < 1000 * 2**20        # ~7 MB per 20 s run
    with pytest.raises(ExperimentError, match=rf"100 runs of up to 10001 cycles needs about {need / 2**20:.0f} MiB"):
        run_batch(configs, model, memory_limit_bytes=256 * 2**20)


def test_a_run_the_plant_cannot_step_fails_with_the_plants_reason_and_the_others_finish(model, alone, monkeypatch):
    from pa10_lab import batch
    from pa10_sim import PlantError

    original = batch.arm_plant

    def plant_that_raises(config, model):
        plant = original(config, model)
        if config.controller == "PID":
            step = plant.step

            def singular(command, base=None, dt=0.002):
                if plant.stats.steps >= 10:
                    raise PlantError("singular inertia at the step's configuration (dgesv info 3)")
                return step(command, base, dt)
            plant.step = singular
        return plant

    monkeypatch.setattr(batch, "arm_plant", plant_that_raises)
    configs = [MIXED[0], dataclasses.replace(MIXED[0], controller="PID", name=""), MIXED[2]]
    runs = run_batch(configs, model, engine=REFERENCE)
    assert isinstance(runs[1], BatchFailure) and runs[1].cycle == 10
    assert runs[1].reason == "plant at t = 0.020 s: singular inertia at the step's configuration (dgesv info 3)"
    assert_equal_run(runs[0], alone[MIXED[0].name])
    assert_equal_run(runs[2], alone[MIXED[2].name])
