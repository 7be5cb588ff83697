"""BatchPlant: row i is ArmPlant i stepped alone, whatever the rest of the batch and its position."""
from dataclasses import replace

import numpy as np
import pytest

from pa10_dynamics import BaseMotion, ModelTerms, PA10Model
from pa10_sim import ArmCommand, ArmPlant, PlantConfig, PlantError
from pa10_sim.batch import BaseMotionBatch, BatchPlant

pytestmark = pytest.mark.parallel

MODEL = PA10Model()
ROUGH = PA10Model(friction=MODEL.friction_table.scaled([1.3, 0.8, 1.1, 0.9, 1.2, 0.7]))  # per-joint table
NO_CORIOLIS = MODEL.with_terms(coriolis=False)  # an ablated model: its own rigid_body_terms
Q0 = np.array([0.1, 0.5, 0.8, 0.1, 0.5, 0.1])
BACKENDS = ("compiled", "pinocchio", "numpy")


def platform(k, amplitude=0.27):
    t = 0.002 * k
    return BaseMotion.from_roll_pitch(amplitude * np.sin(2.8 * t), 0.2 * np.sin(1.4 * t),
                                      2.8 * amplitude * np.cos(2.8 * t), 0.28 * np.cos(1.4 * t),
                                      -7.8 * amplitude * np.sin(2.8 * t), -0.39 * np.sin(1.4 * t))


# (model, config, velocity mode, moving base, seed, command scale): effects on and off,
# compliance on and off, torque and velocity rows, other friction tables and payloads, seeds,
# a run at its sub-step limit, a slow run held by stiction on the fixed base
RUNS = [
    (MODEL, PlantConfig.default(), False, True, 1, 5.0),
    (MODEL, PlantConfig.clean(), False, True, 2, 5.0),
    (MODEL, PlantConfig.default().without("compliance"), True, True, 3, 0.3),
    (ROUGH, replace(PlantConfig.default(), payload_mass=3.0, friction_scale=1.4), False, False, 4, 8.0),
    (MODEL, PlantConfig.default(), True, False, 5, 0.4),
    (MODEL, PlantConfig.clean(), False, False, 6, 0.5),  # stiction: slow, fixed base
    (MODEL, replace(PlantConfig.clean(), substep_tolerance=2e-5, substeps_max=8), False, True, 7, 20.0),
    (NO_CORIOLIS, PlantConfig.default().without("payload", "torque_noise"), False, True, 8, 5.0),
    (MODEL, replace(PlantConfig.default(), substep_tolerance=1e-2), False, True, 9, 30.0),  # retries, varying n
]


def make(runs):
    plants = []
    for model, config, _, _, seed, _ in runs:
        plant = ArmPlant(model, config, np.random.default_rng(seed))
        plant.reset(Q0)
        plants.append(plant)
    return plants


def inputs(runs, plants, k):
    """The k-th step's commands (from the reference plants' measurements) and bases."""
    commands, modes, bases = [], [], []
    for i, (model, _, velocity, moving, _, scale) in enumerate(runs):
        if velocity:
            commands.append(ArmCommand.velocity(scale * np.sin(0.03 * k + i) * np.ones(6)))
        else:
            commands.append(ArmCommand.torque(model.gravity(plants[i].measure().position)
                                              + scale * np.sin(0.05 * k + i)))
        modes.append(velocity)
        bases.append(platform(k) if moving else None)
    return commands, np.array(modes), bases


def rows_of(batch, i):
    m = batch.measure()
    return np.concatenate([m.position[i], m.velocity[i], m.effort[i], batch.motor_q[i], batch.motor_qd[i],
                           batch.link_q[i], batch.link_qd[i]])


def row_of(plant):
    m = plant.measure()
    return np.concatenate([m.position, m.velocity, m.effort, plant.position, plant.velocity,
                           plant.link_position, plant.link_velocity])


def scale_of(row):
    """1e-12 of each quantity's scale: rad, rad/s and the largest torque."""
    return np.concatenate([np.ones(6), np.ones(6), np.full(6, max(1.0, np.abs(row[12:18]).max())), np.ones(24)])


