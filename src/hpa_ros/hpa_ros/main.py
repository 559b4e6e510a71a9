"""Process entry point shared by every node: lifecycle, init, signals, spin, clean exit.

Every node is a managed (lifecycle) node, :class:`HpaNode` (``rclpy.lifecycle``):

* unconfigured → **configure**: declare, load and validate the parameters, build the core
  objects, create publishers, subscriptions and timers (nothing is published yet);
* inactive → **activate**: start publishing and accepting commands (the plant applies no
  flow before it is active);
* active → **deactivate**: zero flow and hold (the controller publishes one zero flow
  command and then answers nothing; the plant stops its loop with zero flow held);
* **cleanup** destroys what configure made; **shutdown** ends the process (exit 0).

The standard services ``~/get_state``, ``~/change_state``, ... are served (``hpa-lifecycle``
calls them). With the ``autostart`` parameter (default true) the node configures and
activates itself at start-up; ``-p autostart:=false`` leaves it unconfigured for a
supervisor. :func:`run_node` is what each console script calls:

* ``--help`` / ``-h`` before ``--ros-args`` prints the node's parameters and exits 0;
* discovery is localhost-only unless ``ROS_AUTOMATIC_DISCOVERY_RANGE`` is set, and in that
  LOCALHOST mode DDS binds to the loopback interface only (the Fast DDS profile
  ``config/fastdds/localhost.xml``, unless the user set a profile; :mod:`hpa_ros.discovery`,
  ``docs/security.md``);
* ``rclpy.init(args=sys.argv)`` parses ``--ros-args`` (params files, ``-p``, remaps);
* SIGINT and SIGTERM only set a flag (processes started with ``&`` by a non-interactive shell
  ignore SIGINT by default; installing the handler explicitly restores it), the spin loop
  then leaves and the process exits 0 without a traceback;
* autostart: an invalid parameter (configure fails) prints
  ``hpa-<name>: invalid parameter <dotted.name>: <reason>`` on stderr and exits 2; once the
  node is active ``hpa-<name>: ready`` is printed on stdout and flushed (for people: tools
  read the lifecycle state);
* without autostart ``hpa-<name>: unconfigured (autostart:=false)`` is printed instead, and
  ``hpa-<name>: ready`` when a supervisor first activates it (a failed configure is logged
  and the node stays unconfigured);
* the node spins on an ``EventsExecutor`` always with a finite timeout (in this rclpy wheel a
  spin without a timeout busy-loops and never runs a callback).
"""

from __future__ import annotations

import signal
import sys
from collections.abc import Callable, Sequence

import rclpy
from hpa_core.params import ConfigError, iter_specs
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Future

from .discovery import default_discovery_range
from .parameters import Section, descriptor_for, help_text
from .schema import NodeBaseParams

__all__ = ["HpaNode", "run_node", "AUTOSTART"]

SPIN_TIMEOUT = 0.1
AUTOSTART = "autostart"
SUCCESS = TransitionCallbackReturn.SUCCESS
FAILURE = TransitionCallbackReturn.FAILURE


