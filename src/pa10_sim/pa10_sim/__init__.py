"""Simulated PA10-6CE on its moving base: the plant library and the ``pa10_sim`` node.

Library (pure Python, no rclpy): ``ArmPlant`` stepped at 500 Hz, ``PlantConfig`` (data/plant.yaml:
the documented differences between the true plant and the controllers' model), ``ArmCommand``,
``ArmMeasurement``, ``PlantError``; ``load_plant`` (a preset name or a plant file).
"""
from pa10_sim.plant import (
    EFFECTS,
    PARAMETER_BOUNDS,
    PLANT_PRESETS,
    ArmCommand,
    ArmMeasurement,
    ArmPlant,
    PlantConfig,
    PlantError,
    PlantStats,
    load_plant,
)

__all__ = ["EFFECTS", "PARAMETER_BOUNDS", "PLANT_PRESETS", "ArmCommand", "ArmMeasurement", "ArmPlant",
           "PlantConfig", "PlantError", "PlantStats", "load_plant"]
