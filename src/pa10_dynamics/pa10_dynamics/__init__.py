"""Rigid-body dynamics of the Mitsubishi PA10-6CE on a fixed or moving base (Wronka 2010), on Pinocchio.

    from pa10_dynamics import PA10Model, BaseMotion
    m = PA10Model()
    m.inverse_dynamics(q, qd, qdd, base=BaseMotion.from_roll_pitch(0.1, 0.0, roll_rate=0.3))
"""
from __future__ import annotations

from typing import TYPE_CHECKING

from .lazy import lazy_exports

if TYPE_CHECKING:
    from .base_motion import BaseMotion
    from .errors import DynamicsError, ParameterError
    from .friction import FrictionTable, JointFriction
    from .model import ModelTerms, PA10Model, PlatformTerms, build_pinocchio_model, dh_transform
    from .parameters import JOINT_NAMES, LinkInertia, PA10Parameters

# loaded at first use (pa10_dynamics.lazy): importing the package loads none of its modules
__getattr__ = lazy_exports(__name__, {
    "BaseMotion": "base_motion", "DynamicsError": "errors", "ParameterError": "errors",
    "FrictionTable": "friction", "JointFriction": "friction", "ModelTerms": "model", "PA10Model": "model",
    "PlatformTerms": "model", "build_pinocchio_model": "model", "dh_transform": "model",
    "JOINT_NAMES": "parameters", "LinkInertia": "parameters", "PA10Parameters": "parameters"
})

__all__ = [
    "JOINT_NAMES",
    "BaseMotion",
    "DynamicsError",
    "FrictionTable",
    "JointFriction",
    "LinkInertia",
    "ModelTerms",
    "PA10Model",
    "PA10Parameters",
    "ParameterError",
    "PlatformTerms",
    "build_pinocchio_model",
    "dh_transform",
]
