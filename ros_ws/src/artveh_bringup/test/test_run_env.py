"""The environment of a run's processes (pure; no ROS): domain, localhost-only discovery and the
Fast DDS discovery profile, which a user's own profile or another RMW leaves out."""
from __future__ import annotations

import xml.etree.ElementTree as ET

from artveh_bringup.run_env import PROFILE_ENV, discovery_profile, run_env

_NS = {"f": "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"}


def test_a_run_gets_its_domain_localhost_discovery_and_the_profile() -> None:
    env = run_env({"PATH": "/bin", "ROS_DOMAIN_ID": "0"}, 42)
    assert env["ROS_DOMAIN_ID"] == "42" and env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    assert env[PROFILE_ENV] == str(discovery_profile()) and env["PATH"] == "/bin"


def test_a_users_profile_or_another_rmw_is_left_alone() -> None:
    assert run_env({PROFILE_ENV: "/mine.xml"}, 3)[PROFILE_ENV] == "/mine.xml"
    assert PROFILE_ENV not in run_env({"FASTDDS_DEFAULT_PROFILES_FILE": "/mine.xml"}, 3)
    assert PROFILE_ENV not in run_env({"RMW_IMPLEMENTATION": "rmw_cyclonedds_cpp"}, 3)
    assert PROFILE_ENV in run_env({"RMW_IMPLEMENTATION": "rmw_fastrtps_cpp"}, 3)


def test_the_installed_profile_is_the_default_participant_profile_with_40_announcements() -> None:
    root = ET.parse(discovery_profile()).getroot()
    participants = root.findall("f:participant", _NS)
    assert len(participants) == 1 and participants[0].get("is_default_profile") == "true"
    ann = participants[0].find("f:rtps/f:builtin/f:discovery_config/f:initialAnnouncements", _NS)
    assert ann is not None
    assert ann.findtext("f:count", namespaces=_NS) == "40"
    assert ann.findtext("f:period/f:nanosec", namespaces=_NS) == "100000000"
    # nothing else of rmw_fastrtps's participant set-up is overridden
    assert [e.tag.split("}")[1] for e in participants[0].iter()] == [
        "participant", "rtps", "builtin", "discovery_config", "initialAnnouncements", "count", "period", "nanosec"]
