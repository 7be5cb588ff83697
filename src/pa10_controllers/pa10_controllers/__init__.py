"""Every joint controller of Wronka (2010) and a ROS 2 node that runs and switches them.

    from pa10_controllers import make_controller, make_trajectory
    law = make_controller("W-B_FULL_adap", trajectory=make_trajectory("sine"))
    result = law.compute(t, q, qd)          # result.torque_nm (6,) joint N m

The library never imports rclpy; the node is pa10_controllers.node, its policy
pa10_controllers.loop.ControlLoop and its parameter schema pa10_controllers.parameters.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

from pa10_dynamics.lazy import lazy_exports

if TYPE_CHECKING:
    from .config import ControllerConfig, load_data
    from .errors import ControllerError
    from .gravity import GRAVITY_SOURCES
    from .laws import Controller, ControllerState, ControlResult
    from .loop import Command, ControlLoop, LoopSettings
    from .registry import make, make_controller, names
    from .safety import SAFE_COMMANDS, safe_torque
    from .specs import (
        FEEDBACKS,
        MODEL_STATES,
        MODELS,
        LawSpec,
        aliases,
        canonical_name,
        controller_names,
        spec,
    )
    from .switching import LawSwitch
    from .trajectories import Trajectory, make_trajectory, trajectory_names

# loaded at first use (pa10_dynamics.lazy): importing the package loads none of its modules
__getattr__ = lazy_exports(__name__, {
    "ControllerConfig": "config", "load_data": "config", "ControllerError": "errors",
    "GRAVITY_SOURCES": "gravity", "Controller": "laws", "ControllerState": "laws", "ControlResult": "laws",
    "Command": "loop", "ControlLoop": "loop", "LoopSettings": "loop", "make": "registry",
    "make_controller": "registry", "names": "registry", "SAFE_COMMANDS": "safety", "safe_torque": "safety",
    "FEEDBACKS": "specs", "MODEL_STATES": "specs", "MODELS": "specs", "LawSpec": "specs", "aliases": "specs",
    "canonical_name": "specs", "controller_names": "specs", "spec": "specs", "LawSwitch": "switching",
    "Trajectory": "trajectories", "make_trajectory": "trajectories", "trajectory_names": "trajectories"
})

__all__ = [
                   "FEEDBACKS",
                   "GRAVITY_SOURCES",
                   "MODELS",
                   "MODEL_STATES",
                   "SAFE_COMMANDS",
                   "Command",
                   "ControlLoop",
                   "ControlResult",
                   "Controller",
                   "ControllerConfig",
                   "ControllerError",
                   "ControllerState",
                   "LawSpec",
                   "LawSwitch",
                   "LoopSettings",
                   "Trajectory",
                   "aliases",
                   "canonical_name",
                   "controller_names",
                   "load_data",
                   "make",
                   "make_controller",
                   "make_trajectory",
                   "names",
                   "safe_torque",
                   "spec",
                   "trajectory_names",
]
