"""``hpa-controller``: the virtual-coordination controller (or the baseline) as a ROS 2 node.

On every state sample, i.e. once ``joint_states``, ``pressures`` and ``handle_wrench`` of
the same stamp have arrived (paired by :class:`hpa_ros.assembler.SampleAssembler`), it runs
the controller step of :class:`hpa_core.control_loop.ControlLoop` and publishes
``flow_command`` and then ``controller_state``, both stamped with the sample's stamp (the
command first: the plant waits for it). ``controller_state`` and its storage function W are
computed in real-time mode only while someone subscribes to it (a recorder, the guidance
node, a monitor); in lock-step always, so that a bag does not depend on discovery timing.

Lifecycle: configure loads and validates the parameters and builds the controller;
activate starts answering samples; deactivate publishes one zero ``flow_command`` (stamped
now; real-time mode only: in lock-step the plant does not advance without an answer) and then
answers nothing until activated again (the controller restarts from the next sample).

F_guide: only when ``scenario.sim.guidance`` is on (otherwise every ``guidance_force`` is
counted ``disabled`` and ignored). In real-time mode the latest valid ``guidance_force``;
guidance is lost (F_guide zero from then on, WARN on /diagnostics) once none answered the
last ``timing.guidance_loss_periods`` samples. In lock-step with ``scenario.sim.guidance`` the controller
waits for the ``guidance_force`` stamped like the sample, which reproduces ``simulate()``
(guidance, then controller, in the same sample).

Watchdog (real-time mode): when no state sample came for ``controller.watchdog_timeout``
(wall clock), it publishes zero flow at twice that rate and reports it on /diagnostics. In
lock-step simulated time only advances when the controller answers, so nothing can be late
and the watchdog is off.

``controller.kind``: ``scenario`` (= ``scenario.sim.controller``), ``passive``,
``baseline`` or ``none`` (zero flow, no controller_state). Gains (``controller.*``) may be
changed at runtime; they are validated by the core and applied from the next sample.
"""

from __future__ import annotations

import time

from geometry_msgs.msg import WrenchStamped
from hpa_core.control_loop import ControlLoop
from hpa_core.setup_run import RunConfig, make_controller
from hpa_ros.assembler import RESEND, STATE_TOPICS, Sample, SampleAssembler
from hpa_ros.convert import controller_state, flow_command, ns_to_time
from hpa_ros.diagnostics import OK, WARN, Diagnostics, InputWatch, LatencyMeter, RateMeter
from hpa_ros.inputs import InputGate, input_limits
from hpa_ros.main import HpaNode, run_node
from hpa_ros.parameters import NodeParameters
from hpa_ros.topics import (
    CONTROLLER_STATE,
    DATA_QOS,
    FLOW_COMMAND,
    GUIDANCE_FORCE,
    HANDLE_WRENCH,
    JOINT_STATES,
    NAMESPACE,
    PRESSURES,
    input_qos,
)
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState

from hpa_ros import sections

SECTIONS = [
    sections.rig(read_only=True),       # the controller's model of the rig
    sections.scenario(read_only=True),  # control rate, sim.controller, sim.guidance
    sections.controller(read_only=lambda n: n == "controller.kind"),
    sections.controller_node(),
    sections.timing(),
    sections.safety(),
]

SUMMARY = ("HPA controller: the paper's virtual-coordination passivity-based controller "
           "(or the direct-force baseline) from hpa_core, on every state sample.")


