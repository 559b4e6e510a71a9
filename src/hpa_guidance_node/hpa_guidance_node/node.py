"""``hpa-guidance``: passive velocity field control and obstacle avoidance as a ROS 2 node.

It runs the guidance step of :class:`hpa_core.control_loop.ControlLoop` around
:class:`hpa_core.guidance.Guidance`: from each state sample (joint_states, pressures and
handle_wrench of one stamp, paired by :class:`hpa_ros.assembler.SampleAssembler` as in the
controller) and the controller's previous output, handed over to the loop
(:meth:`ControlLoop.hand_over`: ``controller_state`` keys ``V_L_0``, ``V_L_1`` and, in
lock-step, ``qd_v_next_0/1``, from which the loop forms this sample's V_L exactly as
``simulate()`` does; the measured q̇ before the first one) it computes F_guide
and publishes ``guidance_force`` (stamped like the sample), ``guidance_state`` (the
``GuidanceOutput.flat()`` values) and, periodically, the path and obstacle markers.

Timing:

* ``lockstep``: it answers every sample and, except for the first one, waits for the
  ``controller_state`` stamped like the previous sample it answered (unless the controller
  kind is ``none``), so V_L is exactly the one ``simulate()`` uses.
* ``realtime``: it computes at ``guidance_node.rate`` (0: on every new sample) with the
  latest V_L (the measured q̇ when the last controller_state is older than
  ``timing.max_input_age``).

One source per input (:mod:`hpa_ros.sources`): ``joint_states``, ``pressures``,
``handle_wrench`` (and ``/clock`` in lock-step) from ``guidance_node.sensor_source``,
``controller_state`` from ``guidance_node.controller_source`` (empty: the first publisher in
the graph). While another publisher of one of them is in the graph the guidance is in its
**safe state**: it publishes no ``guidance_force`` (the controller then loses guidance and
uses F_guide = 0), counts the messages ``foreign_source`` and reports ERROR on /diagnostics
naming the topic and the intruder (published at once); the flywheel restarts when the
intruder leaves.

Lifecycle: configure loads and validates the parameters and builds the guidance; activate
starts answering samples and publishing markers; deactivate stops answering (the controller
then commands zero flow by its own deactivation or watchdog), and the flywheel restarts
at the next activation.

Guidance parameters (``guidance.*``) may change at runtime; the core validates them (e.g. Ē
against the workspace) and the flywheel restarts.
"""

from __future__ import annotations

from geometry_msgs.msg import WrenchStamped
from hpa_core.control_loop import ControlLoop, GuidanceLike
from hpa_core.guidance_config import GuidanceParams
from hpa_core.setup_run import RunConfig, build_guidance
from hpa_ros.assembler import (
    LOCKSTEP_MAX_PENDING,
    MAX_PENDING,
    RESEND,
    STATE_TOPICS,
    Sample,
    SampleAssembler,
    subscribe_state,
)
from hpa_ros.convert import (
    controller_state,
    guidance_force,
    labelled_values,
    ns_to_time,
    time_to_ns,
)
from hpa_ros.diagnostics import OK, WARN, Diagnostics, InputWatch, RateMeter, steady_clock
from hpa_ros.inputs import InputGate, controller_state_problem, input_limits
from hpa_ros.main import HpaNode, run_node
from hpa_ros.markers import circle_markers, path_marker
from hpa_ros.parameters import NodeParameters
from hpa_ros.sources import SourceWatch
from hpa_ros.topics import (
    CLOCK,
    CONTROLLER_STATE,
    DATA_QOS,
    GUIDANCE_FORCE,
    GUIDANCE_STATE,
    LATCHED_QOS,
    MARKERS,
    NAMESPACE,
    input_qos,
)
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from visualization_msgs.msg import MarkerArray

from hpa_ros import sections

SECTIONS = [
    sections.rig(read_only=True),
    sections.loop(),
    sections.controller(read_only=True),
    sections.guidance(),
    sections.guidance_node(),
    sections.timing(),
    sections.safety(),
]