class HpaNode(LifecycleNode):
    """A managed node of the suite (see the module docstring).

    Subclasses implement :meth:`configure` (may raise :class:`ConfigError`),
    :meth:`activate`, :meth:`deactivate` and :meth:`cleanup`; publishers, subscriptions and
    timers created in :meth:`configure` are destroyed by the base class on cleanup. Every
    output of the loop is a lifecycle publisher (``create_lifecycle_publisher``): it
    publishes only while the node is active (enabled before :meth:`activate` runs, disabled
    after :meth:`deactivate` has sent its last zero flow), so no callback needs to ask;
    ``/diagnostics`` is an ordinary publisher (an inactive node still reports).
    :attr:`active` tells the callbacks whether to take inputs and run their timers' work.
    """

    def __init__(self, node_name: str, *, namespace: str | None = None) -> None:
        super().__init__(node_name, namespace=namespace)
        self.finished: Future = Future()
        self.active = False
        self.configured = False
        self.config_error: ConfigError | None = None
        self.log_config_errors = True
        #: the process's command line: its --params-file and -p go through the core's loader
        self.ros_argv: list[str] = list(sys.argv)
        self.param_guard = None  # hpa_ros.param_guard.ParamGuard once configured
        spec = next(s for s in iter_specs(NodeBaseParams) if s.name == AUTOSTART)
        self.declare_parameter(AUTOSTART, spec.default, descriptor_for(spec, read_only=True))
        self._refuse_invalid_transitions()
        self._base = (set(self.publishers), set(self.subscriptions), set(self.timers))

    def _refuse_invalid_transitions(self) -> None:
        """A change_state request not valid in the current state fails; the node lives on.

        rclpy's lifecycle service raises out of the executor on a transition id the current
        state does not have (e.g. ``configure`` to an active node: a second supervisor, a
        stale script), which ends the node with a traceback. Here the request is answered
        ``success: false`` with one warning line, and the state is unchanged (the state
        machine refuses before any callback runs).
        """
        srv = getattr(self, "_service_change_state", None)
        if srv is None:
            return
        inner = srv.callback

        def change_state(req, resp):
            try:
                return inner(req, resp)
            except _rclpy.RCLError:
                state = self._state_machine.current_state[1]
                label = f" ({req.transition.label})" if req.transition.label else ""
                self.get_logger().warning(
                    f"refused lifecycle transition {req.transition.id}{label} in state "
                    f"{state!r}: not a transition of that state")
                resp.success = False
                return resp

        srv.callback = change_state

    # ------------------------------------------------------------------ hooks -----------
    def configure(self) -> None:
        """Load and validate parameters, build the objects and entities (raise ConfigError)."""

    def activate(self) -> None:
        """Start publishing and accepting commands."""

    def deactivate(self) -> None:
        """Zero flow and hold."""

    def cleanup(self) -> None:
        """Release what :meth:`configure` built (entities are destroyed by the base)."""

    # ------------------------------------------------------------------ transitions -----
    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Run :meth:`configure`; a ConfigError fails the transition (logged)."""
        self.config_error = None
        try:
            self.configure()
        except ConfigError as exc:
            self.config_error = exc
            if self.log_config_errors:  # run_node prints its own line at autostart
                self.get_logger().error(f"configure failed: invalid parameter {exc}")
            self._destroy_entities()
            return FAILURE
        self.configured = True
        self._guard()
        self.get_logger().info("configured (inactive)")
        return SUCCESS

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Enable the lifecycle publishers, then run :meth:`activate` (which may publish)."""
        result = super().on_activate(state)
        self.active = True
        if self.param_guard is not None:
            self.param_guard.snapshot()  # the envelope is relative to the values now
        self.activate()
        self.get_logger().info("active")
        return result

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Run :meth:`deactivate` (zero flow and hold), then disable the lifecycle publishers."""
        self.active = False
        self.deactivate()
        self.get_logger().info("inactive: zero flow, holding")
        return super().on_deactivate(state)

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Destroy what configure made."""
        self._release()
        return SUCCESS

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Zero flow, release everything and end the process (exit 0)."""
        if self.active:
            self.active = False
            self.deactivate()
        if self.configured:
            self._release()
        self.finish(0)
        return SUCCESS

    def on_error(self, state: LifecycleState) -> TransitionCallbackReturn:
        """An exception in a transition: inactive, back to unconfigured."""
        self.active = False
        return SUCCESS

    def _guard(self) -> None:
        """Install the safety-parameter guard (after the node's NodeParameters callback)."""
        from .param_guard import ParamGuard

        params = getattr(self, "params", None)
        envelope = 0.0
        if params is not None and "safety" in getattr(params, "values", {}):
            envelope = params["safety"].change_envelope
        self.param_guard = ParamGuard(self, lambda: self.active, envelope)

    def _release(self) -> None:
        if self.param_guard is not None:
            self.param_guard.close()
            self.param_guard = None
        self.close()
        self.cleanup()
        self._destroy_entities()
        self.configured = False

    def _destroy_entities(self) -> None:
        pubs, subs, timers = self._base
        for t in [t for t in self.timers if t not in timers]:
            self.destroy_timer(t)
        for s in [s for s in self.subscriptions if s not in subs]:
            self.destroy_subscription(s)
        for p in [p for p in self.publishers if p not in pubs]:
            self.destroy_lifecycle_publisher(p)  # any publisher: leaves the managed set too

    #: set by the process's SIGINT/SIGTERM handler: a callback that keeps the executor busy
    #: (the in-process lock-step loop, a 0 s timer) calls :meth:`finish` when it sees it
    signalled = False

    def finish(self, code: int = 0) -> None:
        """Leave the spin loop and exit the process with ``code``."""
        if not self.finished.done():
            self.finished.set_result(int(code))

    def close(self) -> None:
        """Called before the node's entities are destroyed (flush files)."""

    @property
    def state_label(self) -> str:
        """Current lifecycle state (``unconfigured``, ``inactive``, ``active``, ...)."""
        return self._state_machine.current_state[1]


def _user_args(argv: Sequence[str]) -> list[str]:
    out = []
    for a in argv[1:]:
        if a == "--ros-args":
            break
        out.append(a)
    return out


def _usage(name: str, summary: str, sections: Sequence[Section], package: str,
           node: str) -> str:
    return (
        f"usage: hpa-{name} [--help] [--ros-args [--params-file FILE]... [-p NAME:=VALUE]... "
        f"[-r FROM:=TO]...]\n\n{summary}\n\n"
        f"Full ROS 2 install: ros2 run {package} hpa-{name} --ros-args ...\n\n"
        f"Lifecycle: configure, activate, deactivate, cleanup, shutdown through the standard "
        f"services (hpa-lifecycle {node} get|configure|...).\n"
        f"{help_text([Section('node', NodeBaseParams)])}\n\n"
        f"Parameters (dotted ROS names; units, range, default):\n{help_text(sections)}\n")


def run_node(name: str, factory: Callable[[], HpaNode], sections: Sequence[Section] = (),
             summary: str = "", argv: Sequence[str] | None = None,
             package: str | None = None, node: str | None = None) -> int:
    """Run one node until it finishes or a signal arrives; return the exit code.

    Parameters
    ----------
    name : str
        Short name: the ready line is ``hpa-<name>: ready``.
    factory : callable
        Builds the (unconfigured) node after ``rclpy.init``.
    sections : sequence of Section
        For ``--help``.
    summary : str
        One paragraph for ``--help``.
    argv : sequence of str, optional
        Defaults to ``sys.argv``.
    package : str, optional
        The ament package of the executable, for ``--help`` (default ``hpa_<name>_node``).
    node : str, optional
        The node's name, for ``--help`` (default ``name``).

    """
    argv = list(sys.argv if argv is None else argv)
    extra = _user_args(argv)
    if "-h" in extra or "--help" in extra:
        sys.stdout.write(_usage(name, summary, sections, package or f"hpa_{name}_node",
                                node or name))
        return 0
    if extra:
        sys.stderr.write(f"hpa-{name}: unexpected arguments {extra} (parameters go after "
                         f"--ros-args; see --help)\n")
        return 2
    stop = {"signal": 0}
    current: list[HpaNode] = []

    def _on_signal(signum, _frame):
        stop["signal"] = signum
        for n in current:  # a callback that never lets the executor idle checks this flag
            n.signalled = True

    signal.signal(signal.SIGINT, _on_signal)
    signal.signal(signal.SIGTERM, _on_signal)
    default_discovery_range()  # localhost only unless the user set a range (docs/security.md)
    try:
        rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    except Exception as exc:  # noqa: BLE001 - rcl reports bad --ros-args as a generic error
        sys.stderr.write(f"hpa-{name}: cannot initialise ROS: {exc}\n")
        return 2
    node: HpaNode | None = None
    code = 0
    try:
        node = factory()
        current.append(node)
        node.ros_argv = argv
        from rclpy.experimental import EventsExecutor

        executor = EventsExecutor()
        executor.add_node(node)
        ready = False
        if node.get_parameter(AUTOSTART).value:
            node.log_config_errors = False
            ok = node.trigger_configure() == SUCCESS
            node.log_config_errors = True
            if not ok:
                sys.stderr.write(f"hpa-{name}: invalid parameter {node.config_error}\n")
                sys.stderr.flush()
                return 2
            node.trigger_activate()
        else:
            sys.stdout.write(f"hpa-{name}: unconfigured (autostart:=false)\n")
            sys.stdout.flush()
        while not stop["signal"] and not node.finished.done() and rclpy.ok():
            if not ready and node.active:
                ready = True
                sys.stdout.write(f"hpa-{name}: ready\n")
                sys.stdout.flush()
            executor.spin_until_future_complete(node.finished, timeout_sec=SPIN_TIMEOUT)
        if node.finished.done() and not stop["signal"]:
            code = int(node.finished.result())
        if node.configured:  # a signal is not a lifecycle transition: flush, publish nothing
            node.close()
        executor.remove_node(node)
        if stop["signal"]:
            node.get_logger().info(f"stopped by signal {signal.Signals(stop['signal']).name}")
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return code
