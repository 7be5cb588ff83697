"""substeps.integrate, the plant's one integrator (ArmPlant with N = 1, BatchPlant with N): its
linear solve, its singular path, its rows' independence and its uncompiled twin."""
import dataclasses
import os
import subprocess
import sys
from types import SimpleNamespace

import numpy as np
import pytest

from pa10_sim import ArmPlant, PlantError, load_plant, substeps
from pa10_sim.batch import BatchPlant
from pa10_sim.substeps import STATUS_SINGULAR, SubstepCounters, integrate

pytestmark = pytest.mark.parallel

CONFIG = load_plant("default")
Q0 = np.array([0.3, 0.6, 0.9, -0.4, 0.7, 0.2])


def one_row(plant: ArmPlant, **changes):
    constants = dataclasses.replace(plant.substep_constants, **changes).as_tuple()
    state = tuple(x.copy() for x in plant._state)
    return constants, state, plant._substeps.copy()


def test_the_solve_is_the_linear_solve_with_stuck_joints_held():
    rng = np.random.default_rng(5)
    for trial in range(200):
        a = rng.standard_normal((6, 6))
        inertia = a @ a.T + 0.1 * np.eye(6)
        added = np.abs(rng.standard_normal(6)) * (trial % 2)
        stuck = rng.random(6) < 0.3
        rhs = np.where(stuck, 0.0, rng.standard_normal(6))
        matrix = inertia + np.diag(added)
        matrix[stuck, :] = 0.0
        matrix[:, stuck] = 0.0
        matrix[stuck, stuck] = 1.0
        out, lu, pivots = np.empty(6), np.empty((6, 6)), np.zeros(6, dtype=np.int64)
        key_added, key_stuck = np.full(6, np.nan), np.zeros(6, dtype=bool)
        assert substeps._solve(inertia, added, stuck, rhs, out, lu, pivots, key_added, key_stuck)
        np.testing.assert_allclose(out, np.linalg.solve(matrix, rhs), rtol=1e-9, atol=1e-12)
        assert (out[stuck] == 0.0).all()
        # the factors are kept for the same key: a second right-hand side reuses them
        lu_before = lu.copy()
        rhs2 = np.where(stuck, 0.0, rng.standard_normal(6))
        assert substeps._solve(inertia, added, stuck, rhs2, out, lu, pivots, key_added, key_stuck)
        assert (lu == lu_before).all()
        np.testing.assert_allclose(out, np.linalg.solve(matrix, rhs2), rtol=1e-9, atol=1e-12)


def test_a_singular_inertia_is_reported_and_leaves_the_state_at_the_step_start():
    plant = ArmPlant(config=CONFIG.without("compliance"), rng=np.random.default_rng(0))
    plant.reset(Q0)
    constants, state, first = one_row(plant, friction_on=np.array([False]))  # no implicit friction on the diagonal
    before = tuple(x.copy() for x in state)
    counters = SubstepCounters.zeros(1)
    status = integrate(np.array([0]), np.array([False]), np.ones((1, 6)), np.zeros((1, 6)), np.zeros((1, 6)),
                       np.zeros((1, 6, 6)), 0.002, state, first, constants, counters)
    assert status.tolist() == [STATUS_SINGULAR]
    for got, want in zip(state, before):
        assert (got == want).all()


@pytest.mark.parametrize("path", ["compiled", "ablated model"])
def test_the_arm_plant_refuses_a_step_on_a_singular_inertia(monkeypatch, path):
    plant = ArmPlant(config=CONFIG.without("compliance"), rng=np.random.default_rng(0))
    plant.reset(Q0)
    plant._constants = one_row(plant, friction_on=np.array([False]))[0]
    if path == "compiled":  # an arm without mass, inertia or armature: a zero inertia matrix
        placement_r, placement_p, masses, levers, inertias, armature, gravity = plant._rigid_body.arrays
        arm = (placement_r, placement_p, np.zeros_like(masses), levers, np.zeros_like(inertias),
               np.zeros_like(armature), gravity)
        monkeypatch.setattr(plant, "_rigid_body", SimpleNamespace(arrays=arm))
    else:
        monkeypatch.setattr(plant, "_rigid_body", None)
        monkeypatch.setattr(plant, "_rigid_body_terms", lambda base, dt: (np.zeros((1, 6)), np.zeros((1, 6, 6))))
    before = plant.position
    with pytest.raises(PlantError, match="singular inertia"):
        plant.step(np.ones(6))
    assert (plant.position == before).all() and plant.stats.steps == 0