@pytest.mark.parametrize("backend", BACKENDS)
def test_each_row_equals_its_arm_plant_stepped_alone(backend):
    reference, batch = make(RUNS), BatchPlant(make(RUNS), rigid_body=backend)
    substeps_seen = set()
    for k in range(150):
        commands, modes, bases = inputs(RUNS, reference, k)
        for plant, command, base in zip(reference, commands, bases):
            plant.step(command, base)
        batch.step(np.array([c.value for c in commands]), modes, BaseMotionBatch.stack(bases))
        for i, plant in enumerate(reference):
            expected, got = row_of(plant), rows_of(batch, i)
            if backend == "compiled":  # ArmPlant's own terms, the very same operations: bit for bit
                assert np.array_equal(got, expected), (k, i)
            else:
                assert np.all(np.abs(got - expected) <= 1e-12 * scale_of(expected)), (k, i)
            assert np.array_equal(batch.stuck[i], plant.stuck)
        substeps_seen.add(int(batch.last_substeps[8]))
    for i, plant in enumerate(reference):
        assert batch.stats(i) == plant.stats
        assert batch.failed[i] is None
    stats = [p.stats for p in reference]
    # the batch held what it has to: stiction, a run at its sub-step limit beside runs at 2
    assert stats[5].stuck_substeps > 0 and np.all(batch.stuck[5])
    assert stats[6].substep_limit_hits > 0 and stats[6].last_substeps == 8
    assert len(substeps_seen) > 1  # run 8 retried (n doubled) on some steps and not on others


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_run_alone_and_at_two_positions_of_a_batch_gives_identical_rows(backend):
    run = RUNS[0]
    others = RUNS[1:6]
    layouts = [[run], [run] + others, others[:3] + [run] + others[3:]]
    positions = [0, 0, 3]
    batches = [BatchPlant(make(layout), rigid_body=backend) for layout in layouts]
    for k in range(60):
        for layout, batch in zip(layouts, batches):
            commands = np.array([np.sin(0.05 * k + j) + MODEL.gravity(Q0) for j in range(len(layout))])
            commands[positions[batches.index(batch)]] = MODEL.gravity(Q0) + 5.0 * np.sin(0.05 * k)
            batch.step(commands, np.array([r[2] for r in layout]),
                       BaseMotionBatch.stack([platform(k) if r[3] else None for r in layout]))
        rows = [rows_of(batch, p) for batch, p in zip(batches, positions)]
        assert np.array_equal(rows[0], rows[1]) and np.array_equal(rows[0], rows[2]), k


def test_a_failed_run_is_reported_with_its_reason_and_the_others_go_on():
    runs = RUNS[:4]
    reference, batch = make(runs), BatchPlant(make(runs))
    steps_before_failing = 10
    for k in range(40):
        commands, modes, bases = inputs(runs, reference, k)
        values = np.array([c.value for c in commands])
        stacked = BaseMotionBatch.stack(bases)
        base = BaseMotionBatch(stacked.rotation, stacked.position, stacked.linear_velocity,  # from arrays
                               stacked.angular_velocity, stacked.linear_acceleration,
                               stacked.angular_acceleration, stacked.moving)
        if k == steps_before_failing:
            values[1] = np.nan  # a law error: a NaN command
            base.angular_acceleration[3] = np.inf  # an unstable platform row (row 3 is on the fixed base)
            base.moving[3] = True
            base.linear_acceleration[0] = 1e300  # finite, but the rigid-body terms overflow
        batch.step(values, modes, base)
        reference[2].step(commands[2], bases[2])
        expected = row_of(reference[2])
        assert np.all(np.abs(rows_of(batch, 2) - expected) <= 1e-12 * scale_of(expected))
    assert batch.failed[0] is not None and "not finite" in batch.failed[0]
    assert batch.failed[1] is not None and "torque command must be finite" in batch.failed[1]
    assert batch.failed[3] is not None and "base motion must be finite" in batch.failed[3]
    assert batch.failed[2] is None
    assert list(batch.failed_mask) == [True, True, False, True]
    assert batch.stats(1).steps == steps_before_failing and batch.stats(2).steps == 40  # not stepped again


def test_inactive_rows_are_not_stepped_and_draw_no_noise():
    runs = RUNS[:2]
    reference, batch = make(runs), BatchPlant(make(runs))
    for k in range(30):
        commands, modes, bases = inputs(runs, reference, k)
        active = np.array([True, k % 3 != 0])
        for i in np.flatnonzero(active):
            reference[i].step(commands[i], bases[i])
        batch.step(np.array([c.value for c in commands]), modes, BaseMotionBatch.stack(bases), active=active)
        for i in range(2):
            assert np.array_equal(rows_of(batch, i), row_of(reference[i]))
    assert batch.stats(1).steps == 20


def test_a_batch_takes_plants_mid_run_and_write_back_lets_them_go_on_as_if_stepped_alone():
    runs = RUNS[:5]
    reference, stepped = make(runs), make(runs)
    for k in range(5):  # stepped alone first: the batch starts from their state
        commands, _, bases = inputs(runs, reference, k)
        for a, b, command, base in zip(reference, stepped, commands, bases):
            a.step(command, base)
            b.step(command, base)
    batch = BatchPlant(stepped)
    for k in range(5, 75):  # past one block of noise draws (64 steps)
        commands, modes, bases = inputs(runs, reference, k)
        for plant, command, base in zip(reference, commands, bases):
            plant.step(command, base)
        batch.step(np.array([c.value for c in commands]), modes, BaseMotionBatch.stack(bases))
    batch.write_back()
    for k in range(75, 95):
        commands, _, bases = inputs(runs, reference, k)
        for a, b, command, base in zip(reference, stepped, commands, bases):
            a.step(command, base)
            b.step(command, base)
            assert np.array_equal(row_of(a), row_of(b)) and a.stats == b.stats


