"""Discovery scope of a node started alone: this machine only, unless the user chose.

DDS discovers every participant on the subnet by default, so any host on the network could
publish ``flow_command`` to a plant or set its parameters. A node or tool of the suite sets
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` before ``rclpy.init`` unless the user set
``ROS_AUTOMATIC_DISCOVERY_RANGE`` (or the deprecated ``ROS_LOCALHOST_ONLY``) already; to run
across machines set it (``SUBNET``, or ``LOCALHOST`` plus ``ROS_STATIC_PEERS``), see
``docs/security.md``. (``hpa_bag_tools.cli.default_discovery_range`` does the same for the
bag tools, which do not depend on this package.)

In LOCALHOST mode the rmw limits discovery to this machine, but Fast DDS still opens UDP
sockets on every interface (``0.0.0.0`` and the host's address: measured, 5 sockets per
process). :func:`loopback_transports` therefore points Fast DDS at the shipped profile
``config/fastdds/localhost.xml``: shared memory and UDP on 127.0.0.1 only, discovery by
unicast to the localhost peers (participants 0..31 of the domain; no multicast), a 2 s
participant lease. It sets ``FASTRTPS_DEFAULT_PROFILES_FILE`` (what Fast DDS 2.x reads) and
``FASTDDS_DEFAULT_PROFILES_FILE`` (3.x), and ``ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT``
**in this process only** (in LOCALHOST mode the rmw adds a UDP transport of its own on every
interface; SYSTEM_DEFAULT makes it use the profile unchanged, and the profile is the
localhost restriction). The launch script (``scripts/run_suite.sh``) and the supervisor set the same for every
process they start. Nothing is changed when the user set either profiles variable, set
``ROS_STATIC_PEERS`` (other machines must be reachable) or chose another range.
:func:`default_discovery_range` applies both.
"""

from __future__ import annotations

import os
from collections.abc import MutableMapping

__all__ = ["default_discovery_range", "loopback_transports", "localhost_profile",
           "DISCOVERY_VARIABLE", "PROFILE_VARIABLES"]

DISCOVERY_VARIABLE = "ROS_AUTOMATIC_DISCOVERY_RANGE"
#: Fast DDS's profile variables: the one Fast DDS 2.x reads, and its 3.x name
PROFILE_VARIABLES = ("FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_DEFAULT_PROFILES_FILE")


def localhost_profile() -> str:
    """Path of the shipped Fast DDS profile of LOCALHOST mode (``config/fastdds``)."""
    from hpa_core.config import config_dir

    return str(config_dir() / "fastdds" / "localhost.xml")


def _localhost(env: MutableMapping[str, str]) -> bool:
    rng = env.get(DISCOVERY_VARIABLE)
    if rng is None:
        return env.get("ROS_LOCALHOST_ONLY", "0") == "1"
    return rng.strip().upper() == "LOCALHOST"


def loopback_transports(environ: MutableMapping[str, str] | None = None) -> str | None:
    """LOCALHOST mode: use the loopback-only Fast DDS profile unless the user set one.

    Returns the profiles file in effect (the user's, ours, or None when none applies). Call
    it before ``rclpy.init`` (Fast DDS reads the file when the process creates its first
    participant).
    """
    env = os.environ if environ is None else environ
    path = localhost_profile()
    for var in PROFILE_VARIABLES:
        if env.get(var) and env[var] != path:
            return env[var]  # the user's own profile
    if env.get(DISCOVERY_VARIABLE) == "SYSTEM_DEFAULT" and env.get(PROFILE_VARIABLES[0]) == path:
        return path  # applied already (a parent process or the launch script)
    if not _localhost(env) or env.get("ROS_STATIC_PEERS", "").strip():
        return None
    for var in PROFILE_VARIABLES:
        env[var] = path
    env[DISCOVERY_VARIABLE] = "SYSTEM_DEFAULT"  # the profile is the localhost restriction
    env.pop("ROS_LOCALHOST_ONLY", None)
    return path


def default_discovery_range(environ: MutableMapping[str, str] | None = None) -> str:
    """Set localhost-only discovery unless the user chose a range; return the range in effect.

    In LOCALHOST mode the loopback-only transports too (:func:`loopback_transports`).
    """
    env = os.environ if environ is None else environ
    if DISCOVERY_VARIABLE not in env and "ROS_LOCALHOST_ONLY" not in env:
        env[DISCOVERY_VARIABLE] = "LOCALHOST"
    rng = env.get(DISCOVERY_VARIABLE, "LOCALHOST (ROS_LOCALHOST_ONLY)")
    if loopback_transports(env) == localhost_profile() and _ours(env):
        return "LOCALHOST (loopback profile)"
    return rng


def _ours(env: MutableMapping[str, str]) -> bool:
    return env.get(DISCOVERY_VARIABLE) == "SYSTEM_DEFAULT"
