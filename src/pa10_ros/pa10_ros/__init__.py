"""Node-side helpers shared by the nodes of this workspace (these modules import rclpy; the
libraries pa10_dynamics, pa10_graph, pa10_controllers, pa10_sim, cuesim_bridge and base_sensors never
do): ``LeanExecutor`` / ``spin``, ``declare_from_schema``, ``run_node`` / ``run_nodes`` (composition) and the lab's
Fast DDS profile (``dds``)."""

from .dds import PROFILES_FILE, use_lab_profiles
from .executor import LeanExecutor, spin
from .gate import StartupGate
from .intra import matched_publishers, matched_subscriptions
from .params import declare_from_schema, descriptor
from .run import EXIT_BAD_PARAMETERS, EXIT_FAILED, EXIT_OK, run_node, run_nodes

__all__ = ["EXIT_BAD_PARAMETERS", "EXIT_FAILED", "EXIT_OK", "PROFILES_FILE", "LeanExecutor", "StartupGate",
           "declare_from_schema", "descriptor", "matched_publishers", "matched_subscriptions", "run_node", "run_nodes", "spin",
           "use_lab_profiles"]
