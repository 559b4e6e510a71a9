"""``hpa-plant``: the simulated HPA as a ROS 2 node, which is the rig node with the sim adapter.

There is one node that plays ``/hpa/plant``: the driver (:mod:`hpa_driver.node`). ``hpa-plant``
is that node with the simulated adapter (:class:`hpa_driver.sim_adapter.SimAdapter`, around
:class:`hpa_core.sim_rig.SimulatedRig`, the object ``simulate()`` drives) and without the
``driver.*`` section, as ros2_control's mock hardware is the hardware interface with a
simulated component. The gate, the watchdog, the lock-step resend, the start handshake, the
in-process loop and the diagnostics are therefore written, reviewed and tested once. What only
a simulator can do is a capability of the simulated adapter (:class:`hpa_core.hardware.
Adapter`): ``plant.slow_clock`` (its time moves only when written), ``/hpa/markers`` (it sees
its true pose) and runtime changes of the rig and of the operator and environment (it
rebuilds its physics).

``ros2 run hpa_plant_node hpa-plant`` and ``hpa-driver -p driver.adapter:=sim`` run the same
node (:class:`hpa_driver.node.PlantNode` is :class:`~hpa_driver.node.DriverNode` with the
adapter pinned); the topics, parameters and diagnostics are those ``docs/interfaces.md`` lists.
"""

from __future__ import annotations

from hpa_driver.node import PlantNode, plant_main

__all__ = ["PlantNode", "main"]


def main() -> int:
    """Console script ``hpa-plant``."""
    return plant_main()


if __name__ == "__main__":
    raise SystemExit(main())
