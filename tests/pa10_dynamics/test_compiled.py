"""pa10_dynamics.compiled: the per-row kernels equal the model's own calls."""
import numpy as np

from pa10_dynamics import PA10Model
from pa10_dynamics.compiled import chain_arrays, gravity_matrix_rows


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
