"""Every law's numbers are those of the code before the laws became composed terms: the outputs of
tests/pa10_controllers/golden.py, recorded in data/golden_laws.npz, reproduced to 1e-12 (the
fixture was regenerated once, for the time-warp reference only; see golden.py)."""
from __future__ import annotations

import numpy as np
import pytest

import pa10_controllers as pc

from .golden import CONFIGS, FIXTURE, compute

pytestmark = pytest.mark.parallel


@pytest.fixture(scope="module")
def recorded() -> dict[str, np.ndarray]:
    with np.load(FIXTURE) as data:
        return {key: data[key] for key in data.files}


@pytest.fixture(scope="module")
def now() -> dict[str, np.ndarray]:
    return compute()


def test_the_fixture_covers_every_registered_law(recorded: dict[str, np.ndarray]) -> None:
    for config in CONFIGS:
        for name in pc.controller_names():
            assert f"{config}/{name}/torque" in recorded
    assert recorded["default/PID/saturated"].any()                      # the inputs saturate
    assert recorded["default/W-B_FULL_adap/updated"].any() and not recorded["default/W-B_FULL_adap/updated"].all()


def test_every_law_reproduces_the_recorded_outputs(recorded: dict[str, np.ndarray],
                                                     now: dict[str, np.ndarray]) -> None:
    assert sorted(now) == sorted(recorded)
    for key, expected in recorded.items():
        if expected.dtype == bool:
            np.testing.assert_array_equal(now[key], expected, err_msg=key)
        else:
            np.testing.assert_allclose(now[key], expected, rtol=1e-12, atol=1e-12, equal_nan=True, err_msg=key)
