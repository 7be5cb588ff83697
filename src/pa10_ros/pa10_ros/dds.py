"""The lab's DDS settings: the Fast DDS profile file of every node process pa10_ros starts.

``use_lab_profiles()`` (called by ``run_node`` / ``run_nodes`` before ``rclpy.init``) sets
FASTRTPS_DEFAULT_PROFILES_FILE to ``PROFILES_FILE`` unless the user already chose a file: a user's
own profile always wins (the README says what it then loses). The file's one setting and its
reason are in the file; another RMW than Fast DDS ignores it.
"""
from __future__ import annotations

import os
from collections.abc import MutableMapping
from pathlib import Path

PROFILES_FILE = Path(__file__).with_name("data") / "fastdds_profiles.xml"
# Fast DDS 2.x (ROS 2 Jazzy) reads this variable when it creates the first participant
PROFILES_VARIABLE = "FASTRTPS_DEFAULT_PROFILES_FILE"


def use_lab_profiles(environment: MutableMapping[str, str] | None = None) -> bool:
    """Point Fast DDS at the lab's profiles in ``environment`` (default: this process'), unless a
    profiles file is already set there; True if it was set here."""
    env = os.environ if environment is None else environment
    if env.get(PROFILES_VARIABLE):
        return False
    env[PROFILES_VARIABLE] = str(PROFILES_FILE)
    return True
