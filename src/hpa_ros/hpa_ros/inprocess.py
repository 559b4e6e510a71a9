"""ROS side of the in-process loop: publish what :class:`hpa_core.port_loop.PortLoop` computed.

With the controller (and guidance) in the process that owns the hardware port, no message is
on the critical path; the outputs are still published, after the command is written, on the
topics the separate nodes use, so recording, monitoring and the analysis tools see the same
bag (``flow_command``, ``controller_state``, ``guidance_force``, ``guidance_state``, stamped
with the sample they answer). ``controller_state`` and ``guidance_state`` are built only while
someone subscribes to them in real time (each costs a message conversion and a publish per
sample), always in lock-step.

Any node hosting a port uses it: the plant node with ``plant.in_process`` and, later, a
hardware driver node (``docs/driver.md``).
"""

from __future__ import annotations

from builtin_interfaces.msg import Time
from hpa_core.control_loop import LoopStep
from rclpy.node import Node
from sensor_msgs.msg import JointState

from .convert import controller_state, flow_command, guidance_force
from .topics import CONTROLLER_STATE, DATA_QOS, FLOW_COMMAND, GUIDANCE_FORCE, GUIDANCE_STATE

__all__ = ["LoopTopics"]


class LoopTopics:
    """Publishers of the loop's outputs (monitoring and recording only).

    Parameters
    ----------
    node : Node
        The hosting node (its namespace: ``/hpa``).
    guidance : bool
        Also publish ``guidance_force`` and ``guidance_state``.
    always : bool
        Publish the states even without a subscriber (lock-step: a bag must not depend on
        when discovery matched the recorder).

    """

    def __init__(self, node: Node, guidance: bool, always: bool = False):
        self.always = always
        self.pub_flow = node.create_lifecycle_publisher(JointState, FLOW_COMMAND, DATA_QOS)
        self.pub_state = node.create_lifecycle_publisher(JointState, CONTROLLER_STATE, DATA_QOS)
        self.pub_force = self.pub_gstate = None
        if guidance:
            self.pub_force = node.create_lifecycle_publisher(JointState, GUIDANCE_FORCE, DATA_QOS)
            self.pub_gstate = node.create_lifecycle_publisher(JointState, GUIDANCE_STATE, DATA_QOS)

    def subscribed(self, need: int) -> bool:
        """Whether every output topic has ``need`` subscriptions (a recorder before sample 0)."""
        pubs = [p for p in (self.pub_flow, self.pub_state, self.pub_force, self.pub_gstate)
                if p is not None]
        return all(p.get_subscription_count() >= need for p in pubs)

    def publish(self, stamp: Time, step: LoopStep) -> None:
        """Flow command first, then the states (only when subscribed)."""
        self.pub_flow.publish(flow_command(stamp, step.Q[0], step.Q[1]))
        if step.control is not None and (self.always or self.pub_state.get_subscription_count()):
            self.pub_state.publish(controller_state(stamp, step.control.flat()))
        if step.guidance is not None and self.pub_force is not None:
            self.pub_force.publish(guidance_force(stamp, step.F_guide))
            if self.always or self.pub_gstate.get_subscription_count():
                self.pub_gstate.publish(controller_state(stamp, step.guidance.flat()))
