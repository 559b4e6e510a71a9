"""Parameters of the nodes themselves (not of the physics), declared like the core schema.

These settings only exist in the ROS nodes; the offline simulator never uses them, so they
live here and not in :mod:`hpa_core.config`. They are declared and validated with the same
machinery (:func:`hpa_core.params.param`), and registered with the core's loader
(:mod:`hpa_core.loader`, entry-point group ``hpa.parameters``, see ``setup.py``) so that
every tool and node knows them: a file holding them serves the simulator too, and a typo in
one of them is an error everywhere.

* ``autostart``, ``use_sim_time`` (every node): the lifecycle start, rclpy's sim time.
* ``timing.*``  (every node): lock-step or real-time, input age limit, diagnostics period.
* ``plant.*``   (plant node): watchdog, lock-step handshake, markers, debug trajectory dump.
* ``controller.watchdog_timeout``, ``controller.*_source`` (controller node): its watchdog,
  the one source of each input (:mod:`hpa_ros.sources`).
* ``guidance_node.*`` (guidance node): its compute rate in real-time mode, its sources.
* ``safety.*`` (every node): how safety parameters may change while the node is active
  (:mod:`hpa_ros.param_guard`).

``docs/parameters.md`` lists them under "Node settings" (``python -m hpa_core.paramdoc``).
"""

from __future__ import annotations

from dataclasses import dataclass

from hpa_core.loader import Section
from hpa_core.params import param, safety_section

__all__ = ["NodeBaseParams", "TimingParams", "PlantNodeParams", "ControllerNodeParams",
           "GuidanceNodeParams", "SafetyParams", "TIMING_MODES", "node_sections"]

TIMING_MODES = ("realtime", "lockstep")


@dataclass(frozen=True)
class NodeBaseParams:
    """Parameters every node has (top level)."""

    autostart: bool = param(
        "-", "configure and activate at start-up (false: stay unconfigured until a supervisor "
        "or hpa-lifecycle drives the node)", default=True)
    use_sim_time: bool = param(
        "-", "rclpy's own: take time from /clock (lock-step nodes but the plant set it "
        "themselves)", default=False)


@safety_section
@dataclass(frozen=True)
class TimingParams:
    """How the suite keeps time (``timing.*``, shared by every node)."""

    mode: str = param(
        "-", "realtime: wall-clock timer at loop.rate; lockstep: the plant publishes "
        "/clock and advances a period only after the command answering its sample",
        choices=TIMING_MODES, default="realtime")
    max_input_age: float = param(
        "s", "real-time mode: reject an input whose stamp is older than this (0 disables)",
        0, 100, default=0.5)
    diagnostics_period: float = param(
        "s", "period of the /diagnostics status (wall clock)", 0.05, 60, default=1.0)
    future_tolerance: float = param(
        "s", "reject an input stamped more than this ahead of the receiver's clock (clock "
        "offset between machines plus the lock-step /clock lag; same machine: one clock)",
        0, 10, default=0.02)
    guidance_loss_periods: int = param(
        "-", "real-time mode: guidance is lost (F_guide zero, WARN) once no guidance_force "
        "answered the last this many control periods", 1, 100000, default=10)


@dataclass(frozen=True)
class PlantNodeParams:
    """Plant node settings (``plant.*``)."""

    command_timeout: float = param(
        "s", "real-time mode watchdog: integrate with zero flow when the latest valid command "
        "answers a sample older than this", 0, 10, lo_open=True, default=0.05, safety=True)
    marker_rate: float = param(
        "Hz", "rate of /hpa/markers (sim time in lock-step; 0 disables)", 0, 1000,
        default=20.0)
    resend_timeout: float = param(
        "s", "lock-step: re-publish the current sample when no command came within this "
        "wall-clock time (lost first samples, late subscribers)", 0.01, 60, default=0.5)
    wait_subscribers: int = param(
        "-", "start once joint_states, pressures and handle_wrench each have this many "
        "subscriptions and flow_command a publisher (0: start at once)", 0, 100, default=1)
    start_timeout: float = param(
        "s", "give up (exit 1) when the peers do not appear within this time",
        0, 3600, lo_open=True, default=60.0)
    exit_at_end: bool = param(
        "-", "exit (code 0) after loop.duration instead of idling", default=True)
    wait_truth_subscribers: int = param(
        "-", "with wait_subscribers > 0: also wait for this many subscriptions of "
        "/hpa/sim/ground_truth (with ground_truth on) and, in-process, of each loop output "
        "topic (flow_command, controller_state, guidance_*); run_suite.sh sets 1 when "
        "recording", 0, 100, default=0)
    ground_truth: bool = param(
        "-", "publish /hpa/sim/ground_truth every sample: true plant state and the forces no "
        "sensor sees (F_env), for analysis of simulated runs", default=True)
    in_process: bool = param(
        "-", "run the controller (and guidance, with loop.guidance) in this process, "
        "called through the hardware port at the control rate (hpa_core.port_loop); their "
        "topics are still published; no hpa-controller / hpa-guidance needed", default=False)
    slow_clock: bool = param(
        "-", "real-time mode: when the answer to the current sample has not come by the next "
        "tick, hold (simulated time slows, /clock published) instead of integrating the "
        "older command; the real-time factor is reported", default=False)
    command_source: str = param(
        "-", "fully qualified name of the only node whose flow_command is applied; another "
        "flow_command publisher in the graph puts the plant in the safe state (zero flow, "
        "ERROR) while it exists (empty: any publisher, no check)", default="/hpa/controller",
        safety=True)
    command_reject_factor: float = param(
        "-", "a flow command beyond this multiple of a device limit is rejected as out of "
        "range (a fault, not a saturation: the controller never sends more than the limits); "
        "up to it, it is clamped to the limits", 1, 1e6, default=2.0, safety=True)
    source_check_period: float = param(
        "s", "how often the flow_command publishers are read from the graph (wall clock)",
        0.001, 10, default=0.02)
    trajectory_csv: str = param(
        "-", "debug: write every sample's true state and applied command to this CSV file "
        "(empty: off)", default="")


