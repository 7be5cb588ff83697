"""Node-side helpers shared by the nodes of this workspace (these modules import rclpy; the
libraries pa10_dynamics, pa10_controllers, pa10_sim, cuesim_bridge and base_sensors never do)."""
from .executor import LeanExecutor, spin
from .qos import RECORDED_QOS_DEPTH

__all__ = ["RECORDED_QOS_DEPTH", "LeanExecutor", "spin"]
