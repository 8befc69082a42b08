"""The environment of a run's processes: its private domain, localhost-only discovery, and
the Fast DDS discovery profile that connects a graph in about 2 s instead of 5.

Every process :func:`artveh_bringup.runner.run` starts, and its own monitor, get
``ROS_DOMAIN_ID`` (the run's lease), ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` and, unless
the caller's environment names a Fast DDS profile file already (``FASTRTPS_DEFAULT_PROFILES_FILE``
or ``FASTDDS_DEFAULT_PROFILES_FILE``: a user's own profile wins) or selects another RMW,
``FASTRTPS_DEFAULT_PROFILES_FILE`` = ``share/artveh_bringup/dds/fastdds_discovery.xml``:
40 initial participant announcements at 100 ms instead of 5. The nodes start one after
another over about 1.5 s; one created after another's burst of 5 had ended waited for that
participant's next periodic announcement, 3 s later (measured: 4.6-5.2 s from start to a
connected graph, 1.9-2.2 s with the profile; README).
"""
from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

__all__ = ["PROFILE_ENV", "discovery_profile", "run_env"]

#: The variable Fast DDS 2.x reads its default XML profiles from.
PROFILE_ENV = "FASTRTPS_DEFAULT_PROFILES_FILE"
_PROFILE_VARS = (PROFILE_ENV, "FASTDDS_DEFAULT_PROFILES_FILE")


def discovery_profile() -> Path:
    """The installed profile file (``share/artveh_bringup/dds/fastdds_discovery.xml``)."""
    from ament_index_python.packages import get_package_share_directory

    return Path(get_package_share_directory("artveh_bringup")) / "dds" / "fastdds_discovery.xml"


def run_env(base: Mapping[str, str], domain_id: int) -> dict[str, str]:
    """``base`` with the run's domain, localhost-only discovery and (see the module
    docstring) the discovery profile."""
    env = dict(base, ROS_DOMAIN_ID=str(domain_id), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    rmw = env.get("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp") or "rmw_fastrtps_cpp"
    if rmw.startswith("rmw_fastrtps") and not any(env.get(v) for v in _PROFILE_VARS):
        env[PROFILE_ENV] = str(discovery_profile())
    return env
