"""CueSim 6-DOF motion platform: disturbance trajectories, network bridge and emulator.

Library (pure Python, no rclpy): ``trajectories`` (section 6.2 family and registry),
``envelope`` (Table 6.1 limits), ``protocol`` (UDP packet codec), ``link`` (UDP endpoint),
``platform`` (``PlatformEmulator``), ``commander`` (``PlatformCommander``: the bridge's command
stream), ``replay`` (bag replay). Nodes: ``bridge_node``
(cuesim_bridge_node), ``emulator_node`` (cuesim_emulator).
"""
from .commander import Command, PlatformCommander
from .config import AXES, LinkTiming, MotionQueueing, seconds_to_ns
from .envelope import Envelope, EnvelopeLimiter, LimitCounts, LimitResult
from .errors import CueSimError, LateCommandError, ProtocolError
from .platform import PlatformEmulator, PlatformMotion
from .protocol import (
                       PACKET_SIZE,
                       TYPE_COMMAND,
                       TYPE_MEASURED,
                       Packet,
                       decode_command,
                       decode_measured,
                       decode_packet,
                       encode_command,
                       encode_measured,
)
from .trajectories import PlatformTrajectory, make_platform_trajectory, platform_trajectory_names

__all__ = [
                       "AXES",
                       "PACKET_SIZE",
                       "TYPE_COMMAND",
                       "TYPE_MEASURED",
                       "Command",
                       "CueSimError",
                       "Envelope",
                       "EnvelopeLimiter",
                       "LateCommandError",
                       "LimitCounts",
                       "LimitResult",
                       "LinkTiming",
                       "MotionQueueing",
                       "Packet",
                       "PlatformCommander",
                       "PlatformEmulator",
                       "PlatformMotion",
                       "PlatformTrajectory",
                       "ProtocolError",
                       "decode_command",
                       "decode_measured",
                       "decode_packet",
                       "encode_command",
                       "encode_measured",
                       "make_platform_trajectory",
                       "platform_trajectory_names",
                       "seconds_to_ns",
]