def test_a_singular_row_fails_alone_in_a_batch(monkeypatch):
    rigid = CONFIG.without("compliance")

    def batch_of(seeds):
        plants = [ArmPlant(config=rigid, rng=np.random.default_rng(i)) for i in seeds]
        for p in plants:
            p.reset(Q0)
        return BatchPlant(plants)
    batch, alone = batch_of([0, 1, 2]), batch_of([2])
    real = batch._rigid_body_terms

    def one_singular(rows, midpoint, v, base):
        bias, inertia, ok = real(rows, midpoint, v, base)
        inertia[rows == 1] = 0.0
        return bias, inertia, ok
    monkeypatch.setattr(batch, "_rigid_body_terms", one_singular)
    batch._constants[1][1] = False  # run 1 without implicit friction on its diagonal
    command = np.tile(alone.plants[0].true_model.gravity(Q0), (3, 1))
    batch.step(command)
    alone.step(command[2:])
    assert batch.failed_mask.tolist() == [False, True, False]
    assert batch.failed[1] == "singular inertia at the step's configuration"
    assert (batch.position[2] == alone.position[0]).all()  # the others went on, as if alone
    assert (batch.position[1] == Q0).all()  # the failed run stays where the step started


def test_rows_are_independent_of_the_batch_and_their_place_in_it():
    configs = [CONFIG, CONFIG.without("compliance"), CONFIG.without("torque_noise")]
    def run(order):
        plants = [ArmPlant(config=configs[i], rng=np.random.default_rng(10 + i)) for i in order]
        for p in plants:
            p.reset(Q0)
        batch = BatchPlant(plants)
        rng = np.random.default_rng(1)
        for _ in range(30):
            command = np.array([p.true_model.gravity(Q0) for p in plants]) + 3.0 * rng.standard_normal((1, 6))
            batch.step(command)
        return {i: batch.position[k] for k, i in enumerate(order)}
    a, b = run([0, 1, 2]), run([2, 0, 1])
    for i in range(3):
        assert (a[i] == b[i]).all()


@pytest.mark.timeout(600)
def test_the_uncompiled_functions_give_the_compiled_numbers():
    script = (
        "import numpy as np\n"
        "from pa10_sim import ArmPlant, load_plant\n"
        "from pa10_dynamics import BaseMotion\n"
        "p = ArmPlant(config=load_plant('default'), rng=np.random.default_rng(3))\n"
        "p.reset(np.array([0.3, 0.6, 0.9, -0.4, 0.7, 0.2]))\n"
        "base = BaseMotion.from_roll_pitch(0.1, -0.2, 0.4, 0.3, -1.5, 2.0)\n"
        "for k in range(20):\n"
        "    p.step(p.true_model.gravity(p.position) + np.sin(k + np.arange(6)), base)\n"
        "print(repr(np.concatenate((p.position, p.velocity, p.link_position, p.applied_torque)).tolist()))\n")
    out = {}
    for jit in ("0", "1"):
        env = dict(os.environ, PA10_NO_JIT="1" if jit == "0" else "0")
        done = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True, timeout=500)
        assert done.returncode == 0, done.stderr
        out[jit] = np.array(eval(done.stdout))
    np.testing.assert_allclose(out["0"], out["1"], rtol=1e-12, atol=1e-12)
    assert np.abs(out["1"][6:12]).max() > 1e-3  # a moving arm, not a still one


@pytest.mark.parametrize("path", ["compiled", "ablated model"])
def test_the_arm_plant_refuses_non_finite_rigid_body_terms_and_keeps_its_state(monkeypatch, path):
    plant = ArmPlant(config=CONFIG, rng=np.random.default_rng(0))
    plant.reset(Q0)
    plant.step(plant.true_model.gravity(Q0))
    before = (plant.position, plant.velocity, plant.link_position, plant.stats.steps)
    if path == "compiled":  # gravity NaN: every term with it
        *arm, gravity = plant._rigid_body.arrays
        monkeypatch.setattr(plant, "_rigid_body", SimpleNamespace(arrays=(*arm, np.full_like(gravity, np.nan))))
    else:
        def poisoned(q, qd, base):
            bias, inertia = np.zeros(6), np.eye(6)
            bias[2] = np.nan
            return bias, inertia
        monkeypatch.setattr(plant, "_rigid_body", None)
        monkeypatch.setattr(plant.true_model, "rigid_body_terms", poisoned)
    with pytest.raises(PlantError, match="rigid-body terms not finite"):
        plant.step(np.zeros(6))
    after = (plant.position, plant.velocity, plant.link_position, plant.stats.steps)
    for got, want in zip(after[:3], before[:3]):
        assert (got == want).all()
    assert after[3] == before[3]
