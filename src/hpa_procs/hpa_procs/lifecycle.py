"""``hpa-lifecycle``: read and drive the lifecycle state of a node (``ros2 lifecycle`` stand-in).

::

    hpa-lifecycle NODE get|configure|activate|deactivate|cleanup|shutdown [--timeout S]

NODE is a fully qualified node name (``/hpa/plant``) or a name in the ``/hpa`` namespace
(``plant``). ``get`` prints the state label (``unconfigured``, ``inactive``, ``active``,
``finalized``); a transition prints ``NODE: TRANSITION -> STATE``. It calls the standard
lifecycle services ``<node>/get_state`` and ``<node>/change_state``
(``lifecycle_msgs/srv/GetState``, ``ChangeState``), as ``ros2 lifecycle get|set`` does.

Exit status: 0 done; 1 the transition was refused or failed (e.g. an invalid parameter in
configure: the node's log names it); 2 usage error or the node did not answer within
``--timeout`` (default 10 s).

:class:`LifecycleClient` is the library behind it, used by :mod:`hpa_procs.supervisor`.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Sequence

import rclpy
from hpa_ros.topics import NAMESPACE
from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import ChangeState, GetState
from rclpy.signals import SignalHandlerOptions

__all__ = ["LifecycleClient", "LifecycleError", "TRANSITIONS", "node_name", "main"]

#: transition name → (lifecycle_msgs/Transition id, the state it leads to)
TRANSITIONS: dict[str, tuple[int, str]] = {
    "configure": (Transition.TRANSITION_CONFIGURE, "inactive"),
    "activate": (Transition.TRANSITION_ACTIVATE, "active"),
    "deactivate": (Transition.TRANSITION_DEACTIVATE, "inactive"),
    "cleanup": (Transition.TRANSITION_CLEANUP, "unconfigured"),
}
#: shutdown has one transition id per primary state
#: a get_state request not answered after this long is sent again [s]: the server can serve a
#: request before its reply writer has matched this client's new reader (DDS discovery of a
#: service is per direction, and service_is_ready sees only the request side), and then the
#: reply is lost; get_state is safe to repeat, change_state is not
RESEND_PERIOD = 1.0

SHUTDOWN = {"unconfigured": Transition.TRANSITION_UNCONFIGURED_SHUTDOWN,
            "inactive": Transition.TRANSITION_INACTIVE_SHUTDOWN,
            "active": Transition.TRANSITION_ACTIVE_SHUTDOWN}


class LifecycleError(RuntimeError):
    """A node did not answer, or refused a transition."""


def node_name(name: str) -> str:
    """``plant`` → ``/hpa/plant``; a name starting with ``/`` is kept."""
    return name if name.startswith("/") else f"/{NAMESPACE}/{name}"


class LifecycleClient:
    """Calls the lifecycle services of other nodes from a private rclpy context.

    Parameters
    ----------
    domain : int, optional
        ``ROS_DOMAIN_ID`` (default: the environment's).

    """

    def __init__(self, domain: int | None = None):
        from hpa_ros.discovery import default_discovery_range
        from rclpy.experimental import EventsExecutor

        default_discovery_range()  # localhost only, loopback transports (docs/security.md)
        self.ctx = rclpy.Context()
        kw = {"domain_id": domain} if domain is not None else {}
        rclpy.init(args=[], context=self.ctx, signal_handler_options=SignalHandlerOptions.NO, **kw)
        self.node = rclpy.create_node(f"hpa_lifecycle_{os.getpid()}", context=self.ctx,
                                      start_parameter_services=False)
        self.executor = EventsExecutor(context=self.ctx)
        self.executor.add_node(self.node)
        self._clients: dict[tuple[str, str], object] = {}
        #: optional ``cancel() -> bool``: when true, waits stop with LifecycleError (signals
        #: set a flag; raising from a signal handler inside the executor's C++ spin is lost)
        self.cancel = None

    def _check_cancel(self) -> None:
        if self.cancel is not None and self.cancel():
            raise LifecycleError("interrupted")

    def _client(self, node: str, kind: str):
        key = (node, kind)
        if key not in self._clients:
            srv = GetState if kind == "get_state" else ChangeState
            self._clients[key] = self.node.create_client(srv, f"{node_name(node)}/{kind}")
        return self._clients[key]

    def _call(self, node: str, kind: str, request, timeout: float):
        client = self._client(node, kind)
        deadline = time.monotonic() + timeout
        while not client.service_is_ready():
            self._check_cancel()
            if time.monotonic() > deadline:
                raise LifecycleError(f"{node_name(node)}: no {kind} service within {timeout:g} s")
            self.executor.spin_once(timeout_sec=0.05)
        futures = [client.call_async(request)]
        resend = time.monotonic() + RESEND_PERIOD if kind == "get_state" else float("inf")
        try:
            while True:
                done = next((f for f in futures if f.done()), None)
                if done is not None:
                    return done.result()
                self._check_cancel()
                now = time.monotonic()
                left = deadline - now
                if left <= 0:
                    raise LifecycleError(f"{node_name(node)}: {kind} not answered within "
                                         f"{timeout:g} s")
                if now >= resend:  # the reply may be lost (RESEND_PERIOD): ask again
                    futures.append(client.call_async(request))
                    resend = now + RESEND_PERIOD
                # always with a timeout: this wheel's EventsExecutor busy-loops without one
                self.executor.spin_until_future_complete(futures[-1], timeout_sec=min(left, 0.1))
        finally:
            for f in futures:
                if not f.done():
                    client.remove_pending_request(f)

    def available(self, node: str) -> bool:
        """Whether the node's lifecycle services are reachable now."""
        self.executor.spin_once(timeout_sec=0.01)
        return self._client(node, "get_state").service_is_ready()

    def get(self, node: str, timeout: float = 10.0) -> str:
        """The node's current state label."""
        return self._call(node, "get_state", GetState.Request(), timeout).current_state.label

    def change(self, node: str, transition: str, timeout: float = 10.0) -> str:
        """Trigger ``transition`` (a key of :data:`TRANSITIONS` or ``shutdown``); new state.

        Raises
        ------
        LifecycleError
            The node did not answer, or refused or failed the transition.

        """
        if transition == "shutdown":
            current = self.get(node, timeout)
            if current not in SHUTDOWN:
                raise LifecycleError(f"{node_name(node)}: cannot shut down from {current}")
            tid = SHUTDOWN[current]
        elif transition in TRANSITIONS:
            tid = TRANSITIONS[transition][0]
        else:
            raise LifecycleError(f"unknown transition {transition!r}")
        resp = self._call(node, "change_state",
                          ChangeState.Request(transition=Transition(id=tid)), timeout)
        if not resp.success:
            state = self.get(node, timeout)
            raise LifecycleError(f"{node_name(node)}: {transition} failed (now {state}; the "
                                 "node's log says why)")
        if transition == "shutdown":
            return "finalized"
        return self.get(node, timeout)

    def wait_for(self, node: str, state: str, timeout: float = 60.0,
                 alive: object = None) -> None:
        """Wait until the node is in ``state`` (polling get_state).

        ``alive``: optional callable; when it returns False the wait stops (the process died).
        """
        deadline = time.monotonic() + timeout
        while True:
            self._check_cancel()
            if alive is not None and not alive():  # type: ignore[operator]
                raise LifecycleError(f"{node_name(node)} exited before it was {state}")
            left = deadline - time.monotonic()
            if left <= 0:
                raise LifecycleError(f"{node_name(node)} not {state} after {timeout:g} s")
            try:
                if self.available(node) and self.get(node, min(left, 2.0)) == state:
                    return
            except LifecycleError as exc:
                if str(exc) == "interrupted":
                    raise
            self.executor.spin_once(timeout_sec=0.1)

    def close(self) -> None:
        """Destroy the node and the context."""
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.ctx)


def main(argv: Sequence[str] | None = None) -> int:
    """Console script ``hpa-lifecycle``; see the module docstring for the exit status."""
    p = argparse.ArgumentParser(
        prog="hpa-lifecycle",
        description="Get or change the lifecycle state of an HPA node (the ros2 lifecycle "
                    "get/set of a full ROS 2 install).")
    p.add_argument("node", help="node name: /hpa/plant, or plant (in /hpa)")
    p.add_argument("command", choices=("get", *TRANSITIONS, "shutdown"))
    p.add_argument("--timeout", type=float, default=10.0, help="seconds to wait (10)")
    args = p.parse_args(list(sys.argv[1:] if argv is None else argv))
    client = LifecycleClient()
    try:
        if args.command == "get":
            print(client.get(args.node, args.timeout))
        else:
            state = client.change(args.node, args.command, args.timeout)
            print(f"{node_name(args.node)}: {args.command} -> {state}")
        return 0
    except LifecycleError as exc:
        sys.stderr.write(f"hpa-lifecycle: {exc}\n")
        return 1 if "failed" in str(exc) or "cannot" in str(exc) else 2
    except KeyboardInterrupt:
        return 2
    finally:
        client.close()


if __name__ == "__main__":
    raise SystemExit(main())
