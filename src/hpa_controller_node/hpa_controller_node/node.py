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

F_guide: only when ``loop.guidance`` is on (otherwise every ``guidance_force`` is
counted ``disabled`` and ignored). In real-time mode the latest valid ``guidance_force``;
guidance is lost (F_guide zero from then on, WARN on /diagnostics) once none answered the
last ``timing.guidance_loss_periods`` samples. In lock-step with ``loop.guidance`` the controller
waits for the ``guidance_force`` stamped like the sample, which reproduces ``simulate()``
(guidance, then controller, in the same sample).

One source per input (:mod:`hpa_ros.sources`): ``joint_states``, ``pressures``,
``handle_wrench`` (and ``/clock`` in lock-step) from ``controller.sensor_source``,
``guidance_force`` from ``controller.guidance_source`` (empty: the first publisher in the
graph). While another publisher of one of them is in the graph the controller is in its
**safe state**: it publishes one zero ``flow_command`` (real time), then answers no sample
(counted ``foreign_source``) and reports ERROR on /diagnostics naming the topic and the
intruder (published at once); when the intruder leaves, it starts afresh from the next
sample.

Watchdog (real-time mode): when no state sample was *completed* for
``controller.watchdog_timeout`` (wall clock; messages that no longer pair by stamp do not
count, and the status names the stream that is off), it publishes zero flow at twice that
rate and reports it on /diagnostics. In
lock-step simulated time only advances when the controller answers, so nothing can be late
and the watchdog is off.

