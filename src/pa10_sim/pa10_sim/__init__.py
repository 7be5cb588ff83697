"""Simulated PA10-6CE on its moving base: the plant library and the ``pa10_sim`` node.

Library (pure Python, no rclpy): ``ArmPlant`` stepped at 500 Hz, ``PlantConfig`` (data/plant.yaml:
the documented differences between the true plant and the controllers' model), ``ArmCommand``,
``ArmMeasurement``, ``PlantError``.
"""
from pa10_sim.plant import EFFECTS, ArmCommand, ArmMeasurement, ArmPlant, PlantConfig, PlantError, PlantStats

__all__ = ["EFFECTS", "ArmCommand", "ArmMeasurement", "ArmPlant", "PlantConfig", "PlantError",
           "PlantStats"]
