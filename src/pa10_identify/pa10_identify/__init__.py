"""Identification from experiments (issue 6, `pa10 identify`): the friction table (thesis
section 4.3.2), the reflected motor inertias (4.3.3.4) and the open-loop check (4.3.4).

Pure Python (no rclpy): the experiments run on ``pa10_sim.ArmPlant`` (``--simulate``) or are read
from bags; the results are files the dynamics core loads (``FrictionTable.load``, a motor-inertia
YAML for ``PA10Parameters.load(motor_inertia=...)``).

    from pa10_identify import simulated_plant, run_protocol, estimate_point, friction_table
    from pa10_identify.motor_inertia import run_steps, fit_classes, motor_inertias
    from pa10_identify.check import run_check
"""
from .common import (
    IdentifyError,
    identification_run,
    load_motor_inertia,
    model_with,
    parse_joints,
    run_joint,
    settings,
    simulated_plant,
)
from .friction import (
                       FrictionPoint,
                       commanded_velocity,
                       constant_velocity_part,
                       estimate_or_flag,
                       estimate_point,
                       friction_run,
                       friction_table,
                       joint_command_velocity,
                       run_from_bag,
                       run_protocol,
                       save_table,
                       thesis_grid,
                       write_bag,
)

__all__ = ["FrictionPoint", "IdentifyError", "commanded_velocity", "constant_velocity_part", "estimate_or_flag",
           "estimate_point", "friction_run", "friction_table", "identification_run", "joint_command_velocity",
           "load_motor_inertia", "model_with", "parse_joints", "run_from_bag", "run_joint", "run_protocol",
           "save_table", "settings", "simulated_plant", "thesis_grid", "write_bag"]
