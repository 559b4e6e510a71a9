"""Discovery scope of a node started alone: this machine only, unless the user chose.

DDS discovers every participant on the subnet by default, so any host on the network could
publish ``flow_command`` to a plant or set its parameters. A node or tool of the suite sets
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` before ``rclpy.init`` unless the user set
``ROS_AUTOMATIC_DISCOVERY_RANGE`` (or the deprecated ``ROS_LOCALHOST_ONLY``) already; to run
across machines set it (``SUBNET``, or ``LOCALHOST`` plus ``ROS_STATIC_PEERS``), see
``docs/security.md``. (``hpa_bag_tools.cli.default_discovery_range`` does the same for the
bag tools, which do not depend on this package.)
"""

from __future__ import annotations

import os
from collections.abc import MutableMapping

__all__ = ["default_discovery_range", "DISCOVERY_VARIABLE"]

DISCOVERY_VARIABLE = "ROS_AUTOMATIC_DISCOVERY_RANGE"


def default_discovery_range(environ: MutableMapping[str, str] | None = None) -> str:
    """Set localhost-only discovery unless the user chose a range; return the range in effect."""
    env = os.environ if environ is None else environ
    if DISCOVERY_VARIABLE not in env and "ROS_LOCALHOST_ONLY" not in env:
        env[DISCOVERY_VARIABLE] = "LOCALHOST"
    return env.get(DISCOVERY_VARIABLE, "LOCALHOST (ROS_LOCALHOST_ONLY)")
