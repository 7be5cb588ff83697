"""pa10_dynamics.compiled: the per-row kernels equal the model's own calls."""
import numpy as np
import pytest

from pa10_dynamics import PA10Model
from pa10_dynamics.compiled import chain_arrays, gravity_matrix_rows

pytestmark = pytest.mark.parallel


def test_gravity_matrix_rows_equal_the_models_gravity_matrix_per_row():
    model = PA10Model()
    chain = chain_arrays(model.pin_model)
    q = np.random.default_rng(4).uniform(-3.0, 3.0, (50, 6))
    out = np.full((50, 6, 3), np.nan)
    gravity_matrix_rows(q, *chain, out)
    want = np.array([model.gravity_matrix(x) for x in q])
    np.testing.assert_allclose(out, want, rtol=0, atol=1e-12 * np.abs(want).max())
    # and each row is the same computed alone (no state carried from row to row)
    alone = np.empty((1, 6, 3))
    gravity_matrix_rows(q[7:8].copy(), *chain, alone)
    assert (alone[0] == out[7]).all()


def test_compiled_rigid_body_terms_equal_pinocchios_on_fixed_and_moving_bases():
    from pa10_dynamics import BaseMotion, PA10Parameters
    from pa10_dynamics.batch import CompiledBatchRigidBody
    # another arm in the same batch: its own parameters
    heavy = PA10Model(params=PA10Parameters.default().with_overrides(
        payload_mass=3.0, payload_com=np.array([0.0, 0.02, 0.1]), payload_inertia=0.01))
    models = [PA10Model(), heavy]
    batch = CompiledBatchRigidBody(models)
    rng = np.random.default_rng(8)
    n = 24
    q, qd = rng.uniform(-3.0, 3.0, (n, 6)), rng.uniform(-2.0, 2.0, (n, 6))
    bases = [BaseMotion.from_roll_pitch(*rng.uniform(-0.5, 0.5, 6)) for _ in range(n)]
    moving = np.arange(n) % 3 != 0
    rows = np.arange(n) % 2
    bias, inertia = batch.terms(q, qd, np.array([b.rotation_base_in_world for b in bases]),
                                np.array([b.ff_velocity for b in bases]), np.array([b.ff_acceleration for b in bases]),
                                rows=rows, moving=moving)
    fixed_bias, fixed_inertia = batch.terms(q, qd, rows=rows)
    for i in range(n):
        model = models[rows[i]]
        want_bias, want_inertia = model.rigid_body_terms(q[i], qd[i], bases[i] if moving[i] else None)
        np.testing.assert_allclose(bias[i], want_bias, rtol=0, atol=1e-12 * max(1.0, np.abs(want_bias).max()))
        np.testing.assert_allclose(inertia[i], want_inertia, rtol=0, atol=1e-12 * np.abs(want_inertia).max())
        level_bias, level_inertia = model.rigid_body_terms(q[i], qd[i])
        np.testing.assert_allclose(fixed_bias[i], level_bias, rtol=0, atol=1e-12 * max(1.0, np.abs(level_bias).max()))
        assert (fixed_inertia[i] == inertia[i]).all()  # the inertia does not depend on the base
        assert (inertia[i] == inertia[i].T).all()
    # the payload is felt: the two arms' terms differ at the same state
    one = CompiledBatchRigidBody([heavy]).terms(q[:1], qd[:1])[0]
    assert np.abs(one - CompiledBatchRigidBody([models[0]]).terms(q[:1], qd[:1])[0]).max() > 1e-3


def test_compiled_rigid_body_refuses_ablated_models():
    import pytest

    from pa10_dynamics import DynamicsError
    from pa10_dynamics.batch import CompiledBatchRigidBody
    with pytest.raises(DynamicsError, match="every term on"):
        CompiledBatchRigidBody([PA10Model().with_terms(coriolis=False)])


def test_inverse_dynamics_rows_equal_pinocchios_rnea_with_and_without_gravity():
    import pinocchio as pin

    from pa10_dynamics.compiled import arm_arrays, inverse_dynamics_rows
    model = PA10Model()
    arm = arm_arrays(model.pin_model, model.params.gravity)
    rng = np.random.default_rng(21)
    q, qd, qdd = rng.uniform(-3.0, 3.0, (40, 6)), rng.uniform(-2.0, 2.0, (40, 6)), rng.uniform(-9.0, 9.0, (40, 6))
    out = np.full((40, 6), np.nan)
    inverse_dynamics_rows(q, qd, qdd, arm, float(model.params.gravity), out)
    want = np.array([model.inverse_dynamics(*row) for row in zip(q, qd, qdd)])   # eq. 3.9, the armature in
    np.testing.assert_allclose(out, want, rtol=0, atol=1e-12 * np.abs(want).max())
    weightless = pin.Model(model.pin_model)
    weightless.gravity = pin.Motion.Zero()
    data = weightless.createData()
    inverse_dynamics_rows(q, qd, qdd, arm, 0.0, out)
    want = np.array([pin.rnea(weightless, data, *row) for row in zip(q, qd, qdd)])
    np.testing.assert_allclose(out, want, rtol=0, atol=1e-12 * np.abs(want).max())
