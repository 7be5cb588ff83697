"""Shared fixtures of the pa10_controllers tests: thesis models and a small closed-loop simulator."""
import numpy as np
import pytest

from pa10_dynamics import PA10Model

CONTROL_PERIOD_S = 0.002  # 500 Hz, section 5.2


@pytest.fixture(scope="session")
def model():
    """The thesis model, friction included."""
    return PA10Model()


@pytest.fixture(scope="session")
def model_nofriction():
    return PA10Model().with_terms(friction=False)


def run_closed_loop(controller, plant, q0, duration_s, substeps=4, specific_force=None,
                    record=None, roll_pitch=None):
    """Simulate plant under controller: zero-order hold of the torque over each 2 ms period,
    semi-implicit Euler on plant.forward_dynamics with `substeps` sub-steps (level fixed base).
    A velocity command (PA10_vel) is followed by an ideal servo (qd = command).

    Returns (times, q, qd, results) arrays of the control instants; `record(result)` may pick
    what to keep instead of whole results.
    """
    q = np.array(q0, dtype=float)
    qd = np.zeros(6)
    h = CONTROL_PERIOD_S / substeps
    n = int(round(duration_s / CONTROL_PERIOD_S))
    times, qs, qds, kept = [], [], [], []
    for k in range(n):
        t = k * CONTROL_PERIOD_S
        result = controller.compute(t, q, qd, specific_force=specific_force, roll_pitch=roll_pitch)
        times.append(t)
        qs.append(q.copy())
        qds.append(qd.copy())
        kept.append(result if record is None else record(result))
        u = result.torque_nm
        for _ in range(substeps):
            if result.velocity_command_radps is not None:
                qd = result.velocity_command_radps.copy()
            else:
                qd = qd + h * plant.forward_dynamics(q, qd, u)
            q = q + h * qd
    return np.array(times), np.array(qs), np.array(qds), kept


@pytest.fixture(scope="session")
def simulate():
    return run_closed_loop
