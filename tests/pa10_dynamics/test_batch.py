"""Batched rigid-body terms: the vectorised RNEA/CRBA and the Pinocchio batch equal PA10Model's."""
import numpy as np
import pytest

from pa10_dynamics import BaseMotion, DynamicsError, PA10Model, PA10Parameters
from pa10_dynamics.batch import BatchRigidBody, PinocchioBatchRigidBody

pytestmark = pytest.mark.parallel

NOMINAL = PA10Model()
PAYLOAD = PA10Model(PA10Parameters.default().with_overrides(payload_mass=4.0, payload_com=np.array([0.0, 0.02, 0.1]),
                                                            payload_inertia=0.01))
_DEFAULT = PA10Parameters.default()
HEAVY = PA10Model(_DEFAULT.with_overrides(masses=_DEFAULT.masses * 1.3, inertias_origin=_DEFAULT.inertias_origin * 1.3,
                                          motor_inertia=_DEFAULT.motor_inertia * 2))  # as PlantConfig's mass scale
MODELS = [NOMINAL, PAYLOAD, HEAVY, NOMINAL, PAYLOAD]


def states(n, seed):
    rng = np.random.default_rng(seed)
    q, qd = rng.uniform(-2.5, 2.5, (n, 6)), rng.uniform(-1.5, 1.5, (n, 6))
    bases = [BaseMotion.from_cuesim(rng.uniform(-0.3, 0.3, 6), rng.uniform(-1, 1, 6), rng.uniform(-4, 4, 6))
             for _ in range(n)]
    return q, qd, bases


def base_arrays(bases):
    return (np.array([b.rotation_base_in_world for b in bases]), np.array([b.ff_velocity for b in bases]),
            np.array([b.ff_acceleration for b in bases]))


@pytest.mark.parametrize("kind", [BatchRigidBody, PinocchioBatchRigidBody])
@pytest.mark.parametrize("moving", ["all", "none", "mixed"])
def test_batched_terms_equal_each_models_rigid_body_terms(kind, moving):
    q, qd, bases = states(len(MODELS), 1)
    batch = kind(MODELS)
    on_base = {"all": [True] * 5, "none": [False] * 5, "mixed": [True, False, False, True, False]}[moving]
    if moving == "none":
        bias, inertia = batch.terms(q, qd)
    else:  # the rows off the moving base take the fixed level base, whatever their base arrays
        bias, inertia = batch.terms(q, qd, *base_arrays(bases), moving=np.array(on_base))
    for i, model in enumerate(MODELS):
        expected_bias, expected_inertia = model.rigid_body_terms(q[i], qd[i], bases[i] if on_base[i] else None)
        if kind is PinocchioBatchRigidBody:  # the same Pinocchio calls
            assert np.array_equal(bias[i], expected_bias) and np.array_equal(inertia[i], expected_inertia)
        else:
            assert np.max(np.abs(bias[i] - expected_bias)) < 1e-12 * max(1.0, np.abs(expected_bias).max())
            assert np.max(np.abs(inertia[i] - expected_inertia)) < 1e-12 * max(1.0, np.abs(expected_inertia).max())


@pytest.mark.parametrize("kind", [BatchRigidBody, PinocchioBatchRigidBody])
def test_a_subset_of_rows_gives_those_rows_bit_for_bit(kind):
    q, qd, bases = states(len(MODELS), 2)
    rotation, velocity, acceleration = base_arrays(bases)
    batch = kind(MODELS)
    bias, inertia = batch.terms(q, qd, rotation, velocity, acceleration)
    rows = np.array([4, 1])
    sub_bias, sub_inertia = batch.terms(q[rows], qd[rows], rotation[rows], velocity[rows], acceleration[rows],
                                        rows=rows)
    assert np.array_equal(sub_bias, bias[rows]) and np.array_equal(sub_inertia, inertia[rows])


def test_models_with_ablated_terms_are_refused():
    with pytest.raises(DynamicsError, match="every"):
        BatchRigidBody([NOMINAL.with_terms(coriolis=False)])
    with pytest.raises(DynamicsError, match="every"):
        PinocchioBatchRigidBody([NOMINAL.with_terms(gravity=False)])
    with pytest.raises(DynamicsError, match="at least one"):
        BatchRigidBody([])