class ControllerNode(HpaNode):
    """The controller node (see the module docstring)."""

    def __init__(self) -> None:
        super().__init__("controller", namespace=NAMESPACE)

    # ------------------------------------------------------------------ lifecycle ------
    def configure(self) -> None:
        """Load and validate the parameters; build the controller and the entities."""
        self.params = NodeParameters(self, SECTIONS, on_change=self._reconfigure)
        rig, sc, cp = self.params["rig"], self.params["scenario"], self.params["controller"]
        timing = self.params["timing"]
        run = RunConfig(rig, sc, cp)
        self.kind = run.kind
        self.loop = ControlLoop(make_controller(run))
        self.lockstep = timing.mode == "lockstep"
        self.in_qos = input_qos(self.lockstep)
        if self.lockstep and not self.get_parameter("use_sim_time").value:
            self.get_logger().info("lock-step: using the plant's /clock (use_sim_time)")
            self.set_parameters([Parameter("use_sim_time", value=True)])
        self.wait_guidance = self.lockstep and sc.sim.guidance
        self.gate = InputGate(self.get_logger(),
                              0 if self.lockstep else int(timing.max_input_age * 1e9),
                              future_ns=int(timing.future_tolerance * 1e9))
        loss_ns = int(timing.guidance_loss_periods * 1e9 / sc.sim.control_rate)
        self.samples = SampleAssembler(self.gate, wait_guidance=self.wait_guidance,
                                       max_age_ns=loss_ns, limits=input_limits(rig),
                                       guidance=sc.sim.guidance)
        self.guidance_lost_logged = False
        self.cached: tuple[JointState | None, JointState] | None = None
        self.F_E1_at_bound = 0  # samples with F_E1_hat on its projection bound
        self.F_E1_at_bound_reported = 0
        self.clipped = [0, 0]  # samples with the virtual speed clipped, per DoF
        self.clip_samples = 0
        self.tripped = False
        self.restart = False
        self.trips = 0
        self.rate_meter = RateMeter()
        self.compute = LatencyMeter()
        self.cpu0 = (time.process_time(), 0)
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
            self.watchdog = self.create_timer(
                self.params["controller_node"].watchdog_timeout / 2.0, self._watchdog)
        watched = (*STATE_TOPICS, *((GUIDANCE_FORCE,) if sc.sim.guidance else ()))
        self.diag = Diagnostics(self, "hpa_controller", timing.diagnostics_period, self._report,
                                inputs=InputWatch(self.gate, lambda: watched,
                                                  lambda: self.active and self.rate_meter.total > 0))
        self.get_logger().info(
            f"{timing.mode}: controller {self.kind!r} at {sc.sim.control_rate:g} Hz"
            f"{', waits for guidance_force' if self.wait_guidance else ''}")

    def activate(self) -> None:
        """Answer samples from now on."""
        self.cached = None

    def deactivate(self) -> None:
        """Real time: publish one zero flow command; answer nothing until activated."""
        # zero flow and hold: in real time a driver (or the plant) gets one zero command now;
        # in lock-step the plant advances only on an answer, so simulated time just stops
        if not self.lockstep:
            self.pub_flow.publish(flow_command(ns_to_time(self._now_ns()), 0.0, 0.0))
        self.restart = True  # the machine may move while we are inactive: start afresh

    def cleanup(self) -> None:
        """Stop validating parameter changes."""
        self.params.close()

    # ------------------------------------------------------------------ parameters -----
    def _reconfigure(self, changed: dict[str, object]) -> None:
        if "controller" in changed and self.loop.controller is not None:
            self.loop.controller.params = changed["controller"]

    def _now_ns(self) -> int:
        return self.get_clock().now().nanoseconds

    # ------------------------------------------------------------------ inputs ----------
    def _on_state(self, topic: str, msg: JointState | WrenchStamped) -> None:
        if not self.active:
            self.gate.count(topic, "inactive")
            return
        got = self.samples.state(topic, msg, now_ns=self._now_ns())
        if got is RESEND:
            self._publish_cached()  # lock-step resend of a sample already answered
        elif isinstance(got, Sample):
            self._step(got)

    def _on_guidance(self, msg: JointState) -> None:
        if not self.active:
            self.gate.count(GUIDANCE_FORCE, "inactive")
            return
        got = self.samples.guidance(msg, now_ns=self._now_ns())
        if got is not None:
            self._step(got)

    # ------------------------------------------------------------------ control ---------
    def _step(self, sample: Sample) -> None:
        t0 = time.perf_counter()
        stamp = ns_to_time(sample.ns)
        if self.loop.controller is None:
            state_msg = None
            flow = flow_command(stamp, 0.0, 0.0)
        else:
            if self.tripped or self.restart:
                # the machine moved under zero flow while no samples came (or while we were
                # inactive): the virtual inertia, F_E1_hat and the P_d derivative filter are
                # stale; start afresh from this sample (q_v = q, q̇_v = q̇)
                self.loop.reset()
                self.restart = False
            ctrl = self.loop.controller
            # real time: W (the storage function, ≈ 4× the step's cost) and controller_state
            # only for a listener; lock-step always (a bag's content must not depend on when
            # discovery matched the recorder)
            listened = self.lockstep or self.pub_state.get_subscription_count() > 0
            if hasattr(ctrl, "compute_storage"):
                ctrl.compute_storage = listened
            out = self.loop.control(sample.measurement, sample.F_guide)
            if self.samples.guidance_lost != self.guidance_lost_logged:
                self._log_guidance_loss()
            self.clip_samples += 1
            for i in range(2):
                self.clipped[i] += out.qd_v_clipped[i] > 0.5
            if any(out.F_E1_at_bound):
                self.F_E1_at_bound += 1
                if self.F_E1_at_bound == 1:
                    self.get_logger().warning(
                        "F_E1_hat reached its projection bound: the payload exceeds "
                        "arm.rated_payload, V_E cannot converge (the virtual coordinate drifts)")
            flow = flow_command(stamp, out.Q_theta, out.Q_x)
            state_msg = controller_state(stamp, out.flat()) if listened else None
        self.cached = (state_msg, flow)
        self._publish_cached()
        self.compute.add(time.perf_counter() - t0)
        self.rate_meter.tick()
        if self.tripped:
            self.tripped = False
            self.get_logger().info("state samples are back: watchdog released")

    def _log_guidance_loss(self) -> None:
        self.guidance_lost_logged = self.samples.guidance_lost
        if self.guidance_lost_logged:
            n = self.params["timing"].guidance_loss_periods
            self.get_logger().warning(f"guidance lost: no guidance_force for {n} samples, "
                                      "F_guide zero")
        else:
            self.get_logger().info("guidance is back")

    def _publish_cached(self) -> None:
        if self.cached is None:
            return
        state_msg, flow = self.cached
        self.pub_flow.publish(flow)  # the critical path first: the plant waits for it
        if state_msg is not None:
            self.pub_state.publish(state_msg)

    def _last_state_wall(self) -> float | None:
        times = [self.gate.last_wall[t] for t in STATE_TOPICS if t in self.gate.last_wall]
        return max(times) if times else None

    def _watchdog(self) -> None:
        if not self.active:
            return
        timeout = self.params["controller_node"].watchdog_timeout
        last = self._last_state_wall()
        if last is not None and time.monotonic() - last <= timeout:
            return
        if not self.tripped:
            self.tripped = True
            self.trips += 1
            if last is not None:
                self.get_logger().warning(
                    f"no state sample for controller.watchdog_timeout = {timeout:g} s: "
                    "commanding zero flow")
        self.pub_flow.publish(flow_command(ns_to_time(self._now_ns()), 0.0, 0.0))

    # ------------------------------------------------------------------ diagnostics -----
    def _report(self):
        rate = self.rate_meter.rate()
        mean, mx, cnt = self.compute.window()
        if cnt:
            self.last_compute = (mean, mx, cnt)
        cpu, n = time.process_time(), self.rate_meter.total
        cpu_sample = (cpu - self.cpu0[0]) / (n - self.cpu0[1]) if n > self.cpu0[1] else 0.0
        self.cpu0 = (cpu, n)
        level, message = OK, "running"
        if not self.active:
            message = "inactive (lifecycle): answering no samples"
        elif self.tripped:
            level, message = WARN, "watchdog: no state samples, commanding zero flow"
        elif self.samples.guidance_lost:
            level, message = WARN, "guidance lost: F_guide zero"
        elif self.gate.n_rejected:
            level, message = WARN, f"{self.gate.n_rejected} inputs rejected"
        elif self.F_E1_at_bound > self.F_E1_at_bound_reported:
            level, message = WARN, "F_E1_hat at its bound: payload beyond arm.rated_payload"
        self.F_E1_at_bound_reported = self.F_E1_at_bound
        kv = [
            ("mode", "lockstep" if self.lockstep else "realtime"),
            ("lifecycle", self.state_label),
            ("controller", self.kind),
            ("rate achieved [Hz]", f"{rate:.1f}"),
            ("samples answered", str(self.rate_meter.total)),
            ("compute mean [ms]", f"{self.last_compute[0] * 1e3:.3f}"),
            ("compute max [ms]", f"{self.last_compute[1] * 1e3:.3f}"),
            ("process CPU per sample [us]", f"{cpu_sample * 1e6:.1f}"),
            ("watchdog", "tripped" if self.tripped else ("off" if self.lockstep else "ok")),
            ("watchdog trips", str(self.trips)),
            ("incomplete samples dropped", str(self.samples.incomplete)),
            ("resent answers", str(self.samples.resent)),
            ("stale guidance ignored", str(self.samples.stale_guidance)),
            ("guidance", "off" if not self.samples.guidance_enabled
             else ("lost" if self.samples.guidance_lost else "ok")),
            ("guidance losses", str(self.samples.guidance_losses)),
            ("F_E1_hat at bound samples", str(self.F_E1_at_bound)),
            *((f"virtual speed clipped [%] {j}",
               f"{100.0 * self.clipped[i] / max(self.clip_samples, 1):.2f}")
              for i, j in enumerate(("pitch", "reach"))),
            *self.gate.key_values(),
        ]
        return level, message, kv


def main() -> int:
    """Console script ``hpa-controller``."""
    return run_node("controller", ControllerNode, SECTIONS, SUMMARY)


if __name__ == "__main__":
    raise SystemExit(main())