@dataclass(frozen=True)
class ControllerNodeParams:
    """Controller node settings (``controller.*`` beside the gains of the core)."""

    watchdog_timeout: float = param(
        "s", "real-time mode watchdog: command zero flow when no state sample came for this "
        "long", 0, 10, lo_open=True, default=0.05, safety=True)
    sensor_source: str = param(
        "-", "fully qualified name of the only node whose joint_states, pressures and "
        "handle_wrench (and, in lock-step, /clock) are used; another publisher of one of them "
        "puts the controller in the safe state (no command, ERROR naming it) while it exists "
        "(empty: the first publisher in the graph is the source)", default="", safety=True)
    guidance_source: str = param(
        "-", "fully qualified name of the only node whose guidance_force is used (empty: the "
        "first publisher); another publisher: safe state as for sensor_source", default="",
        safety=True)
    source_check_period: float = param(
        "s", "how often the publishers of the inputs are read from the graph (wall clock; "
        "also whenever an input's publisher count changes)", 0.001, 10, default=0.02)


@dataclass(frozen=True)
class GuidanceNodeParams:
    """Guidance node settings (``guidance_node.*``)."""

    rate: float = param(
        "Hz", "real-time mode: guidance compute rate (0: on every new state sample); in "
        "lock-step it answers every state sample", 0, 1e5, default=0.0)
    marker_period: float = param(
        "s", "period of the path and obstacle markers (wall clock; 0 disables)", 0, 3600,
        default=1.0)
    sensor_source: str = param(
        "-", "fully qualified name of the only node whose joint_states, pressures and "
        "handle_wrench (and, in lock-step, /clock) are used; another publisher of one of them "
        "puts the guidance in the safe state (no guidance_force, ERROR naming it) while it "
        "exists (empty: the first publisher in the graph is the source)", default="",
        safety=True)
    controller_source: str = param(
        "-", "fully qualified name of the only node whose controller_state is used (empty: "
        "the first publisher); another publisher: safe state as for sensor_source",
        default="", safety=True)
    source_check_period: float = param(
        "s", "how often the publishers of the inputs are read from the graph (wall clock; "
        "also whenever an input's publisher count changes)", 0.001, 10, default=0.02)


@safety_section
@dataclass(frozen=True)
class SafetyParams:
    """How safety parameters may change at runtime (``safety.*``, every node)."""

    change_envelope: float = param(
        "-", "while the node is active a safety parameter (marked safety in docs/parameters.md:"
        " gains, rho, limits, timeouts) may change by at most this fraction of its value at "
        "activation (0: read-only while active); a timeout may always be shortened; every "
        "change and refusal is logged", 0, 1, default=0.0)


def node_sections() -> list[Section]:
    """The node-only parameter sections (registered with :mod:`hpa_core.loader`)."""
    return [Section("node", NodeBaseParams, "", "Every node (top level)", node=True),
            Section("timing", TimingParams, "timing.", "`timing.*` (every node)", node=True),
            Section("plant", PlantNodeParams, "plant.", "`plant.*` (hpa-plant)", node=True),
            Section("controller_node", ControllerNodeParams, "controller.",
                    "`controller.*` node settings (hpa-controller)", node=True),
            Section("guidance_node", GuidanceNodeParams, "guidance_node.",
                    "`guidance_node.*` (hpa-guidance)", node=True),
            Section("safety", SafetyParams, "safety.", "`safety.*` (every node)", node=True)]
