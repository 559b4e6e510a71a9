"""``hpa-controller``: the virtual-coordination controller (or the baseline) as a ROS 2 node.

On every state sample, i.e. once ``joint_states``, ``pressures`` and ``handle_wrench`` of
the same stamp have arrived (the plant publishes the three together), it runs one
``step(measurement, F_guide)`` of the core controller and publishes ``controller_state`` and
then ``flow_command``, both stamped with the sample's stamp.

F_guide: in real-time mode the latest valid ``guidance_force`` (zero when none, or older
than ``timing.max_input_age``). In lock-step with ``scenario.sim.guidance`` the controller
waits for the ``guidance_force`` stamped like the sample, which reproduces ``simulate()``
(guidance, then controller, in the same sample).

Watchdog (real-time mode): when no state sample came for ``controller.watchdog_timeout``
(node clock), it publishes zero flow at twice that rate and reports it on /diagnostics. In
lock-step simulated time only advances when the controller answers, so nothing can be late
and the watchdog is off.

``controller.kind``: ``scenario`` (= ``scenario.sim.controller``), ``passive``,
``baseline`` or ``none`` (zero flow, no controller_state). Gains (``controller.*``) may be
changed at runtime; they are validated by the core and applied from the next sample.
"""

from __future__ import annotations

import time
from typing import Any

from geometry_msgs.msg import WrenchStamped
from hpa_core.setup_run import RunConfig, make_controller
from hpa_ros.convert import (
    controller_state,
    flow_command,
    labelled_values,
    msgs_to_measurement,
    ns_to_time,
    time_to_ns,
)
from hpa_ros.diagnostics import OK, WARN, Diagnostics, LatencyMeter, RateMeter
from hpa_ros.inputs import InputGate, joint_state_problem, labelled_problem, wrench_problem
from hpa_ros.main import HpaNode, run_node
from hpa_ros.parameters import NodeParameters
from hpa_ros.sections import effective_controller_kind
from hpa_ros.topics import (
    CONTROLLER_STATE,
    DATA_QOS,
    FLOW_COMMAND,
    GUIDANCE_FORCE,
    HANDLE_WRENCH,
    JOINT_NAMES,
    JOINT_STATES,
    NAMESPACE,
    PRESSURE_NAMES,
    PRESSURES,
    input_qos,
)
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState

from hpa_ros import sections

SECTIONS = [
    sections.rig(read_only=True),       # the controller's model of the rig
    sections.scenario(read_only=True),  # control rate, sim.controller, sim.guidance
    sections.controller(read_only=lambda n: n in ("controller.watchdog_timeout",
                                                  "controller.kind")),
    sections.timing(),
]

SUMMARY = ("HPA controller: the paper's virtual-coordination passivity-based controller "
           "(or the direct-force baseline) from hpa_core, on every state sample.")

STATE_TOPICS = (JOINT_STATES, PRESSURES, HANDLE_WRENCH)
PROBLEMS = {
    JOINT_STATES: joint_state_problem,
    PRESSURES: lambda m: labelled_problem(m, PRESSURE_NAMES, "position",
                                          empty_ok=("velocity", "effort")),
    HANDLE_WRENCH: wrench_problem,
    GUIDANCE_FORCE: lambda m: labelled_problem(m, JOINT_NAMES, "effort",
                                               empty_ok=("position", "velocity")),
}
MAX_PENDING = 64