SUMMARY = ("HPA guidance: passive velocity field control with a virtual flywheel and "
           "obstacle avoidance (hpa_core.guidance); publishes the guidance force.")

V_L_NAMES = ("V_L_0", "V_L_1")
PATH_POINTS = 120


def path_points(p: GuidanceParams) -> list[tuple[float, float]]:
    """Points (tip X, Y) [m] of the guidance path (the field's own, smoothed), closed, for drawing."""
    from hpa_core.fields import field_from_params

    pts = [(float(X), float(Y)) for X, Y in field_from_params(p).path_points(PATH_POINTS)]
    return [*pts, pts[0]]


class GuidanceNode(HpaNode):
    """The guidance node (see the module docstring)."""

    def __init__(self) -> None:
        super().__init__("guidance", namespace=NAMESPACE)

    # ------------------------------------------------------------------ lifecycle ------
    def configure(self) -> None:
        """Load and validate the parameters; build the guidance and the entities."""
        self.params = NodeParameters(self, SECTIONS, on_change=self._reconfigure)
        lp, timing = self.params["loop"], self.params["timing"]
        self.dt = lp.dt
        self.loop = ControlLoop(None, self._make(self.params["guidance"]))
        self.lockstep = timing.mode == "lockstep"
        self.in_qos = input_qos(self.lockstep)
        if self.lockstep and not self.get_parameter("use_sim_time").value:
            self.get_logger().info("lock-step: using the plant's /clock (use_sim_time)")
            self.set_parameters([Parameter("use_sim_time", value=True)])
        run = RunConfig(self.params["rig"], lp, self.params["controller"])
        self.wait_v_l = self.lockstep and run.kind != "none"
        self.max_age_ns = int(timing.max_input_age * 1e9)
        self.gate = InputGate(self.get_logger(), 0 if self.lockstep else self.max_age_ns,
                              future_ns=int(timing.future_tolerance * 1e9))
        self.limits = input_limits(self.params["rig"])
        self.samples = SampleAssembler(
            self.gate, limits=self.limits, guidance=False,
            max_pending=LOCKSTEP_MAX_PENDING if self.lockstep else MAX_PENDING)
        self.v_l: dict[int, tuple[float, float]] = {}   # controller_state stamp -> V_L
        # controller_state stamp -> the controller's next q̇_v (lock-step: this sample's V_L)
        self.qd_v_next: dict[int, tuple[float, float]] = {}
        self.latest_v_l: tuple[int, tuple[float, float]] | None = None
        self.last_ns: int | None = None   # the last sample answered
        self.latest_sample: Sample | None = None
        self.cached: tuple[int, JointState, JointState] | None = None
        self.v_l_fallback = 0
        self.rate_meter = RateMeter()
        self.pub_force = self.create_lifecycle_publisher(JointState, GUIDANCE_FORCE, DATA_QOS)
        self.pub_state = self.create_lifecycle_publisher(JointState, GUIDANCE_STATE, DATA_QOS)
        self.pub_markers = self.create_lifecycle_publisher(MarkerArray, MARKERS, LATCHED_QOS)
        self.subs = [
            *subscribe_state(self, self._on_state, self.in_qos),
            self.create_subscription(JointState, CONTROLLER_STATE, self._on_controller,
                                     self.in_qos),
        ]
        opts = self.params["guidance_node"]
        expected = {t: opts.sensor_source for t in STATE_TOPICS}
        expected[CONTROLLER_STATE] = opts.controller_source
        if self.lockstep:
            expected[CLOCK] = opts.sensor_source
        self.sources = SourceWatch.on_node(self, expected, "no guidance force", self._on_source_change,
                                           opts.source_check_period)
        self.timer = None
        if not self.lockstep and opts.rate > 0:
            self.timer = self.create_timer(1.0 / opts.rate, self._tick)
        self.marker_timer = None
        if opts.marker_period > 0:
            self.marker_timer = self.create_timer(opts.marker_period, self._markers,
                                                  clock=steady_clock())
        watched = (*STATE_TOPICS, *((CONTROLLER_STATE,) if self.wait_v_l else ()))
        self.diag = Diagnostics(self, "hpa_guidance", timing.diagnostics_period, self._report,
                                inputs=InputWatch(self.gate, lambda: watched,
                                                  lambda: self.active and self.rate_meter.total > 0))
        self.get_logger().info(
            f"{timing.mode}: guidance field {self.params['guidance'].field!r}, PVFC "
            f"{self.params['guidance'].enabled_pvfc}, obstacles "
            f"{self.params['guidance'].enabled_obstacles}")

    def activate(self) -> None:
        """Answer samples and publish the markers from now on."""
        self._markers()

    def deactivate(self) -> None:
        """Answer nothing; the flywheel restarts at the next activation."""
        self.loop.reset()
        self.latest_sample = None

    def cleanup(self) -> None:
        """Stop validating parameter changes."""
        self.params.close()

    def _make(self, gp: GuidanceParams) -> GuidanceLike:
        return build_guidance(gp, RunConfig(self.params["rig"], self.params["loop"],
                                            self.params["controller"]))

    def _reconfigure(self, changed: dict[str, object]) -> None:
        if "guidance" in changed:
            self.loop.guidance = self._make(changed["guidance"])  # ConfigError rejects it
            self.get_logger().info("guidance parameters changed: flywheel re-initialised")
            self.params.values["guidance"] = changed["guidance"]
            self._markers()

    def _now_ns(self) -> int:
        return self.get_clock().now().nanoseconds

    # ------------------------------------------------------------------ inputs ----------
    def _admit(self, topic: str) -> bool:
        """Active and the input's source alone in the graph (else counted, not used)."""
        return self.sources.take(topic, self.gate, self.active)

    def _on_state(self, topic: str, msg: JointState | WrenchStamped) -> None:
        if not self._admit(topic):
            return
        got = self.samples.state(topic, msg, now_ns=self._now_ns())
        if got is RESEND:
            if self.cached is not None and self.cached[0] == self.samples.last_ns:
                self._publish_cached()
            return
        if not isinstance(got, Sample):
            return
        if self.lockstep:
            self.latest_sample = got
            self._try_lockstep()
        elif self.timer is None:
            self._compute(got, self._realtime_v_l(got.ns))
        else:
            self.latest_sample = got

    def _on_controller(self, msg: JointState) -> None:
        if not self._admit(CONTROLLER_STATE):
            return
        if self.gate.check(CONTROLLER_STATE, msg,
                           lambda m: controller_state_problem(m, V_L_NAMES, self.limits),
                           now_ns=self._now_ns()) is not None:
            return
        ns = time_to_ns(msg.header.stamp)
        v0, v1 = labelled_values(msg, V_L_NAMES)
        v = (v0, v1)
        # the controller's next virtual velocity (if it reports one): this sample's V_L exactly
        names = list(msg.name)
        if self.lockstep and "qd_v_next_0" in names and "qd_v_next_1" in names:
            self.qd_v_next[ns] = (float(msg.position[names.index("qd_v_next_0")]),
                                  float(msg.position[names.index("qd_v_next_1")]))
        self.latest_v_l = (ns, v)
        if self.lockstep:
            self.v_l[ns] = v
            while len(self.v_l) > MAX_PENDING:
                del self.v_l[min(self.v_l)]
            while len(self.qd_v_next) > MAX_PENDING:
                del self.qd_v_next[min(self.qd_v_next)]
            self._try_lockstep()

    # ------------------------------------------------------------------ compute ---------
    def _on_source_change(self) -> None:
        """An input entered or left the safe state: forget the pending inputs, report."""
        self.samples.reset()
        self.latest_sample = None
        self.latest_v_l = None
        self.v_l.clear()
        self.cached = None
        self.last_ns = None
        if not self.sources.safe:
            self.loop.reset()  # the flywheel restarts from the next sample
        if getattr(self, "diag", None) is not None:
            self.diag.publish()

    def _try_lockstep(self) -> None:
        if self.latest_sample is None:
            return
        sample = self.latest_sample
        qn = None
        if self.last_ns is None or not self.wait_v_l:
            v_l = None  # the first sample (or no controller): q̇, as simulate() does
        elif self.last_ns in self.v_l:
            v_l = self.v_l.pop(self.last_ns)
            qn = self.qd_v_next.pop(self.last_ns, None)
        else:
            return  # wait for the controller's answer to the previous sample
        self.latest_sample = None
        for old in [k for k in self.v_l if k < (self.last_ns or 0)]:
            del self.v_l[old]
        for old in [k for k in self.qd_v_next if k < (self.last_ns or 0)]:
            del self.qd_v_next[old]
        self._compute(sample, v_l, qn)

    def _realtime_v_l(self, ns: int) -> tuple[float, float] | None:
        if self.latest_v_l is None:
            return None
        v_ns, v = self.latest_v_l
        if self.max_age_ns > 0 and ns - v_ns > self.max_age_ns:
            self.v_l_fallback += 1
            return None
        return v

    def _tick(self) -> None:
        if self.latest_sample is None or not self.active or self.sources.safe:
            return
        sample = self.latest_sample
        self.latest_sample = None
        self._compute(sample, self._realtime_v_l(sample.ns))

    def _compute(self, sample: Sample, v_l: tuple[float, float] | None,
                 qd_v_next: tuple[float, float] | None = None) -> None:
        self.loop.hand_over(v_l, qd_v_next)  # None: the measured q̇
        out = self.loop.guide(sample.measurement)
        assert out is not None  # the loop has a guidance
        stamp = ns_to_time(sample.ns)
        self.cached = (sample.ns, controller_state(stamp, out.flat()),
                       guidance_force(stamp, out.F_guide))
        self.last_ns = sample.ns
        self._publish_cached()
        self.rate_meter.tick()

    def _publish_cached(self) -> None:
        if self.cached is not None:
            self.pub_force.publish(self.cached[2])  # the critical path first
            self.pub_state.publish(self.cached[1])

    # ------------------------------------------------------------------ markers ---------
    def _markers(self) -> None:
        gp = self.params["guidance"]
        stamp = self.get_clock().now().to_msg()
        arr = MarkerArray()
        if gp.enabled_pvfc:
            arr.markers.append(path_marker(stamp, path_points(gp)))
        rows = gp.obstacle_rows()
        arr.markers.extend(circle_markers(stamp, [((r[0], r[1]), r[2]) for r in rows]))
        arr.markers.extend(circle_markers(stamp, [((r[0], r[1]), r[2] + r[5]) for r in rows],
                                          ns="obstacle_range"))
        for m in arr.markers:
            if m.ns == "obstacle_range":
                m.color.a = 0.15
        self.pub_markers.publish(arr)

    # ------------------------------------------------------------------ diagnostics -----
    def _report(self):
        rate = self.rate_meter.rate()
        level, message = OK, "running"
        safe = self.sources.status("no guidance force")
        if not self.active:
            message = "inactive (lifecycle): answering no samples"
        elif safe is not None:
            level, message = safe
        elif self.gate.n_rejected:
            level, message = WARN, f"{self.gate.n_rejected} inputs rejected"
        g = self.loop.guidance
        kv = [
            ("mode", "lockstep" if self.lockstep else "realtime"),
            ("lifecycle", self.state_label),
            ("rate achieved [Hz]", f"{rate:.1f}"),
            ("samples answered", str(self.rate_meter.total)),
            ("E_bar [J]", f"{g.E_bar:.6g}"),
            ("gamma [1/(J s)]", f"{g.gamma:.6g}"),
            ("V_L fallback to measured velocity", str(self.v_l_fallback)),
            ("incomplete samples dropped", str(self.samples.incomplete)),
            ("resent answers", str(self.samples.resent)),
            *self.sources.key_values(),
            *self.gate.key_values(),
        ]
        return level, message, kv


def main() -> int:
    """Console script ``hpa-guidance``."""
    return run_node("guidance", GuidanceNode, SECTIONS, SUMMARY)


if __name__ == "__main__":
    raise SystemExit(main())
