"""The run: find the driver, then drive it through the phases the selected checks need.

Phases, in order (each only when a selected check needs it, :data:`checks.PHASES`):

1. **find**: the driver's node or a ``joint_states`` publisher within ``--timeout``; refuse
   to run beside another ``/hpa/controller`` or ``flow_command`` publisher; read
   ``plant.command_timeout`` and ``plant.command_source`` from the driver's parameter
   service; bring the driver up through its lifecycle services if it is not active;
2. **baseline**: zero flow answered to every sample for ``--baseline-time``: the graph,
   content, timing, stamp, units and zero_hold checks;
3. **direction**: for pitch and reach, a positive then a negative test flow (the flow the
   rig model gives for ``--test-speed-*``) for ``--move-time``, zero for ``--settle-time``
   after each;
4. **watchdog**: both joints moving, then the answers stop; zero again after the timeout +
   margin + 0.4 s;
5. **source**: pitch moving, then a second ``flow_command`` publisher (another node) appears;
   until the arm stopped and an ERROR status came, or the limits passed;
6. **lifecycle**: deactivate, test flows on a timer while inactive, activate; then
   deactivate, cleanup, configure, activate (the driver is left active).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence

from .checks import PHASES, SPEED_WINDOW, driver_errors
from .expect import Expectation
from .probe import Probe
from .records import Gathered, Move, Transition
from .stats import median
from .tolerances import Tolerances

__all__ = ["Runner", "NoDriverError", "CheckInterruptedError", "phases_for"]


class NoDriverError(RuntimeError):
    """Nothing provides the plant topics (or the checker cannot run beside what does)."""


class CheckInterruptedError(RuntimeError):
    """SIGINT or SIGTERM."""


def phases_for(ids: Sequence[str]) -> set[str]:
    """The phases the checks ``ids`` need."""
    return {PHASES[i] for i in ids}


class Runner:
    """Drives one checker run on a :class:`Probe` (see the module docstring).

    Parameters
    ----------
    probe : Probe
    exp : Expectation
    tol : Tolerances
    ids : sequence of str
        The checks selected.
    timeout : float
        How long to wait for the driver and its first samples [s].
    command_timeout : float or None
        The driver's watchdog timeout when it has no parameter service (None: the files').
    log : callable
        Progress lines (stderr).
    cancelled : callable
        True once a signal arrived.

    """

    def __init__(self, probe: Probe, exp: Expectation, tol: Tolerances, ids: Sequence[str],
                 timeout: float = 10.0, command_timeout: float | None = None,
                 log: Callable[[str], None] = lambda s: None,
                 cancelled: Callable[[], bool] = lambda: False):
        self.p = probe
        self.g: Gathered = probe.g
        self.exp, self.tol, self.ids = exp, tol, list(ids)
        self.timeout = timeout
        self.command_timeout = command_timeout
        self.log = log
        self.cancelled = cancelled
        self.phases = phases_for(self.ids)
        self.lifecycle = False

    # ------------------------------------------------------------------ helpers ---------
    def spin(self, seconds: float, stop: Callable[[], bool] | None = None) -> None:
        """Spin, raising :class:`CheckInterruptedError` on a signal."""
        def done() -> bool:
            return self.cancelled() or (stop is not None and stop())

        self.p.spin_for(seconds, done)
        if self.cancelled():
            raise CheckInterruptedError("interrupted")

    def latest_q(self) -> tuple[float, float] | None:
        """The position of the newest valid joint_states sample."""
        for r in reversed(self.g.joints[-200:]):
            if r.problem is None and r.q is not None:
                return r.q
        return None

    def _valid_count(self) -> int:
        return sum(1 for r in self.g.joints[-200:] if r.problem is None)

    def transition(self, name: str, expected: str) -> bool:
        """Ask a transition, record it; whether the expected state was reached."""
        ok, state = self.p.change_state(name)
        detail = "" if ok else "refused or not answered"
        self.g.transitions.append(Transition(name, expected, state or "no answer", detail))
        self.log(f"{name} -> {state}")
        return state == expected

    def wait_samples(self, n: int, timeout: float) -> bool:
        """Wait until ``n`` more joint_states samples came."""
        start = len(self.g.joints)
        self.spin(timeout, lambda: len(self.g.joints) - start >= n)
        return len(self.g.joints) - start >= n

    # ------------------------------------------------------------------ phases ----------
    def find(self) -> None:
        """Phase 1 (module docstring). Raises NoDriverError."""
        p, g = self.p, self.g
        deadline = time.monotonic() + self.timeout
        self.spin(self.timeout, lambda: p.driver in p.nodes() or bool(p.publishers("joint_states")))
        if p.driver not in p.nodes() and not p.publishers("joint_states"):
            raise NoDriverError(f"no node {p.driver} and no publisher of "
                                f"{p.topic('joint_states')} within {self.timeout:g} s (is the "
                                "driver running, on this ROS_DOMAIN_ID?)")
        if p.nodes().count(p.fqn) > 1:
            raise NoDriverError(f"another node {p.fqn} is running: stop the controller, the "
                                "checker commands the driver itself")
        others = [e.node for e in p.publishers("flow_command") if e.node != p.fqn]
        if others:
            raise NoDriverError(f"{', '.join(sorted(set(others)))} publishes "
                                f"{p.topic('flow_command')}: stop it, the checker commands the "
                                "driver itself")
        self.lifecycle = p.lifecycle_ready(min(2.0, max(0.5, deadline - time.monotonic())))
        if not self.lifecycle:
            g.skipped["lifecycle"] = (f"{p.driver} serves no lifecycle services "
                                      f"({p.driver}/get_state, change_state)")
        found = "no lifecycle services"
        if self.lifecycle:
            state = p.get_state()
            found = state
            if state == "finalized":
                raise NoDriverError(f"{p.driver} is finalized: restart it")
            if state == "unconfigured":
                self.transition("configure", "inactive")
                state = p.get_state()
            if state == "inactive":
                self.transition("activate", "active")
        # after the bring-up: an unconfigured node has not declared its parameters yet
        params = p.get_parameters(["plant.command_timeout", "plant.command_source"], 1.5)
        g.driver_params.update(params)
        source = params.get("plant.command_source", self.exp.command_source)
        if source and source != p.fqn:
            raise NoDriverError(f"{p.driver} accepts flow commands only from {source} "
                                f"(plant.command_source) and the checker is {p.fqn}: run the "
                                f"driver with -p plant.command_source:={p.fqn} for the check")
        if isinstance(params.get("plant.command_timeout"), float):
            g.command_timeout = params["plant.command_timeout"]
            g.command_timeout_from = "the driver's plant.command_timeout"
        elif self.command_timeout is not None:
            g.command_timeout, g.command_timeout_from = self.command_timeout, "--command-timeout"
        else:
            g.command_timeout = self.exp.command_timeout
            g.command_timeout_from = "plant.command_timeout of the parameter files"
        self.log(f"found {p.driver} ({found}; command timeout {g.command_timeout:g} s from "
                 f"{g.command_timeout_from})")
        left = max(1.0, deadline - time.monotonic())
        if not self.wait_samples(20, left):
            if not p.publishers("joint_states"):
                raise NoDriverError(f"{p.driver} publishes no {p.topic('joint_states')} "
                                    f"within {self.timeout:g} s")
            self.log("no samples yet: the checks that need samples will be skipped")

    def baseline(self) -> None:
        """Phase 2: zero flow answered; the graph read at the end."""
        p, g = self.p, self.g
        p.flow = (0.0, 0.0)
        self.spin(0.3)  # the driver's watchdog sees fresh commands first
        length = self.tol.baseline_time if any(
            PHASES[i] == "baseline" and i != "types" for i in self.ids) else 0.5
        self.log(f"baseline: zero flow for {length:g} s")
        t0 = time.monotonic()
        self.spin(length)
        g.phases["baseline"] = (t0, time.monotonic())
        g.publishers = {t: p.publishers(t) for t in ("joint_states", "pressures", "handle_wrench")}
        g.command_subscribers = p.subscribers("flow_command")

    def _test_flows(self, q: tuple[float, float]) -> tuple[float, float]:
        return self.exp.flow_for_speed(q, (self.tol.test_speed_theta, self.tol.test_speed_x))

    def _room(self, q: tuple[float, float], joint: int, sign: int, seconds: float) -> str:
        """'' when a motion of ``seconds`` at the test speed keeps away from the stops."""
        lim = self.exp.limits
        lo, hi = (lim.theta_range, lim.x_range)[joint]
        keep = self.tol.travel_keep * (hi - lo)
        speed = (self.tol.test_speed_theta, self.tol.test_speed_x)[joint]
        end = q[joint] + sign * speed * seconds
        if end > hi - keep or end < lo + keep:
            return (f"at {q[joint]:.3g} the motion would end within {keep:.3g} of the "
                    f"{'upper' if sign > 0 else 'lower'} stop")
        return ""

    def _move(self, joints: Sequence[int], sign: int, seconds: float, phase: str,
              room: float | None = None) -> list[Move]:
        """Command the test flows of ``joints`` (sign ±1) for ``seconds``; record the moves.

        A joint moves only when ``room`` seconds (default ``seconds``) at its test speed keep
        it away from the hard stops.
        """
        q = self.latest_q()
        per = (self.tol.test_speed_theta, self.tol.test_speed_x)
        if q is None:  # the driver stopped publishing
            out = [Move(j, sign, 0.0, sign * per[j], 0.0, 0.0, "no sample to start from",
                        phase) for j in joints]
            self.g.moves.extend(out)
            return out
        flows = self._test_flows(q)
        flow = [0.0, 0.0]
        moves = []
        for j in joints:
            why = self._room(q, j, sign, seconds if room is None else room)
            if not why:
                flow[j] = sign * flows[j]
            moves.append((j, why))
        self.p.flow = (flow[0], flow[1])
        t0 = time.monotonic()
        self.spin(seconds)
        t1 = time.monotonic()
        out = [Move(j, sign, sign * flows[j], sign * per[j], t0, t1, why, phase)
               for j, why in moves]
        self.g.moves.extend(out)
        return out

    def direction(self) -> None:
        """Phase 3: each joint, each sign."""
        if self.latest_q() is None:
            self.g.skipped["direction"] = "no valid joint_states sample to start from (names)"
            return
        self.log("direction: pitch +, pitch -, reach +, reach -")
        t0 = time.monotonic()
        for joint in (0, 1):
            for sign in (1, -1):
                self._move([joint], sign, self.tol.move_time, "direction")
                self.p.flow = (0.0, 0.0)
                self.spin(self.tol.settle_time)
        self.g.phases["direction"] = (t0, time.monotonic())

    def watchdog(self) -> None:
        """Phase 4: moving, then silence."""
        p, g = self.p, self.g
        if self.latest_q() is None:
            g.skipped["watchdog"] = "no valid joint_states sample to start from (names)"
            return
        self.log(f"watchdog: commands stop during a motion (timeout {g.command_timeout:g} s "
                 f"from {g.command_timeout_from})")
        t0 = time.monotonic()
        silence = g.command_timeout + self.tol.watchdog_margin + 0.4
        # a driver without a watchdog keeps moving through the silence
        moves = self._move([0, 1], 1, self.tol.move_time, "watchdog",
                           room=self.tol.move_time + silence)
        if all(m.skipped for m in moves):
            g.skipped["watchdog"] = "; ".join(m.skipped for m in moves)
        p.answering = False
        g.watchdog_last_command = p.last_command
        self.spin(silence)
        p.flow = (0.0, 0.0)
        p.answering = True
        self.spin(self.tol.settle_time)
        g.phases["watchdog"] = (t0, time.monotonic())

    def _stopped_since(self, t: float, joint: int) -> bool:
        """Whether the joint's mean speed over the last 0.15 s (after t) is below threshold.

        The single-source phase ends early on it.
        """
        thr = self.tol.stop_fraction * (self.tol.test_speed_theta, self.tol.test_speed_x)[joint]
        now = time.monotonic()
        if now - t < 0.15:
            return False
        recent = [(r.recv, r.q[joint]) for r in self.g.joints[-400:]
                  if r.problem is None and r.q is not None and r.recv >= now - 0.15]
        if len(recent) < 2 * SPEED_WINDOW:
            return False
        head = median([q for _, q in recent[:SPEED_WINDOW]])
        tail = median([q for _, q in recent[-SPEED_WINDOW:]])
        return abs(tail - head) / max(recent[-1][0] - recent[0][0], 1e-3) < thr

    def source(self) -> None:
        """Phase 5: a second flow_command publisher during a motion."""
        p, g = self.p, self.g
        if self.latest_q() is None:
            g.skipped["source"] = "no valid joint_states sample to start from (names)"
            return
        self.log("single_source: a second flow_command publisher during a motion")
        t0 = time.monotonic()
        limit = max(self.tol.source_stop_limit, self.tol.source_error_limit) + 0.3
        q = self.latest_q()
        sign = -1 if q[0] > 0.5 * sum(self.exp.limits.theta_range) else 1
        why = self._room(q, 0, sign, 0.3 + limit)  # a driver that never stops keeps moving
        if why:
            g.skipped["source"] = why
            return
        flow = sign * self._test_flows(q)[0]
        p.flow = (flow, 0.0)
        self.spin(0.3)
        g.intruder_created = t_i = p.add_intruder()

        def done() -> bool:
            return bool(driver_errors(g, t_i)) and self._stopped_since(t_i, 0)

        try:
            self.spin(limit, done)
        finally:
            p.remove_intruder()
        g.moves.append(Move(0, sign, flow, sign * self.tol.test_speed_theta, t0,
                            time.monotonic(), "", "source"))
        p.flow = (0.0, 0.0)
        self.spin(self.tol.settle_time)
        g.phases["source"] = (t0, time.monotonic())

    def lifecycle_phase(self) -> None:
        """Phase 6: deactivate, flows while inactive, activate; the reconfigure cycle."""
        p, g = self.p, self.g
        if not self.lifecycle:
            return
        if not p.lifecycle_ready(1.0):
            g.skipped["lifecycle"] = f"{p.driver}'s lifecycle services disappeared during the run"
            return
        self.log("lifecycle: deactivate, flows while inactive, activate; deactivate, cleanup, "
                 "configure, activate")
        q = self.latest_q()
        p.flow = (0.0, 0.0)
        self.spin(0.2)
        t_de = time.monotonic()
        if not self.transition("deactivate", "inactive"):
            g.skipped["inactive"] = "deactivate did not reach inactive (see lifecycle)"
        else:
            p.answering = False
            if q is not None:
                p.free_running(self._test_flows(q))
            self.spin(self.tol.inactive_time)
            p.free_running(None)
            self.spin(0.05)
            p.answering = True
            g.phases["inactive"] = (t_de, time.monotonic())
            self.transition("activate", "active")
            t_re = time.monotonic()
            self.wait_samples(int(0.3 * self.exp.control_rate), 3.0)
            g.phases["reactivated"] = (t_re, time.monotonic())
        for name, expected in (("deactivate", "inactive"), ("cleanup", "unconfigured"),
                               ("configure", "inactive"), ("activate", "active")):
            if not self.transition(name, expected):
                return
        t_up = time.monotonic()
        self.wait_samples(50, 5.0)
        self.spin(0.1)
        g.phases["final"] = (t_up, time.monotonic())

    def run(self) -> Gathered:
        """Every phase the selected checks need; the gathered data."""
        self.find()
        self.baseline()
        if self.latest_q() is not None:
            if "direction" in self.phases:
                self.direction()
            if "watchdog" in self.phases:
                self.watchdog()
            if "source" in self.phases:
                self.source()
        else:
            for phase in ("direction", "watchdog", "source"):
                self.g.skipped[phase] = "no valid joint_states sample (see names, finite)"
        if "lifecycle" in self.phases:
            self.lifecycle_phase()
        self.p.flow = (0.0, 0.0)
        self.spin(0.1)
        return self.g