def test_extrapolated_array_batch_equals_each_base_motion_extrapolated():
    motions = [platform(k, 0.1 * k) for k in range(1, 5)] + [BaseMotion.fixed()]
    arrays = BaseMotionBatch(np.array([m.rotation_base_in_world for m in motions]),
                             np.array([m.position_base_in_world for m in motions]),
                             np.array([m.linear_velocity_base_in_world for m in motions]),
                             np.array([m.angular_velocity_base_in_world for m in motions]),
                             np.array([m.linear_acceleration_base_in_world for m in motions]),
                             np.array([m.angular_acceleration_base_in_world for m in motions]),
                             moving=[True] * 4 + [False])
    stacked = BaseMotionBatch.stack(motions)
    assert list(stacked.moving) == [True] * 4 + [False]  # a fixed motion takes the fixed-base path
    for batch in (arrays.extrapolate(0.001), stacked.extrapolate(0.001)):
        for i, motion in enumerate(motions[:4]):
            later = motion.extrapolate(0.001)
            assert np.allclose(batch.rotation[i], later.rotation_base_in_world, rtol=0, atol=1e-15)
            assert np.allclose(batch.ff_velocity[i], later.ff_velocity, rtol=0, atol=1e-15)
            assert np.allclose(batch.ff_acceleration[i], later.ff_acceleration, rtol=0, atol=1e-14)
            assert np.allclose(batch.ff_configuration[i], later.ff_configuration, rtol=0, atol=1e-15)
        assert batch.motion(4) is None and np.array_equal(batch.ff_acceleration[4], np.zeros(6))


def test_a_gathered_batch_is_the_stack_of_its_rows():
    """gather(motions, index) (the lab's cycle) is stack([motions[k] for k in index]), row for row."""
    motions = [platform(1, 0.1), None, platform(2, 0.3), BaseMotion.fixed()]
    index = np.array([2, 0, 0, 1, 3, 2, 2])
    gathered = BaseMotionBatch.gather(motions, index)
    stacked = BaseMotionBatch.stack([motions[k] for k in index.tolist()])
    assert list(gathered.moving) == list(stacked.moving) == [True, True, True, False, False, True, True]
    for name in ("rotation", "position", "ff_velocity", "ff_acceleration"):
        assert np.array_equal(getattr(gathered, name), getattr(stacked, name)), name
    later, stacked_later = gathered.extrapolate(0.001), stacked.extrapolate(0.001)
    assert np.array_equal(later.ff_acceleration, stacked_later.ff_acceleration)
    assert gathered.motion(0) is motions[2] and gathered.motion(3) is None
    with pytest.raises(PlantError, match="index out of range 0..3"):
        BaseMotionBatch.gather(motions, np.array([0, 4]))
    with pytest.raises(PlantError, match="non-empty 1-D integer array"):
        BaseMotionBatch.gather(motions, np.array([0.5]))
    with pytest.raises(PlantError, match="motion 1 must be a BaseMotion or None"):
        BaseMotionBatch.gather([motions[0], "sea"], np.array([0, 1]))  # type: ignore[list-item]


def test_bad_batches_and_inputs_are_refused_with_one_clear_error():
    plants = make(RUNS[:2])
    with pytest.raises(PlantError, match="own numpy Generator"):
        shared = ArmPlant(MODEL, PlantConfig.clean(), plants[0]._rng)
        BatchPlant([plants[0], shared])
    with pytest.raises(PlantError, match="at least one"):
        BatchPlant([])
    with pytest.raises(PlantError, match="rigid_body"):
        BatchPlant(plants, rigid_body="fortran")
    batch = BatchPlant(plants)
    with pytest.raises(PlantError, match=r"command must be \(2, 6\)"):
        batch.step(np.zeros((3, 6)))
    with pytest.raises(PlantError, match="velocity_mode"):
        batch.step(np.zeros((2, 6)), np.array([True, False, True]))
    with pytest.raises(PlantError, match="dt"):
        batch.step(np.zeros((2, 6)), dt=0.0)
    with pytest.raises(PlantError, match="BaseMotionBatch of 2 rows"):
        batch.step(np.zeros((2, 6)), base=BaseMotionBatch.fixed(3))
    assert batch.stats(0).steps == 0  # nothing was stepped


def test_ablated_models_and_full_models_share_a_batch():
    assert not NO_CORIOLIS.terms.is_full and ModelTerms().is_full  # RUNS[7] takes its own terms
