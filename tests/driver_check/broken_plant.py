"""Broken variants of the simulated plant node: each has one fault a driver could have.

``python broken_plant.py VARIANT --ros-args ...`` runs ``hpa-plant`` with the fault:

* ``flow_sign``: the pitch flow is applied with the wrong sign (a valve wired the other way);
* ``names``: joint_states names ``[theta, x]`` instead of ``[pitch, reach]``;
* ``no_watchdog``: the last command is held for ever when the commands stop
  (``plant.command_timeout`` still reads 0.05 s);
* ``bar``: the pressures are published in bar instead of Pa (the effort stays right).

The checker must fail exactly the check of each fault (tests/driver_check/test_processes.py).
"""

from __future__ import annotations

import sys

from hpa_plant_node.node import IN_PROCESS_SECTIONS, SECTIONS, SUMMARY, PlantNode
from hpa_ros.main import run_node


class FlowSign(PlantNode):
    """Pitch flow applied with the wrong sign."""

    def _advance(self, Q):
        super()._advance((-Q[0], Q[1]))


class WrongNames(PlantNode):
    """joint_states with the wrong joint names."""

    def _publish(self, msgs):
        msgs[0].name = ["theta", "x"]
        super()._publish(msgs)


class NoWatchdog(PlantNode):
    """The command gate's watchdog never trips."""

    def configure(self):
        super().configure()
        self.commands.timeout = 1.0e6


class Bar(PlantNode):
    """Pressures in bar."""

    def _publish(self, msgs):
        pr = msgs[1]
        pr.position = [p * 1.0e-5 for p in pr.position]
        super()._publish(msgs)


VARIANTS = {"flow_sign": FlowSign, "names": WrongNames, "no_watchdog": NoWatchdog, "bar": Bar}


if __name__ == "__main__":
    variant = sys.argv[1]
    sys.exit(run_node("plant", VARIANTS[variant], [*SECTIONS, *IN_PROCESS_SECTIONS], SUMMARY,
                      argv=[sys.argv[0], *sys.argv[2:]]))
