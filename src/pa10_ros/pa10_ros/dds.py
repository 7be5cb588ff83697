"""The lab's DDS settings: the Fast DDS profile file of every node process pa10_ros starts.

``use_lab_profiles()`` (called by ``run_node`` / ``run_nodes`` before ``rclpy.init``) sets
FASTRTPS_DEFAULT_PROFILES_FILE to ``PROFILES_FILE`` (a composed process: ``COMPOSED_PROFILES_FILE``)
unless the user already chose a file: a user's own profile always wins (the README says what it
then loses: the heartbeat, and a composed process's intra-process delivery, ``pa10_ros.intra``).
The files' settings and their reasons are in the files (the composed one is the other plus one
participant property, tested); another RMW than Fast DDS ignores them.
"""
from __future__ import annotations

import os
from collections.abc import MutableMapping
from pathlib import Path

PROFILES_FILE = Path(__file__).with_name("data") / "fastdds_profiles.xml"
COMPOSED_PROFILES_FILE = PROFILES_FILE.with_name("fastdds_profiles_composed.xml")
# Fast DDS 2.x (ROS 2 Jazzy) reads this variable when it creates the first participant
PROFILES_VARIABLE = "FASTRTPS_DEFAULT_PROFILES_FILE"


def use_lab_profiles(environment: MutableMapping[str, str] | None = None, *, composed: bool = False) -> bool:
    """Point Fast DDS at the lab's profiles (``composed``: those of a composed process) in
    ``environment`` (default: this process'), unless a profiles file is already set there; True if
    it was set here."""
    env = os.environ if environment is None else environment
    if env.get(PROFILES_VARIABLE):
        return False
    env[PROFILES_VARIABLE] = str(COMPOSED_PROFILES_FILE if composed else PROFILES_FILE)
    return True


def fast_dds(environment: MutableMapping[str, str] | None = None) -> bool:
    """The RMW of ``environment`` (default: this process') is Fast DDS, ROS 2 Jazzy's default."""
    env = os.environ if environment is None else environment
    return env.get("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp") in ("", "rmw_fastrtps_cpp", "rmw_fastrtps_dynamic_cpp")
