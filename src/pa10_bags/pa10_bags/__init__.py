"""rosbag2 (Jazzy, MCAP) bags in pure Python: BagWriter, read_bag, recover_bag (no rclpy here).

    from pa10_bags import BagWriter, read_bag, recover_bag, schema
    with BagWriter("bags/run") as bag:
        bag.write_config(config_dict, log_time_ns=0)
        bag.write_message("/pa10/joint_states", schema.joint_state(t_ns, names, q, qd, tau), t_ns, t_ns)
    bag = read_bag("bags/run"); bag.config; bag.joint_states("/pa10/joint_states").position
"""
from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from .errors import BagError
from .files import METADATA_FILE, bag_problems, logs_dir, removable_files, remove_bag, write_text_atomically
from .settings import load_settings

if TYPE_CHECKING:
    from . import schema
    from .reader import Bag, ImuSeries, JointStateSeries, Vector3Series, load_metadata, read_bag
    from .recover import RecoverReport, default_output, recover_bag
    from .scan import McapScan, scan_mcap
    from .schema import QosProfile
    from .writer import BagWriter, TopicRecord

# The modules of rosbags, mcap and numpy load when a name of theirs is first used (PEP 562): the
# graph watch and the ready/status files of a node process need only .files (an import of the
# whole package cost those processes ~0.5-1.5 s of start-up here).
_LAZY = {"schema": "", "Bag": "reader", "ImuSeries": "reader", "JointStateSeries": "reader",
         "Vector3Series": "reader", "load_metadata": "reader", "read_bag": "reader", "RecoverReport": "recover",
         "default_output": "recover", "recover_bag": "recover", "McapScan": "scan", "scan_mcap": "scan",
         "QosProfile": "schema", "BagWriter": "writer", "TopicRecord": "writer"}


def __getattr__(name: str) -> Any:
    if name not in _LAZY:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    module = importlib.import_module(f"{__name__}.{_LAZY[name] or name}")
    value = module if not _LAZY[name] else getattr(module, name)
    globals()[name] = value
    return value


def graph_topics() -> dict[str, str]:
    """Topics of the graph contract (docs/ARCHITECTURE.md) -> message type, from the data file."""
    return dict(load_settings()["recorder"]["graph_topics"])


def config_topic() -> str:
    """The topic carrying the experiment's configuration (std_msgs/String of JSON)."""
    return str(load_settings()["bags"]["config_topic"])


__all__ = [
    "METADATA_FILE",
    "Bag",
    "BagError",
    "BagWriter",
    "ImuSeries",
    "JointStateSeries",
    "McapScan",
    "QosProfile",
    "RecoverReport",
    "TopicRecord",
    "Vector3Series",
    "bag_problems",
    "config_topic",
    "default_output",
    "graph_topics",
    "load_metadata",
    "logs_dir",
    "read_bag",
    "recover_bag",
    "removable_files",
    "remove_bag",
    "scan_mcap",
    "schema",
    "write_text_atomically",
]