class ControllerNode(HpaNode):
    """The controller node (see the module docstring)."""

    def __init__(self) -> None:
        super().__init__("controller", namespace=NAMESPACE)
        self.params = NodeParameters(self, SECTIONS, on_change=self._reconfigure)
        rig, sc, cp = self.params["rig"], self.params["scenario"], self.params["controller"]
        timing = self.params["timing"]
        self.kind = effective_controller_kind(self.params)
        run = RunConfig(rig, sc, cp, {})
        self.ctrl = make_controller(run, self.kind)
        self.lockstep = timing.mode == "lockstep"
        self.in_qos = input_qos(self.lockstep)
        if self.lockstep and not self.get_parameter("use_sim_time").value:
            self.get_logger().info("lock-step: using the plant's /clock (use_sim_time)")
            self.set_parameters([Parameter("use_sim_time", value=True)])
        self.wait_guidance = self.lockstep and sc.sim.guidance
        self.max_age_ns = int(timing.max_input_age * 1e9)
        self.gate = InputGate(self.get_logger(), 0 if self.lockstep else self.max_age_ns)
        self.pending: dict[int, dict[str, Any]] = {}
        self.last_ns: int | None = None
        self.cached: tuple[Any, ...] = ()
        self.guide: tuple[int, tuple[float, float]] | None = None  # realtime: latest
        self.guide_stale = 0
        self.F_E1_at_bound = 0  # samples with F_E1_hat on its projection bound
        self.F_E1_at_bound_reported = 0
        self.incomplete = 0
        self.resent = 0
        self.last_state_ns: int | None = None
        self.tripped = False
        self.trips = 0
        self.rate_meter = RateMeter()
        self.compute = LatencyMeter()
        self.last_compute = (0.0, 0.0, 0)
        self.pub_flow = self.create_publisher(JointState, FLOW_COMMAND, DATA_QOS)
        self.pub_state = self.create_publisher(JointState, CONTROLLER_STATE, DATA_QOS)
        self.subs = [
            self.create_subscription(JointState, JOINT_STATES,
                                     lambda m: self._on_state(JOINT_STATES, m), self.in_qos),
            self.create_subscription(JointState, PRESSURES,
                                     lambda m: self._on_state(PRESSURES, m), self.in_qos),
            self.create_subscription(WrenchStamped, HANDLE_WRENCH,
                                     lambda m: self._on_state(HANDLE_WRENCH, m), self.in_qos),
            self.create_subscription(JointState, GUIDANCE_FORCE, self._on_guidance, self.in_qos),
        ]
        self.watchdog = None
        if not self.lockstep:
            self.watchdog = self.create_timer(cp.watchdog_timeout / 2.0, self._watchdog)
        self.diag = Diagnostics(self, "hpa controller", timing.diagnostics_period, self._report)
        self.get_logger().info(
            f"{timing.mode}: controller {self.kind!r} at {sc.sim.control_rate:g} Hz"
            f"{', waits for guidance_force' if self.wait_guidance else ''}")

    # ------------------------------------------------------------------ parameters -----
    def _reconfigure(self, changed: dict[str, Any]) -> None:
        if "controller" in changed and self.ctrl is not None:
            self.ctrl.params = changed["controller"]

    def _now_ns(self) -> int:
        return self.get_clock().now().nanoseconds

    # ------------------------------------------------------------------ inputs ----------
    def _on_state(self, topic: str, msg: Any) -> None:
        now = self._now_ns()
        reason = self.gate.check(topic, msg, PROBLEMS[topic], now_ns=now)
        ns = time_to_ns(msg.header.stamp)
        if reason == "duplicate" and topic == JOINT_STATES and ns == self.last_ns:
            self.resent += 1
            self._publish_cached()  # lock-step resend of a sample already answered
            return
        if reason is not None:
            return
        self.last_state_ns = now
        if self.last_ns is not None and ns <= self.last_ns:
            self.gate.rejected[topic]["out_of_order"] += 1
            return
        self.pending.setdefault(ns, {})[topic] = msg
        self._try(ns)

    def _on_guidance(self, msg: JointState) -> None:
        reason = self.gate.check(GUIDANCE_FORCE, msg, PROBLEMS[GUIDANCE_FORCE],
                                 now_ns=self._now_ns())
        if reason is not None:
            return
        ns = time_to_ns(msg.header.stamp)
        F = labelled_values(msg, JOINT_NAMES, "effort")
        if not self.wait_guidance:
            self.guide = (ns, (F[0], F[1]))
            return
        if self.last_ns is not None and ns <= self.last_ns:
            return
        self.pending.setdefault(ns, {})[GUIDANCE_FORCE] = (F[0], F[1])
        self._try(ns)

    def _try(self, ns: int) -> None:
        entry = self.pending[ns]
        if any(t not in entry for t in STATE_TOPICS):
            self._trim()
            return
        if self.wait_guidance and GUIDANCE_FORCE not in entry:
            return
        for old in [k for k in self.pending if k <= ns]:
            if old != ns:
                self.incomplete += 1
            del self.pending[old]
        self._step(ns, entry)

    def _trim(self) -> None:
        while len(self.pending) > MAX_PENDING:
            del self.pending[min(self.pending)]
            self.incomplete += 1

    # ------------------------------------------------------------------ control ---------
    def _guidance_force(self, ns: int, entry: dict[str, Any]) -> tuple[float, float]:
        if self.wait_guidance:
            return entry[GUIDANCE_FORCE]
        if self.guide is None:
            return (0.0, 0.0)
        g_ns, F = self.guide
        if self.max_age_ns > 0 and ns - g_ns > self.max_age_ns:
            self.guide_stale += 1
            return (0.0, 0.0)
        return F

    def _step(self, ns: int, entry: dict[str, Any]) -> None:
        t0 = time.perf_counter()
        meas = msgs_to_measurement(entry[JOINT_STATES], entry[PRESSURES], entry[HANDLE_WRENCH])
        F_guide = self._guidance_force(ns, entry)
        stamp = ns_to_time(ns)
        if self.ctrl is None:
            state_msg = None
            flow = flow_command(stamp, 0.0, 0.0)
        else:
            if self.tripped:
                # the machine moved under zero flow while no samples came: the virtual
                # inertia, F_E1_hat and the P_d derivative filter are stale; start afresh
                # from this sample (q_v = q, q̇_v = q̇) instead of integrating across the gap
                self.ctrl.reset()
            out = self.ctrl.step(meas, F_guide)
            if any(getattr(out, "F_E1_at_bound", (0.0, 0.0))):
                self.F_E1_at_bound += 1
                if self.F_E1_at_bound == 1:
                    self.get_logger().warning(
                        "F_E1_hat reached its projection bound: the payload exceeds "
                        "arm.rated_payload, V_E cannot converge (the virtual coordinate drifts)")
            state_msg = controller_state(stamp, out.flat())
            flow = flow_command(stamp, out.Q_theta, out.Q_x)
        self.cached = (state_msg, flow)
        self.last_ns = ns
        self._publish_cached()
        self.compute.add(time.perf_counter() - t0)
        self.rate_meter.tick()
        if self.tripped:
            self.tripped = False
            self.get_logger().info("state samples are back: watchdog released")

    def _publish_cached(self) -> None:
        if not self.cached:
            return
        state_msg, flow = self.cached
        if state_msg is not None:
            self.pub_state.publish(state_msg)
        self.pub_flow.publish(flow)

    def _watchdog(self) -> None:
        now = self._now_ns()
        timeout = self.params["controller"].watchdog_timeout
        if self.last_state_ns is not None and now - self.last_state_ns <= timeout * 1e9:
            return
        if not self.tripped:
            self.tripped = True
            self.trips += 1
            if self.last_state_ns is not None:
                self.get_logger().warning(
                    f"no state sample for controller.watchdog_timeout = {timeout:g} s: "
                    "commanding zero flow")
        self.pub_flow.publish(flow_command(ns_to_time(now), 0.0, 0.0))

    # ------------------------------------------------------------------ diagnostics -----
    def _report(self):
        rate = self.rate_meter.rate()
        mean, mx, cnt = self.compute.window()
        if cnt:
            self.last_compute = (mean, mx, cnt)
        level, message = OK, "running"
        if self.tripped:
            level, message = WARN, "watchdog: no state samples, commanding zero flow"
        elif self.gate.n_rejected:
            level, message = WARN, f"{self.gate.n_rejected} inputs rejected"
        elif self.F_E1_at_bound > self.F_E1_at_bound_reported:
            level, message = WARN, "F_E1_hat at its bound: payload beyond arm.rated_payload"
        self.F_E1_at_bound_reported = self.F_E1_at_bound
        kv = [
            ("mode", "lockstep" if self.lockstep else "realtime"),
            ("controller", self.kind),
            ("rate achieved [Hz]", f"{rate:.1f}"),
            ("samples answered", str(self.rate_meter.total)),
            ("compute mean [ms]", f"{self.last_compute[0] * 1e3:.3f}"),
            ("compute max [ms]", f"{self.last_compute[1] * 1e3:.3f}"),
            ("watchdog", "tripped" if self.tripped else ("off" if self.lockstep else "ok")),
            ("watchdog trips", str(self.trips)),
            ("incomplete samples dropped", str(self.incomplete)),
            ("resent answers", str(self.resent)),
            ("stale guidance ignored", str(self.guide_stale)),
            ("F_E1_hat at bound samples", str(self.F_E1_at_bound)),
            *self.gate.key_values(),
        ]
        return level, message, kv


def main() -> int:
    """Console script ``hpa-controller``."""
    return run_node("controller", ControllerNode, SECTIONS, SUMMARY)


if __name__ == "__main__":
    raise SystemExit(main())

