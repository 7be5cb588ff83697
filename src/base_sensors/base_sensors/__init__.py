"""Base accelerometer and clinometer acquisition with moving-average filtering (thesis section 6.3).

Library (pure Python, no rclpy): ``SensorConfig`` (data/sensors.yaml), ``AdcSource`` (the ADC
interface), ``SimulatedAdcSource`` (sensors emulated from the true platform motion),
``BaseSensorFilter`` (zero reference and moving average), ``SensorError``.
"""
from base_sensors.sensors import (
    CHANNEL_NAMES,
    AdcBlock,
    AdcChannel,
    AdcSource,
    BaseSensorFilter,
    BaseSensorReading,
    SensorConfig,
    SensorError,
    SimulatedAdcSource,
    roll_pitch_from_rotation,
)

__all__ = [
    "CHANNEL_NAMES", "AdcBlock", "AdcChannel", "AdcSource", "BaseSensorFilter",
    "BaseSensorReading", "SensorConfig", "SensorError", "SimulatedAdcSource",
    "roll_pitch_from_rotation",
]
