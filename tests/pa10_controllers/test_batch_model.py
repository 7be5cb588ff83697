"""ModelRows: the law-side model terms on (N, 6) rows equal PA10Model's per state (1e-12), on
the vectorised path (many rows) and the per-row one (a few rows), for the full model and one with
terms switched off."""
from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from pa10_controllers import ControllerError
from pa10_controllers.batch_model import ModelRows

TOL = 1e-12


def states(n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return rng.uniform(-3.0, 3.0, (n, 6)), rng.uniform(-2.0, 2.0, (n, 6)), rng.uniform(-5.0, 5.0, (n, 6))


@pytest.mark.parametrize("n", [1, 4, 64])
def test_every_term_equals_the_model_row_by_row(model: Any, n: int) -> None:
    rows = ModelRows(model)
    q, v, a = states(n, seed=n)
    np.testing.assert_allclose(rows.gravity_matrix(q), [model.gravity_matrix(x) for x in q], rtol=TOL, atol=TOL)
    np.testing.assert_allclose(rows.inverse_dynamics(q, v, a), [model.inverse_dynamics(*x) for x in zip(q, v, a)],
                               rtol=TOL, atol=TOL)
    np.testing.assert_allclose(rows.inverse_dynamics(q, np.zeros(6), a),
                               [model.inverse_dynamics(x, np.zeros(6), y) for x, y in zip(q, a)], rtol=TOL, atol=TOL)
    np.testing.assert_allclose(rows.coriolis_times(q, v, a),
                               [model.coriolis_matrix(x, y) @ z for x, y, z in zip(q, v, a)], rtol=TOL, atol=TOL)
    assert rows.friction(v).tolist() == [model.friction(x).tolist() for x in v]      # the same operations
    g = np.random.default_rng(1).normal(size=(n, 3))
    G = rows.gravity_matrix(q)
    np.testing.assert_allclose(rows.matvec(G, g), [x @ y for x, y in zip(G, g)], rtol=TOL, atol=TOL)
    np.testing.assert_allclose(rows.matvec(G, g[0]), [x @ g[0] for x in G], rtol=TOL, atol=TOL)


def test_a_model_with_terms_off_runs_its_own_calls(model: Any) -> None:
    reduced = model.with_terms(coriolis=False, friction=False)
    rows = ModelRows(reduced)
    q, v, a = states(20, seed=3)
    np.testing.assert_allclose(rows.inverse_dynamics(q, v, a), [reduced.inverse_dynamics(*x) for x in zip(q, v, a)],
                               rtol=TOL, atol=TOL)
    assert rows.friction(v).tolist() == np.zeros((20, 6)).tolist()


def test_rows_of_the_wrong_shape_are_refused(model: Any) -> None:
    with pytest.raises(ControllerError, match=r"q: expected \(N, 6\)"):
        ModelRows(model).gravity_matrix(np.zeros(6))