``controller.kind``: ``loop`` (= ``loop.controller``), ``passive``,
``baseline`` or ``none`` (zero flow, no controller_state). Gains (``controller.*``) may be
changed at runtime; they are validated by the core and applied from the next sample.
"""

from __future__ import annotations

import time

from geometry_msgs.msg import WrenchStamped
from hpa_core.control_loop import ControlLoop
from hpa_core.setup_run import RunConfig, make_controller
from hpa_core.wire import CONTROLLER_AGE_KEYS
from hpa_ros.assembler import (
    LOCKSTEP_MAX_PENDING,
    MAX_PENDING,
    RESEND,
    STATE_TOPICS,
    Sample,
    SampleAssembler,
    subscribe_state,
)
from hpa_ros.convert import controller_state, flow_command, ns_to_time
from hpa_ros.diagnostics import (
    ERROR,
    OK,
    WARN,
    Diagnostics,
    InputWatch,
    LatencyMeter,
    RateMeter,
)
from hpa_ros.inputs import InputGate, input_limits
from hpa_ros.loop_report import (
    AgeMeter,
    answer_delay,
    expected_delay,
    expected_lead,
    margin_warning,
)
from hpa_ros.main import HpaNode, run_node
from hpa_ros.parameters import NodeParameters
from hpa_ros.sources import SourceWatch
from hpa_ros.topics import (
    CLOCK,
    CONTROLLER_STATE,
    DATA_QOS,
    FLOW_COMMAND,
    GUIDANCE_FORCE,
    JOINT_NAMES,
    NAMESPACE,
    input_qos,
)
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState

from hpa_ros import sections

SECTIONS = [
    sections.rig(read_only=True),       # the controller's model of the rig
    sections.loop(),                    # the rate, loop.controller, loop.guidance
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
        rig, lp, cp = self.params["rig"], self.params["loop"], self.params["controller"]
        timing = self.params["timing"]
        run = RunConfig(rig, lp, cp)
        self.kind = run.kind
        self.loop = ControlLoop(make_controller(run))
        self.lockstep = timing.mode == "lockstep"
        self.in_qos = input_qos(self.lockstep)
        if self.lockstep and not self.get_parameter("use_sim_time").value:
            self.get_logger().info("lock-step: using the plant's /clock (use_sim_time)")
            self.set_parameters([Parameter("use_sim_time", value=True)])
        self.wait_guidance = self.lockstep and lp.guidance
        self.gate = InputGate(self.get_logger(),
                              0 if self.lockstep else int(timing.max_input_age * 1e9),
                              future_ns=int(timing.future_tolerance * 1e9))
        loss_ns = int(timing.guidance_loss_periods * 1e9 / lp.rate)
        self.samples = SampleAssembler(self.gate, wait_guidance=self.wait_guidance,
                                       max_age_ns=loss_ns, limits=input_limits(rig),
                                       guidance=lp.guidance,
                                       max_pending=LOCKSTEP_MAX_PENDING if self.lockstep
                                       else MAX_PENDING)
        self.guidance_lost_logged = False
        self.cached: tuple[JointState | None, JointState] | None = None
        self.state_published = 0   # controller_state messages published (resends included)
        self.state_unlistened = 0  # samples answered without one: nobody subscribed (real time)
        self.F_E1_at_bound = 0  # samples with F_E1_hat on its projection bound
        self.F_E1_at_bound_reported = 0
        self.layer_active_reported = 0  # passivity-layer samples already reported
        self.clipped = [0, 0]  # samples with the virtual speed clipped, per DoF
        self.clip_samples = 0
        self.tripped = False
        self.restart = False
        self.trips = 0
        self.rate_meter = RateMeter()
        self.compute = LatencyMeter()
        self.cpu0 = (time.process_time(), 0)
        self.last_compute = (0.0, 0.0, 0)
        self.pub_flow = self.create_lifecycle_publisher(JointState, FLOW_COMMAND, DATA_QOS)
        self.pub_state = self.create_lifecycle_publisher(JointState, CONTROLLER_STATE, DATA_QOS)
        self.subs = [
            *subscribe_state(self, self._on_state, self.in_qos),
            self.create_subscription(JointState, GUIDANCE_FORCE, self._on_guidance, self.in_qos),
        ]
        opts = self.params["controller_node"]
        expected = {t: opts.sensor_source for t in STATE_TOPICS}
        if lp.guidance:
            expected[GUIDANCE_FORCE] = opts.guidance_source
        if self.lockstep:
            expected[CLOCK] = opts.sensor_source
        self.sources = SourceWatch.on_node(self, expected, "no command", self._on_source_change,
                                           opts.source_check_period)
        self.pairing = None  # the last pairing problem logged
        self.watchdog = None
        if not self.lockstep:
            self.watchdog = self.create_timer(
                self.params["controller_node"].watchdog_timeout / 2.0, self._watchdog)
        watched = (*STATE_TOPICS, *((GUIDANCE_FORCE,) if lp.guidance else ()))
        self.diag = Diagnostics(self, "hpa_controller", timing.diagnostics_period, self._report,
                                inputs=InputWatch(self.gate, lambda: watched,
                                                  lambda: self.active and self.rate_meter.total > 0))
        self.ages = AgeMeter()  # command ages of the answered samples (real time)
        self.lead_window = [0.0, 0]  # the measured-delay leads of the window [s], and samples
        self.last_lead = 0.0  # their mean over the last window that had samples [s]
        delay = expected_delay(timing.mode, lp.rate)
        lead = cp.pressure_lead
        if cp.pressure_lead_measured and not self.lockstep:  # the lead of the expected delay
            lead += expected_lead(timing.mode, lp.rate)
        warn = margin_warning(cp.delay_margin, delay, cp.passivity_layer.enabled, rate=lp.rate,
                              lead=lead)
        if warn and self.kind == "passive":
            self.get_logger().warning(warn)
        self.get_logger().info(
            f"{timing.mode}: controller {self.kind!r} at {lp.rate:g} Hz"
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
    def _admit(self, topic: str) -> bool:
        """Active and the input's source alone in the graph (else counted, not used)."""
        return self.sources.take(topic, self.gate, self.active)

    def _on_source_change(self) -> None:
        """An input entered or left the safe state: zero flow now, start afresh, report."""
        self.samples.reset()  # nothing of a mixed stream pairs later
        self.cached = None
        self.restart = True
        if self.sources.safe and not self.lockstep:  # (a lifecycle publisher: active only)
            self.pub_flow.publish(flow_command(ns_to_time(self._now_ns()), 0.0, 0.0))
        if getattr(self, "diag", None) is not None:
            self.diag.publish()

    def _on_state(self, topic: str, msg: JointState | WrenchStamped) -> None:
        if not self._admit(topic):
            return
        got = self.samples.state(topic, msg, now_ns=self._now_ns())
        if got is RESEND:
            self._publish_cached()  # lock-step resend of a sample already answered
        elif isinstance(got, Sample):
            self._step(got)

    def _on_guidance(self, msg: JointState) -> None:
        if not self._admit(GUIDANCE_FORCE):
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
            if not self.lockstep and hasattr(ctrl, "measured_delay"):
                # the loop delay of this sample: the periods from its stamp to the rig's first
                # tick after now, where the answer is applied (controller.pressure_lead_measured)
                age = (self._now_ns() - sample.ns) * 1e-9
                ctrl.measured_delay = answer_delay(age, self.params["loop"].rate)
                self.lead_window[0] += ctrl.extra_lead()
                self.lead_window[1] += 1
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
            if state_msg is None:
                self.state_unlistened += 1
        self.cached = (state_msg, flow)
        self._publish_cached()
        self.compute.add(time.perf_counter() - t0)
        if not self.lockstep:
            self.ages.add((self._now_ns() - sample.ns) * 1e-9)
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
        self.diag.publish()  # at once: a dead guidance is reported within the loss window

    def _publish_cached(self) -> None:
        if self.cached is None:
            return
        state_msg, flow = self.cached
        self.pub_flow.publish(flow)  # the critical path first: the plant waits for it
        if state_msg is not None:
            self.pub_state.publish(state_msg)
            self.state_published += 1

    def _last_state_wall(self) -> float | None:
        """Wall time of the last completed sample (else of the first accepted message)."""
        if self.samples.completed_wall is not None:
            return self.samples.completed_wall
        times = [self.gate.last_wall[t] for t in STATE_TOPICS if t in self.gate.last_wall]
        return min(times) if times else None

    def _watchdog(self) -> None:
        if not self.active:
            return
        timeout = self.params["controller_node"].watchdog_timeout
        last = self._last_state_wall()
        if last is not None and time.monotonic() - last <= timeout:
            return
        pairing = self.samples.pairing_problem(timeout)
        if pairing is not None and pairing != self.pairing:
            self.get_logger().error(f"{pairing}: commanding zero flow")
        self.pairing = pairing
        if not self.tripped:
            self.tripped = True
            self.trips += 1
            if last is not None and pairing is None:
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
        safe = self.sources.status("no command")
        if not self.active:
            message = "inactive (lifecycle): answering no samples"
        elif safe is not None:
            level, message = safe
        elif self.tripped and self.pairing is not None:
            level, message = ERROR, f"{self.pairing}: commanding zero flow"
        elif self.tripped:
            level, message = WARN, "watchdog: no state samples, commanding zero flow"
        elif self.samples.guidance_lost:
            level, message = WARN, "guidance lost: F_guide zero"
        elif self.gate.n_rejected:
            level, message = WARN, f"{self.gate.n_rejected} inputs rejected"
        elif self.F_E1_at_bound > self.F_E1_at_bound_reported:
            level, message = WARN, "F_E1_hat at its bound: payload beyond arm.rated_payload"
        self.F_E1_at_bound_reported = self.F_E1_at_bound
        layer = getattr(self.loop.controller, "layer_state", None)  # hpa_core.passivity_layer
        if layer is not None and layer["active"] > self.layer_active_reported and level == OK:
            level, message = WARN, ("passivity layer acting: the loop returned energy to the "
                                    "person (loop delay beyond the tuning's margin?)")
        self.layer_active_reported = 0 if layer is None else layer["active"]
        n_age, a50, a95, amax = self.ages.window()
        cp, rate = self.params["controller"], self.params["loop"].rate
        led, self.lead_window = self.lead_window, [0.0, 0]
        if led[1]:  # the window's mean measured-delay lead (an empty window keeps the last)
            self.last_lead = led[0] / led[1]
        lead = cp.pressure_lead + self.last_lead
        late = (margin_warning(cp.delay_margin, a50 + 0.5 / rate, layer is not None, "measured",
                               rate=rate, lead=lead)
                if n_age and self.kind == "passive" else None)
        if late and level == OK:
            level, message = WARN, late
        kv = [
            ("mode", "lockstep" if self.lockstep else "realtime"),
            ("lifecycle", self.state_label),
            ("controller", self.kind),
            ("rate achieved [Hz]", f"{rate:.1f}"),
            ("samples answered", str(self.rate_meter.total)),
            ("controller_state published", str(self.state_published)),
            ("controller_state not published (no subscriber)", str(self.state_unlistened)),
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
            *zip(CONTROLLER_AGE_KEYS, (str(n_age), f"{a50 * 1e3:.3f}", f"{a95 * 1e3:.3f}",
                                       f"{amax * 1e3:.3f}"), strict=True),
            ("delay margin of the tuning [ms]", f"{cp.delay_margin * 1e3:.3f}"),
            ("pressure lead mean [ms]", f"{lead * 1e3:.3f}"),
            ("passivity layer", "off" if layer is None else "on"),
            *(() if layer is None else (
                ("passivity layer observed energy [J]", f"{layer['energy']:.4g}"),
                ("passivity layer activity", f"{layer['kappa']:.3f}"),
                ("passivity layer active samples", str(layer["active"])),
                ("passivity layer work [J]", f"{layer['dissipated']:.4g}"))),
            *self.sources.key_values(),
            *((f"virtual speed clipped [%] {j}",
               f"{100.0 * self.clipped[i] / max(self.clip_samples, 1):.2f}")
              for i, j in enumerate(JOINT_NAMES)),
            *self.gate.key_values(),
        ]
        return level, message, kv


def main() -> int:
    """Console script ``hpa-controller``."""
    return run_node("controller", ControllerNode, SECTIONS, SUMMARY)


if __name__ == "__main__":
    raise SystemExit(main())
