"""Every law tracks the sine trajectory in closed loop on the thesis model (level fixed base),
and the ordering of chapter 5 shows: no gravity model, large S2 error; gravity, smaller."""
import numpy as np
import pytest

import pa10_controllers as pc

pytestmark = pytest.mark.parallel

LEVEL_SENSORS = {"specific_force": np.array([0.0, 0.0, 9.81]), "roll_pitch": np.zeros(2)}


def angle_wmise(q, q_ref):
    """Eq. 5.22 (reading of the reference sheet): mean squared error over mean squared reference."""
    return ((q_ref - q) ** 2).mean(axis=0) / (q_ref ** 2).mean(axis=0)


@pytest.fixture(scope="module")
def runs(model, simulate):
    traj = pc.make_trajectory("sine")
    results = {}
    for name in pc.controller_names():
        law = pc.make_controller(name, model, traj)
        times, q, _, saturated = simulate(law, model, np.zeros(6), 1.6, substeps=2,
                                          record=lambda r: r.saturated.any(), **LEVEL_SENSORS)
        q_ref = np.array([traj.sample(t)[0] for t in times])
        results[name] = (q, q_ref, np.array(saturated))
    return results


@pytest.mark.parametrize("name", pc.controller_names())
def test_every_law_tracks_the_sine_without_saturating(runs, name):
    q, q_ref, saturated = runs[name]
    error = np.abs(q - q_ref).max(axis=0)
    assert np.isfinite(q).all()
    if name == "PA10_vel":
        # S1's sine needs 1.26 rad/s (Table 8.2), above its rated 1 rad/s: the velocity mode lags
        assert error[0] > 0.05 and error[1:].max() < 0.03
    else:
        assert error.max() < 0.03 and not saturated.any()


def test_gravity_feedforward_cuts_the_s2_error_and_pd_is_in_the_thesis_decade(model, simulate):
    traj = pc.make_trajectory("sine")
    wmise = {}
    for name in ("PD", "PID", "grv_PD", "grv_frc_PD", "W-B_FULL"):
        times, q, _, _ = simulate(pc.make_controller(name, model, traj), model, np.zeros(6), 4.0,
                                  substeps=2, record=lambda r: None)
        wmise[name] = angle_wmise(q, np.array([traj.sample(t)[0] for t in times]))
    # Table 5.9 (sine, measured on the arm): PD S2 2.45e-4, PID 2.02e-4, PD+gravity 2.51e-5,
    # PD+grav+frict 1.21e-5; the model-based laws track better still in simulation
    assert 5e-5 < wmise["PD"][1] < 1e-3
    assert wmise["PID"][1] < wmise["PD"][1]
    assert wmise["grv_PD"][1] < 0.5 * wmise["PD"][1]
    assert wmise["grv_frc_PD"][1] < wmise["grv_PD"][1]
    assert wmise["W-B_FULL"][1] < wmise["grv_frc_PD"][1]
