"""A campaign run gives the safe command where the controller node would: the lab answers each
state through the node's own ControlLoop (issue 10 item 2), the sim side through its SimLoop."""
import dataclasses

import numpy as np
import pytest

from pa10_controllers.loop import ControlLoop
from pa10_controllers.parameters import settings
from pa10_controllers.safety import safe_torque
from pa10_dynamics import PA10Model
from pa10_lab.config import LOCKSTEP_SENSOR_TIMEOUT_S, PERIOD_NS, controller_parameters
from pa10_lab.lab import ExperimentConfig, platform_side, run_in_process, sim_loop_config
from pa10_metrics.run import analyze_run

pytestmark = pytest.mark.parallel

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


def test_a_lockstep_state_waits_out_a_starved_base_sensor_process_and_a_dead_one_gets_the_safe_command():
    """Lockstep pairs each state with the IMU sample of its stamp and waits for it (wall time;
    simulated time stands still): as the graph sets the controller, a sample 1.5 s late (a
    starved, niced base-sensor process on a loaded machine) is still the law's, and only one that
    never comes gets the safe command, before the sim's own command timeout would answer."""
    model = PA10Model()
    tape = platform_side(CONFIG, model.params.offset_x)
    run = run_in_process(CONFIG, model, tape)
    parameters = controller_parameters(CONFIG)
    assert parameters["sensor_timeout_s"] == LOCKSTEP_SENSOR_TIMEOUT_S
    assert LOCKSTEP_SENSOR_TIMEOUT_S + 0.5 < sim_loop_config(CONFIG).command_timeout_s
    node = ControlLoop(settings(parameters, model), model)
    assert node.on_state(0.0, 0, run.position[0], run.velocity[0], run.applied_torque[0]) == []
    assert node.on_imu(0.0, 0, tape.specific_force_platform[0], tape.roll_pitch_rad[0])[0].safe_reason is None
    node.on_state(10.0, PERIOD_NS, run.position[1], run.velocity[1], run.applied_torque[1])   # t_1 at 10 s
    assert node.tick(11.5) == []                                                               # 1.5 s: waits
    (late,) = node.on_imu(11.5, PERIOD_NS, tape.specific_force_platform[1], tape.roll_pitch_rad[1])
    assert late.safe_reason is None and np.array_equal(late.torque_nm, run.command_torque[1])
    node.on_state(20.0, 2 * PERIOD_NS, run.position[2], run.velocity[2], run.applied_torque[2])
    (dead,) = node.tick(20.0 + LOCKSTEP_SENSOR_TIMEOUT_S + 0.1)                                 # never comes
    assert dead.safe_reason and "IMU" in dead.safe_reason
    for other in (controller_parameters(CONFIG, realtime=True), controller_parameters(CONFIG, fixed_base=True)):
        # the latest sample; the node's sensor_timeout_s default (0.5 s) is then its largest age
        assert other["imu_pairing"] == "latest" and "sensor_timeout_s" not in other
