"""The checker's ROS side: a node that listens to the driver and commands flows.

The node is ``controller`` in the driver's namespace (``/hpa/controller``, the command source a
driver accepts by default, ``plant.command_source``). Every received sensor message becomes a
record (:mod:`hpa_driver_check.records`) checked with the suite's own input checks
(:mod:`hpa_ros.inputs`), and every ``joint_states`` sample is answered, like the controller
answers it, with a ``flow_command`` stamped with the sample's stamp carrying the flow the
runner set (zero unless a test motion runs), unless the runner silenced the answers (the
watchdog test). While the driver is inactive no sample comes, so the runner can publish
commands on a timer instead (stamped with the checker's clock).

Lifecycle and parameter services are called from this node too (asynchronously, while it
keeps spinning), so the answers never stop during a transition; this is why it does not use
:class:`hpa_procs.lifecycle.LifecycleClient`, which blocks on its own context (it reuses its
transition table). Everything spins on one ``EventsExecutor``, always with a finite timeout.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from hpa_procs.lifecycle import TRANSITIONS
from hpa_ros.command_gate import node_fqn
from hpa_ros.convert import flow_command, labelled_values, time_to_ns
from hpa_ros.discovery import default_discovery_range
from hpa_ros.inputs import joint_state_problem, pressures_problem, wrench_problem
from hpa_ros.topics import (
    DATA_QOS,
    DIAGNOSTICS,
    FLOW_COMMAND,
    FRAME,
    HANDLE_WRENCH,
    JOINT_NAMES,
    JOINT_STATES,
    PRESSURE_NAMES,
    PRESSURES,
)
from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import ChangeState, GetState
from rcl_interfaces.msg import ParameterType
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from sensor_msgs.msg import JointState

from .records import DiagRec, Endpoint, Gathered, JointRec, PressureRec, WrenchRec

__all__ = ["Probe", "split_name"]

#: the checker's node name: the default command source of a driver
NODE_NAME = "controller"
INTRUDER_NAME = "driver_check_intruder"
DIAG_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
SPIN_STEP = 0.005  # s: the executor's spin timeout (never spin without one)


def split_name(fqn: str) -> tuple[str, str]:
    """``/hpa/plant`` → (``/hpa``, ``plant``)."""
    ns, _, name = fqn.rstrip("/").rpartition("/")
    return ns or "/", name


def _reason(problem: str | None) -> str | None:
    return None if problem is None else problem.split(":")[0]


def _content_reason(problem: Callable[[Any], str | None], msg: Any) -> str | None:
    """The suite's input check of ``msg`` with its frame taken as the expected one.

    The ``frame`` check reports a wrong frame on its own; the other checks still read the
    sample's values.
    """
    frame = msg.header.frame_id
    if frame in ("", FRAME):
        return _reason(problem(msg))
    msg.header.frame_id = FRAME
    try:
        return _reason(problem(msg))
    finally:
        msg.header.frame_id = frame


def _level(level: Any) -> int:
    return int.from_bytes(level, "little") if isinstance(level, bytes) else int(level)


class Probe:
    """The checker's node on its own rclpy context (see the module docstring).

    Parameters
    ----------
    driver : str
        Fully qualified node name of the driver (``/hpa/plant``); its namespace holds the
        topics.

    """

    def __init__(self, driver: str):
        from rclpy.experimental import EventsExecutor

        default_discovery_range()
        self.driver = driver
        self.ns, self.driver_name = split_name(driver)
        self.ctx = rclpy.Context()
        rclpy.init(args=[], context=self.ctx, signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node(NODE_NAME, namespace=self.ns, context=self.ctx,
                                      start_parameter_services=False)
        self.fqn = node_fqn(self.ns, NODE_NAME)
        self.executor = EventsExecutor(context=self.ctx)
        self.executor.add_node(self.node)
        self.clock = self.node.get_clock()
        self.g = Gathered(driver=driver, expected_frame=FRAME,
                          diag_prefix=f"hpa_{self.driver_name}:")
        #: the flow every sample is answered with [m³/s]
        self.flow: tuple[float, float] = (0.0, 0.0)
        self.answering = True
        self.last_command: float | None = None
        self.commands_sent = 0
        self._timer = None
        self._intruder: Any = None
        self._clients: dict[str, Any] = {}
        n = self.node
        self.pub = n.create_publisher(JointState, self.topic(FLOW_COMMAND), DATA_QOS)
        n.create_subscription(JointState, self.topic(JOINT_STATES), self._on_joints, DATA_QOS)
        n.create_subscription(JointState, self.topic(PRESSURES), self._on_pressures, DATA_QOS)
        n.create_subscription(WrenchStamped, self.topic(HANDLE_WRENCH), self._on_wrench, DATA_QOS)
        n.create_subscription(DiagnosticArray, DIAGNOSTICS, self._on_diagnostics, DIAG_QOS)

    def topic(self, rel: str) -> str:
        """A topic of the driver's namespace (``joint_states`` → ``/hpa/joint_states``)."""
        return rel if rel.startswith("/") else f"{self.ns.rstrip('/')}/{rel}"

    # ------------------------------------------------------------------ callbacks -------
    def _stamp(self, msg: Any) -> tuple[float, float, int]:
        recv = time.monotonic()
        ns = time_to_ns(msg.header.stamp)
        return recv, (self.clock.now().nanoseconds - ns) * 1e-9, ns

    def _on_joints(self, msg: JointState) -> None:
        recv, age, ns = self._stamp(msg)
        reason = _content_reason(joint_state_problem, msg)
        if reason is None:
            q = labelled_values(msg, JOINT_NAMES, "position")
            qd = labelled_values(msg, JOINT_NAMES, "velocity")
            eff = labelled_values(msg, JOINT_NAMES, "effort") if len(msg.effort) == 2 else None
            rec = JointRec(recv, age, ns, msg.header.frame_id, None, (q[0], q[1]),
                           (qd[0], qd[1]), None if eff is None else (eff[0], eff[1]))
        else:
            rec = JointRec(recv, age, ns, msg.header.frame_id, reason,
                           names=tuple(msg.name) if reason == "names" else ())
        self.g.joints.append(rec)
        if self.answering:  # answer the sample, as the controller does
            self.pub.publish(flow_command(msg.header.stamp, *self.flow))
            self.last_command = time.monotonic()
            self.commands_sent += 1

    def _on_pressures(self, msg: JointState) -> None:
        recv, age, ns = self._stamp(msg)
        reason = _reason(pressures_problem(msg))
        if reason is None:
            P = labelled_values(msg, PRESSURE_NAMES, "position")
            rec = PressureRec(recv, age, ns, None, (P[0], P[1], P[2], P[3]))
        else:
            rec = PressureRec(recv, age, ns, reason,
                              names=tuple(msg.name) if reason == "names" else ())
        self.g.pressures.append(rec)

    def _on_wrench(self, msg: WrenchStamped) -> None:
        recv, age, ns = self._stamp(msg)
        reason = _content_reason(wrench_problem, msg)
        F = (msg.wrench.force.x, msg.wrench.force.z) if reason is None else None
        self.g.wrenches.append(WrenchRec(recv, age, ns, msg.header.frame_id, reason, F))

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        recv = time.monotonic()
        for st in msg.status:
            self.g.diagnostics.append(DiagRec(recv, st.name, _level(st.level), st.message))

    # ------------------------------------------------------------------ spinning --------
    def spin_for(self, seconds: float, stop: Callable[[], bool] | None = None) -> None:
        """Spin for ``seconds`` (wall clock); return early once ``stop()`` is true."""
        end = time.monotonic() + seconds
        while True:
            left = end - time.monotonic()
            if left <= 0 or (stop is not None and stop()):
                return
            self.executor.spin_once(timeout_sec=min(left, SPIN_STEP))

    def spin_until(self, pred: Callable[[], bool], timeout: float) -> bool:
        """Spin until ``pred()`` or the timeout; return ``pred()``."""
        self.spin_for(timeout, pred)
        return pred()

    def _wait_future(self, future: Any, timeout: float) -> Any:
        if not self.spin_until(future.done, timeout):
            future.cancel()
            return None
        return future.result()

    # ------------------------------------------------------------------ commands --------
    def free_running(self, flow: tuple[float, float] | None, period: float = 0.01) -> None:
        """Publish ``flow`` every ``period`` stamped with the checker's clock (None: stop)."""
        if self._timer is not None:
            self.node.destroy_timer(self._timer)
            self._timer = None
        if flow is None:
            return

        def tick() -> None:
            self.pub.publish(flow_command(self.clock.now().to_msg(), *flow))
            self.last_command = time.monotonic()

        self._timer = self.node.create_timer(period, tick)

    def add_intruder(self) -> float:
        """A second ``flow_command`` publisher (another node); return when it was created."""
        self._intruder = rclpy.create_node(INTRUDER_NAME, namespace=self.ns, context=self.ctx,
                                           start_parameter_services=False)
        self._intruder.create_publisher(JointState, self.topic(FLOW_COMMAND), DATA_QOS)
        return time.monotonic()

    def remove_intruder(self) -> None:
        """Destroy the second publisher's node."""
        if self._intruder is not None:
            self._intruder.destroy_node()
            self._intruder = None

    # ------------------------------------------------------------------ graph -----------
    def nodes(self) -> list[str]:
        """Fully qualified names of the nodes in the graph (with repeats)."""
        return [node_fqn(ns, n) for n, ns in self.node.get_node_names_and_namespaces()]

    def _endpoints(self, infos: Sequence[Any]) -> list[Endpoint]:
        return [Endpoint(node_fqn(i.node_namespace, i.node_name), i.topic_type,
                         i.qos_profile.reliability == ReliabilityPolicy.RELIABLE) for i in infos]

    def publishers(self, rel: str) -> list[Endpoint]:
        """The publishers of a topic of the driver's namespace."""
        return self._endpoints(self.node.get_publishers_info_by_topic(self.topic(rel)))

    def subscribers(self, rel: str) -> list[Endpoint]:
        """The subscriptions of a topic of the driver's namespace."""
        return self._endpoints(self.node.get_subscriptions_info_by_topic(self.topic(rel)))

    # ------------------------------------------------------------------ services --------
    def _client(self, kind: str) -> Any:
        if kind not in self._clients:
            srv = GetState if kind == "get_state" else ChangeState
            self._clients[kind] = self.node.create_client(srv, f"{self.driver}/{kind}")
        return self._clients[kind]

    def lifecycle_ready(self, timeout: float) -> bool:
        """Whether the driver serves ``get_state`` and ``change_state`` (within ``timeout``)."""
        return self.spin_until(lambda: self._client("get_state").service_is_ready()
                               and self._client("change_state").service_is_ready(), timeout)

    def get_state(self, timeout: float = 5.0) -> str | None:
        """The driver's lifecycle state label (None: no answer)."""
        resp = self._wait_future(self._client("get_state").call_async(GetState.Request()),
                                 timeout)
        return None if resp is None else resp.current_state.label

    def change_state(self, transition: str, timeout: float = 10.0) -> tuple[bool, str | None]:
        """Trigger a transition; (success, the state label after it).

        ``transition``: a key of :data:`hpa_procs.lifecycle.TRANSITIONS` (configure, activate,
        deactivate, cleanup).
        """
        req = ChangeState.Request(transition=Transition(id=TRANSITIONS[transition][0]))
        resp = self._wait_future(self._client("change_state").call_async(req), timeout)
        return (resp is not None and bool(resp.success)), self.get_state(timeout)

    def get_parameters(self, names: Sequence[str], timeout: float = 2.0) -> dict[str, Any]:
        """Values of the driver's parameters through its parameter service ({} if none)."""
        from rcl_interfaces.srv import GetParameters

        client = self._clients.get("get_parameters")
        if client is None:
            client = self.node.create_client(GetParameters, f"{self.driver}/get_parameters")
            self._clients["get_parameters"] = client
        if not self.spin_until(client.service_is_ready, timeout):
            return {}
        resp = self._wait_future(client.call_async(GetParameters.Request(names=list(names))),
                                 timeout)
        if resp is None:
            return {}
        out: dict[str, Any] = {}
        for name, v in zip(names, resp.values, strict=False):
            if v.type == ParameterType.PARAMETER_DOUBLE:
                out[name] = v.double_value
            elif v.type == ParameterType.PARAMETER_INTEGER:
                out[name] = float(v.integer_value)
            elif v.type == ParameterType.PARAMETER_STRING:
                out[name] = v.string_value
            elif v.type == ParameterType.PARAMETER_BOOL:
                out[name] = v.bool_value
        return out

    # ------------------------------------------------------------------ teardown --------
    def close(self) -> None:
        """Publish zero flow once more, then destroy everything."""
        try:
            self.free_running(None)
            self.remove_intruder()
            self.flow = (0.0, 0.0)
            self.answering = True
            self.spin_for(0.05)
        finally:
            self.executor.shutdown()
            self.node.destroy_node()
            rclpy.try_shutdown(context=self.ctx)
