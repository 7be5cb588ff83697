"""ExperimentConfig: one description for the in-process lab and the graph."""
import numpy as np
import pytest

from pa10_bringup.orchestrator import graph_nodes
from pa10_lab.config import controller_parameters, sim_parameters
from pa10_lab.lab import ExperimentConfig, ExperimentError, run_in_process, sim_loop_config
from pa10_metrics.run import analyze_run, run_data_from_bag, write_run_bag

WRONG_START = (5.66, -5.66, -5.66)


def test_controller_parameters_reach_the_graph_nodes_and_the_bag_config():
    config = ExperimentConfig(controller="W-B_FULL_adap", platform="sin_r2p0",
                              controller_params=(("adaptation_start_mps2", WRONG_START),), seed=4)
    nodes = {n.name: n for n in graph_nodes(config)}
    assert nodes["pa10_controller"].parameters["adaptation_start_mps2"] == list(WRONG_START)
    assert nodes["pa10_controller"].parameters["controller"] == "W-B_FULL_adap"
    assert nodes["base_sensors"].parameters["seed"] == 5 and nodes["pa10_sim"].parameters["seed"] == 4
    assert config.to_dict()["controller_params"] == {"adaptation_start_mps2": list(WRONG_START)}
    assert ExperimentConfig.from_dict(config.to_dict()) == config


def test_aliases_are_stored_canonical_and_unknown_names_list_the_valid_ones():
    assert ExperimentConfig(controller="PD+grav+frict").controller == "grv_frc_PD"
    with pytest.raises(ExperimentError, match="valid: .*sin_r0p2"):
        ExperimentConfig(platform="sin_r9p9")
    with pytest.raises(ExperimentError, match="unknown controller parameter.*kp_motr"):
        ExperimentConfig(controller="PD", controller_params=(("kp_motr", 1.0),))


def test_a_controller_parameter_the_node_refuses_is_refused_by_the_configuration():
    with pytest.raises(ExperimentError, match="adaptation_gain_motor.*outside"):
        ExperimentConfig(controller="W-B_FULL_adap", controller_params=(("adaptation_gain_motor", (1e300,) * 3),))


def test_the_lab_builds_its_loops_from_the_parameters_the_graph_gives_the_nodes():
    config = ExperimentConfig(controller="W-B_FULL_adap", platform="sin_r2p0", arm="asinestep", arm_joint="W1",
                              controller_params=(("adaptation_start_mps2", WRONG_START),), seed=4)
    nodes = {n.name: n for n in graph_nodes(config)}
    # the graph adds only its start-up wiring (pa10_ros.StartupGate), which the lab has no use for
    wiring = {"startup_subscribers"}
    controller = nodes["pa10_controller"].parameters
    assert {k: v for k, v in controller.items() if k not in wiring} == controller_parameters(config)
    assert set(controller) - set(controller_parameters(config)) == wiring
    sim = nodes["pa10_sim"].parameters
    assert sim == {**sim, **sim_parameters(config)}
    loop = sim_loop_config(config)
    assert (loop.mode, loop.duration_s, loop.clock_every, loop.platform) == ("lockstep", 20.0, sim["clock_every"], True)


def test_a_velocity_mode_run_keeps_its_velocity_commands_through_a_bag(tmp_path):
    config = ExperimentConfig(controller="PA10_vel", platform="sin_r2p0", duration_s=0.2, seed=1)
    run = run_in_process(config)
    assert run.command_torque.shape == (config.steps + 1, 0)
    assert run.command_velocity is not None and np.isfinite(run.command_velocity).all()
    write_run_bag(tmp_path / "vel", run)
    back = run_data_from_bag(str(tmp_path / "vel"))
    assert np.array_equal(back.command_velocity, run.command_velocity)
    assert [r.wmise for r in analyze_run(back)] == pytest.approx([r.wmise for r in analyze_run(run)], rel=1e-12)


def test_a_plant_file_reaches_the_in_process_plant_the_sim_node_and_the_bag_config(tmp_path, monkeypatch):
    from dataclasses import replace

    from pa10_sim import PlantConfig

    fitted = replace(PlantConfig.default(), joint_friction_scale=(1.5, 1.0, 1.0, 2.0, 2.0, 2.0))
    fitted.save(tmp_path / "fitted.yaml")
    monkeypatch.chdir(tmp_path)
    config = ExperimentConfig(controller="PD", plant="fitted.yaml", plant_effects=("parameter_errors",))
    assert config.plant == str(tmp_path / "fitted.yaml")  # stored absolute: the nodes run elsewhere
    assert config.plant_config() == fitted.without("payload", "compliance", "torque_noise", "velocity_noise",
                                                   "encoder_quantisation")
    nodes = {n.name: n for n in graph_nodes(config)}
    assert nodes["pa10_sim"].parameters["plant_file"] == config.plant == sim_parameters(config)["plant_file"]
    assert ExperimentConfig.from_dict(config.to_dict()) == config
    assert sim_parameters(ExperimentConfig())["plant_file"] == ""


def test_a_plant_file_equal_to_the_default_gives_the_default_run_and_another_friction_another(tmp_path):
    from dataclasses import replace

    from pa10_sim import PlantConfig

    PlantConfig.default().save(tmp_path / "same.yaml")
    replace(PlantConfig.default(), joint_friction_scale=(2.0,) * 6).save(tmp_path / "rough.yaml")
    runs = [run_in_process(ExperimentConfig(controller="PD", duration_s=1.5, plant=plant))  # past the gentle start
            for plant in (None, str(tmp_path / "same.yaml"), str(tmp_path / "rough.yaml"))]
    np.testing.assert_array_equal(runs[0].position, runs[1].position)
    assert not np.array_equal(runs[0].position, runs[2].position)


def test_a_bad_plant_is_refused_by_the_configuration(tmp_path):
    with pytest.raises(ExperimentError, match="neither a preset .*default.* nor a file"):
        ExperimentConfig(plant=str(tmp_path / "missing.yaml"))
    (tmp_path / "bad.yaml").write_text("parameter_errors: {friction_scale: 1.0}\n")
    with pytest.raises(ExperimentError, match="bad.yaml: bad or missing field"):
        ExperimentConfig(plant=str(tmp_path / "bad.yaml"))
