"""Topic names, labels, frames and QoS profiles of the suite (see docs/interfaces.md).

The names are the core's (:mod:`hpa_core.wire`, rclpy-free, re-exported here); this module
adds the QoS profiles. The nodes live in the namespace ``/hpa`` and use relative topic names,
so ``--ros-args -r __ns:=/other`` or ``-r joint_states:=...`` remaps them; ``/diagnostics``
and ``/clock`` are absolute by convention.
"""

from __future__ import annotations

from hpa_core.wire import (
    CLOCK,
    CONTROLLER_STATE,
    DIAGNOSTICS,
    FLOW_COMMAND,
    FLOW_NAMES,
    FRAME,
    GROUND_TRUTH,
    GUIDANCE_FORCE,
    GUIDANCE_STATE,
    HANDLE_WRENCH,
    JOINT_NAMES,
    JOINT_STATES,
    MARKERS,
    NAMESPACE,
    PRESSURE_NAMES,
    PRESSURES,
)
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

__all__ = [
    "NAMESPACE", "FRAME", "JOINT_STATES", "PRESSURES", "HANDLE_WRENCH", "FLOW_COMMAND",
    "GUIDANCE_FORCE", "CONTROLLER_STATE", "GUIDANCE_STATE", "GROUND_TRUTH", "MARKERS", "DIAGNOSTICS", "CLOCK",
    "JOINT_NAMES", "FLOW_NAMES", "PRESSURE_NAMES", "DATA_QOS", "LATCHED_QOS", "CLOCK_QOS",
    "REALTIME_INPUT_QOS", "LOCKSTEP_INPUT_QOS", "input_qos",
]


#: Sensor, command, guidance and controller-state topics: every sample matters (lock-step
#: waits for each one), so reliable, volatile, a deep history for late readers.
DATA_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)
#: Inputs of a real-time control loop: reliable and one deep, so a consumer that fell behind
#: takes the newest sample instead of working through a backlog. The depth is the loop
#: delay of a busy machine: guide_circle in real time on 2 cores (plant, controller, guidance,
#: recorder), three interleaved runs each, measured the controller's sample age at its answer
#: (median) 5.1-8.1 ms with depth 5, 3.9-4.2 ms with 2 and 1.4-2.5 ms with 1, and min S of
#: (57) -4 to -15 J, -0.3 to -2.7 J and 0 to -0.6 J (docs/robustness.md).
REALTIME_INPUT_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                                reliability=ReliabilityPolicy.RELIABLE,
                                durability=DurabilityPolicy.VOLATILE)


#: Inputs of a lock-step node: reliable and keep-all, so that no sample is ever overwritten
#: in the reader's history, however far behind the node falls (the lock-step suite has one
#: sample in flight; a bag replayed to a node at a fixed rate can have thousands).
LOCKSTEP_INPUT_QOS = QoSProfile(history=HistoryPolicy.KEEP_ALL,
                                reliability=ReliabilityPolicy.RELIABLE,
                                durability=DurabilityPolicy.VOLATILE)


def input_qos(lockstep: bool) -> QoSProfile:
    """QoS of a node's data subscriptions: every sample in lock-step, the newest in real time."""
    return LOCKSTEP_INPUT_QOS if lockstep else REALTIME_INPUT_QOS


#: Markers: the last array is what matters; transient-local so a late RViz gets it.
LATCHED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: /clock: reliable publisher, compatible with rclpy's best-effort time-source subscriber.
CLOCK_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                       reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.VOLATILE)
