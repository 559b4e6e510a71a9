"""The names on the wire: namespace, topics, frame, joint, pressure and flow labels (no ROS).

What the nodes publish and what the tools read of a bag is named here once
(``docs/interfaces.md``): the rclpy glue (:mod:`hpa_ros.topics`, which adds the QoS
profiles), the bag analysis, the driver checker and the benchmarks import these names instead
of writing them again. The nodes live in the namespace ``/hpa`` and use relative topic names,
so ``--ros-args -r __ns:=/other`` remaps them; ``/diagnostics`` and ``/clock`` are absolute by
convention.
"""

from __future__ import annotations

from .sensors import PRESSURE_NAMES

__all__ = [
    "NAMESPACE", "FRAME", "JOINT_STATES", "PRESSURES", "HANDLE_WRENCH", "FLOW_COMMAND",
    "GUIDANCE_FORCE", "CONTROLLER_STATE", "GUIDANCE_STATE", "GROUND_TRUTH", "MARKERS",
    "DIAGNOSTICS", "CLOCK", "JOINT_NAMES", "FLOW_NAMES", "PRESSURE_NAMES", "topic_names",
    "RIG_AGE_KEYS", "CONTROLLER_AGE_KEYS", "PLANT_LOOP_STATUS", "CONTROLLER_LOOP_STATUS",
]

NAMESPACE = "hpa"
#: frame_id of joint_states and handle_wrench (the URDF's base link)
FRAME = "hpa_base"

JOINT_STATES = "joint_states"
PRESSURES = "pressures"
HANDLE_WRENCH = "handle_wrench"
FLOW_COMMAND = "flow_command"
GUIDANCE_FORCE = "guidance_force"
CONTROLLER_STATE = "controller_state"
GUIDANCE_STATE = "guidance_state"
GROUND_TRUTH = "sim/ground_truth"
MARKERS = "markers"
DIAGNOSTICS = "/diagnostics"
CLOCK = "/clock"

#: joint labels of joint_states, guidance_force (effort) and the controller's per-DoF keys
JOINT_NAMES = ("pitch", "reach")
#: labels of flow_command (position field: Q_theta, Q_x [m^3/s])
FLOW_NAMES = ("pitch_flow", "reach_flow")

#: the ``/diagnostics`` status names of the rig node's and the controller's loops
#: (hpa_ros.diagnostics.status_name of the node and "loop"), where the age keys below are
PLANT_LOOP_STATUS, CONTROLLER_LOOP_STATUS = "hpa_plant: loop", "hpa_controller: loop"
#: the rig node's ``/diagnostics`` loop counters of the command each period applied (cumulative
#: since the start): age 0, 1 and >= 2 periods, and none (zero flow)
RIG_AGE_KEYS = ("command age 0 periods (answer to the previous sample)", "command age 1 period",
                "command age >= 2 periods", "command none (zero flow)")
#: the controller's ``/diagnostics`` loop keys of the sample age at its answer (per window):
#: samples, median, p95 and max [ms]
CONTROLLER_AGE_KEYS = ("command age samples", "command age median [ms]",
                       "command age p95 [ms]", "command age max [ms]")

#: the data topics a bag of the suite holds, by short name (ground truth: ``ground_truth``)
_DATA_TOPICS = (JOINT_STATES, PRESSURES, HANDLE_WRENCH, CONTROLLER_STATE, FLOW_COMMAND,
                GUIDANCE_FORCE, GUIDANCE_STATE)


def topic_names(namespace: str = "/" + NAMESPACE) -> dict[str, str]:
    """Absolute topic names of the suite under ``namespace`` (short name → absolute name)."""
    ns = "/" + namespace.strip("/") if namespace.strip("/") else ""
    out = {n: f"{ns}/{n}" for n in _DATA_TOPICS}
    out["ground_truth"] = f"{ns}/{GROUND_TRUTH}"
    return out
