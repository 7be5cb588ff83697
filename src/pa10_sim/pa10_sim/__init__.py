"""Simulated PA10-6CE on its moving base: the plant library and the ``pa10_sim`` node.

Library (pure Python, no rclpy): ``ArmPlant`` stepped at 500 Hz, ``PlantConfig`` (data/plant.yaml:
the documented differences between the true plant and the controllers' model), ``ArmCommand``,
``ArmMeasurement``, ``PlantError``; ``load_plant`` (a preset name or a plant file).
"""
from __future__ import annotations

from typing import TYPE_CHECKING

from pa10_dynamics.lazy import lazy_exports

if TYPE_CHECKING:
    from .plant import ArmCommand, ArmMeasurement, ArmPlant, PlantStats
    from .plant_config import EFFECTS, PARAMETER_BOUNDS, PLANT_PRESETS, PlantConfig, PlantError, load_plant

# loaded at first use (pa10_dynamics.lazy): importing the package loads none of its modules
__getattr__ = lazy_exports(__name__, {
    "ArmCommand": "plant", "ArmMeasurement": "plant", "ArmPlant": "plant", "PlantStats": "plant",
    # the configuration alone loads no model and no compiled code
    "EFFECTS": "plant_config", "PARAMETER_BOUNDS": "plant_config", "PLANT_PRESETS": "plant_config",
    "PlantConfig": "plant_config", "PlantError": "plant_config", "load_plant": "plant_config"
})

__all__ = ["EFFECTS", "PARAMETER_BOUNDS", "PLANT_PRESETS", "ArmCommand", "ArmMeasurement", "ArmPlant",
           "PlantConfig", "PlantError", "PlantStats", "load_plant"]
