"""A campaign run gives the safe command where the controller node would: the lab answers each
state through the node's own ControlLoop (issue 10 item 2), the sim side through its SimLoop."""
import dataclasses

import numpy as np

from pa10_controllers.loop import ControlLoop
from pa10_controllers.parameters import settings
from pa10_controllers.safety import safe_torque
from pa10_dynamics import PA10Model
from pa10_lab.lab import PERIOD_NS, ExperimentConfig, controller_parameters, platform_side, run_in_process
from pa10_metrics.run import analyze_run

CONFIG = ExperimentConfig(controller="grv_frc_PD_s_acc", platform="sin_r2p0", arm="sine", duration_s=0.6, seed=2)
BROKEN = range(100, 105)   # cycles whose accelerometer reading is NaN (a broken sensor)


def broken_tape(model):
    tape = platform_side(CONFIG, model.params.offset_x)
    force = tape.specific_force_platform.copy()
    force[list(BROKEN)] = np.nan
    force.setflags(write=False)
    return tape, dataclasses.replace(tape, specific_force_platform=force)


def test_a_non_finite_imu_reading_gets_the_nodes_safe_command_and_the_run_goes_on():
    model = PA10Model()
    tape, broken = broken_tape(model)
    clean, run = run_in_process(CONFIG, model, tape), run_in_process(CONFIG, model, broken)
    stamps_ns = np.round(run.state_stamp_s * 1e9).astype(np.int64)
    # before the fault: the same run; at the faulty cycles: no reference (the node publishes the
    # command only), the gravity-hold torque at the measured angles with the gravity in use
    assert np.array_equal(run.command_torque[:BROKEN[0]], clean.command_torque[:BROKEN[0]])
    assert run.reference_stamp_s.size == clean.reference_stamp_s.size - len(BROKEN)
    missing = set(stamps_ns.tolist()) - set(np.round(run.reference_stamp_s * 1e9).astype(np.int64).tolist())
    assert missing == {k * PERIOD_NS for k in BROKEN}
    gravity_before = run.gravity_estimate[BROKEN[0] - 1]
    for k in BROKEN:
        expected = safe_torque("gravity_hold", model, run.position[k], gravity_before)
        assert np.array_equal(run.command_torque[k], expected), k
    # after it the law answers again; the run is complete and its metrics computable
    assert np.isfinite(run.command_torque).all() and run.state_stamp_s.size == CONFIG.steps + 1
    rows = analyze_run(run)
    assert all(row.unmatched_states == len(BROKEN) and np.isfinite(row.wmise) for row in rows)


def test_the_lab_answers_every_state_as_the_controller_node_does():
    """The node's calls (on_imu, then on_state, per message) on the lab's recorded states give the
    lab's commands, the safe ones included."""
    model = PA10Model()
    _, broken = broken_tape(model)
    run = run_in_process(CONFIG, model, broken)
    node = ControlLoop(settings(controller_parameters(CONFIG), model), model)
    for k in range(CONFIG.steps + 1):
        node.on_imu(0.0, k * PERIOD_NS, broken.specific_force_platform[k], broken.roll_pitch_rad[k])
        (command,) = node.on_state(0.0, k * PERIOD_NS, run.position[k], run.velocity[k], run.applied_torque[k])
        assert (command.safe_reason is not None) == (k in BROKEN), k
        assert np.array_equal(command.torque_nm, run.command_torque[k]), k
