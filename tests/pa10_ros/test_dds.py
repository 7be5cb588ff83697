"""pa10_ros.dds: every node process pa10_ros starts uses the lab's Fast DDS profile (a 50 ms
heartbeat), unless the user set a profiles file of their own."""
from __future__ import annotations

import os
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from pa10_ros.dds import COMPOSED_PROFILES_FILE, PROFILES_FILE, PROFILES_VARIABLE, fast_dds, use_lab_profiles

HERE = Path(__file__).parent
NS = {"p": "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"}
pytestmark = pytest.mark.timeout(60)


def test_the_lab_profile_is_set_unless_the_user_chose_a_file() -> None:
    env: dict[str, str] = {}
    assert use_lab_profiles(env) and env[PROFILES_VARIABLE] == str(PROFILES_FILE)
    own = {PROFILES_VARIABLE: "/etc/my_profiles.xml"}
    assert not use_lab_profiles(own) and own[PROFILES_VARIABLE] == "/etc/my_profiles.xml"


def test_the_profile_is_a_default_writer_profile_with_a_50_ms_heartbeat() -> None:
    root = ET.parse(PROFILES_FILE).getroot()
    (writer,) = root.findall("p:data_writer", NS)
    assert writer.get("is_default_profile") == "true"
    period = writer.find("p:times/p:heartbeatPeriod", NS)
    assert period is not None
    seconds = int(period.findtext("p:sec", namespaces=NS) or 0) + int(period.findtext("p:nanosec", namespaces=NS) or 0) * 1e-9
    assert seconds == pytest.approx(0.05)


@pytest.mark.parametrize("preset", [None, "/tmp/pa10_user_profiles.xml"])
def test_a_node_run_by_run_node_reads_the_lab_profile_or_the_users(preset: str | None) -> None:
    env = {key: value for key, value in os.environ.items() if key != PROFILES_VARIABLE}
    if preset is not None:
        env[PROFILES_VARIABLE] = preset  # need not exist: Fast DDS then warns and uses its defaults
    result = subprocess.run([sys.executable, str(HERE / "demo_node.py"), "--ros-args", "-p", "ticks:=1"],
                            capture_output=True, text=True, timeout=30, env=env)
    assert result.returncode == 0, result.stderr
    assert f"profiles: {preset or PROFILES_FILE}" in result.stdout + result.stderr


def test_a_composed_process_gets_the_lab_profile_and_ignores_its_own_endpoints() -> None:
    env: dict[str, str] = {}
    assert use_lab_profiles(env, composed=True) and env[PROFILES_VARIABLE] == str(COMPOSED_PROFILES_FILE)
    base, composed = ET.parse(PROFILES_FILE).getroot(), ET.parse(COMPOSED_PROFILES_FILE).getroot()
    # the same writer profile (one source: a change to one file fails here until made in both)
    assert [ET.tostring(w) for w in composed.findall("p:data_writer", NS)] == \
        [ET.tostring(w) for w in base.findall("p:data_writer", NS)]
    (participant,) = composed.findall("p:participant", NS)
    assert participant.get("is_default_profile") == "true"
    properties = {p.findtext("p:name", namespaces=NS): p.findtext("p:value", namespaces=NS)
                  for p in participant.findall("p:rtps/p:propertiesPolicy/p:properties/p:property", NS)}
    assert properties == {"fastdds.ignore_local_endpoints": "true"}
    assert not base.findall("p:participant", NS)  # a process of one node matches its own endpoints


def test_fast_dds_is_the_default_rmw_and_another_is_recognised() -> None:
    assert fast_dds({}) and fast_dds({"RMW_IMPLEMENTATION": "rmw_fastrtps_cpp"})
    assert not fast_dds({"RMW_IMPLEMENTATION": "rmw_cyclonedds_cpp"})
