"""The bare floor of the benchmarks: a toy three-process rclpy loop with the suite's messages.

``python -m hpa_procs.bench_floor ROLE --mode realtime|lockstep --duration S`` runs one of

* ``plant``: publishes ``joint_states``, ``pressures`` (JointState) and ``handle_wrench``
  (WrenchStamped) per sample, like ``hpa-plant``. Real time: a 1 kHz timer, each tick
  applies the latest ``flow_command`` and publishes the next sample; lock-step: the next
  sample goes out when the command answering the current one arrives (ping-pong). It prints
  one JSON line at the end: rate, fraction of ticks applying the answer to the previous
  sample, state→command latency p50/p99, process CPU per sample.
* ``controller``: answers each complete sample with ``flow_command`` and a 30-value
  ``controller_state`` (JointState), like ``hpa-controller`` (no control math).
* ``guidance``: answers each complete sample with ``guidance_force``.
* ``recorder``: a raw subscription on every topic (what a recorder's DDS side costs).

Same topics, QoS (``hpa_ros.topics.DATA_QOS`` / ``input_qos``), message types and executor
(``EventsExecutor``) as the suite: what is left of the suite's cost above this floor is the
suite's own work. ``hpa-bench`` starts these processes and measures them in the same run.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import rclpy
from geometry_msgs.msg import WrenchStamped
from hpa_ros.convert import ns_to_time, time_to_ns
from hpa_ros.topics import (
    CONTROLLER_STATE,
    DATA_QOS,
    FLOW_COMMAND,
    GUIDANCE_FORCE,
    HANDLE_WRENCH,
    JOINT_NAMES,
    JOINT_STATES,
    NAMESPACE,
    PRESSURES,
    input_qos,
)
from rclpy.experimental import EventsExecutor
from sensor_msgs.msg import JointState

STATE = ((JOINT_STATES, JointState), (PRESSURES, JointState), (HANDLE_WRENCH, WrenchStamped))
PERIOD_NS = 1_000_000


def _js(names, pos=(), vel=(), eff=()) -> JointState:
    m = JointState()
    m.name = list(names)
    m.position, m.velocity, m.effort = list(pos), list(vel), list(eff)
    return m


def _pct(v: list[float], q: float) -> float:
    v = sorted(v)
    return v[min(len(v) - 1, int(q * len(v)))] if v else 0.0


def run(role: str, mode: str, duration: float) -> dict:
    """Run one toy node for ``duration`` seconds of activity; return its figures."""
    from hpa_ros.discovery import default_discovery_range

    default_discovery_range()  # the suite's transports (loopback in LOCALHOST mode)
    rclpy.init()
    node = rclpy.create_node(f"floor_{role}", namespace=NAMESPACE)
    ex = EventsExecutor()
    ex.add_node(node)
    lock = mode == "lockstep"
    qos = input_qos(lock)
    out: dict = {"role": role, "mode": mode}
    st: dict = {"n": 0, "t0": None, "done": False}

    if role == "plant":
        pubs = [node.create_publisher(t, name, DATA_QOS) for name, t in STATE]
        js = _js(JOINT_NAMES, (0.1, 0.6), (0.0, 0.0), (1.0, 2.0))
        pr = _js(("pitch_cap", "pitch_rod", "reach_motor_a", "reach_motor_b"), (1e6, 1e5, 5e6, 5e6))
        wr = WrenchStamped()
        sent: dict[int, float] = {}
        lat: list[float] = []
        ages = [0, 0, 0, 0]
        cmd = {"ns": None}
        k = {"k": 0, "ns": 0}

        def emit() -> None:
            ns = k["k"] * PERIOD_NS if lock else node.get_clock().now().nanoseconds
            stamp = ns_to_time(ns)
            js.header.stamp = pr.header.stamp = wr.header.stamp = stamp
            for p, m in zip(pubs, (js, pr, wr), strict=True):
                p.publish(m)
            sent[ns] = time.monotonic()
            if len(sent) > 200:
                sent.pop(next(iter(sent)))
            k["ns"] = ns
            k["k"] += 1

        def on_cmd(msg: JointState) -> None:
            ns = time_to_ns(msg.header.stamp)
            s = sent.get(ns)
            if s is not None and st["t0"] is not None:
                lat.append(time.monotonic() - s)
            cmd["ns"] = ns
            if lock and not st["done"] and ns == k["ns"]:
                st["n"] += 1
                emit()

        node.create_subscription(JointState, FLOW_COMMAND, on_cmd, qos)

        def tick() -> None:
            if st["done"]:
                return
            st["n"] += 1
            c = cmd["ns"]
            ages[3 if c is None else min(2, max(0, round((k["ns"] - c) / PERIOD_NS)))] += 1
            emit()

        # wait for the controller, then run
        deadline = time.monotonic() + 60
        while (node.count_subscribers(f"/{NAMESPACE}/{JOINT_STATES}") < 1
               or node.count_publishers(f"/{NAMESPACE}/{FLOW_COMMAND}") < 1):
            ex.spin_once(timeout_sec=0.05)
            if time.monotonic() > deadline:
                raise SystemExit("floor plant: no controller after 60 s")
        time.sleep(0.5)  # let the other subscriptions match
        ex.spin_once(timeout_sec=0.05)
        st["t0"] = time.monotonic()
        cpu0 = time.process_time()
        if lock:
            emit()
            timer = node.create_timer(0.5, lambda: emit() if time.monotonic() - sent.get(
                k["ns"], 0.0) > 0.5 else None)  # resend a lost sample
        else:
            timer = node.create_timer(PERIOD_NS * 1e-9, tick)
        while time.monotonic() - st["t0"] < duration:
            ex.spin_once(timeout_sec=0.1)
        st["done"] = True
        wall = time.monotonic() - st["t0"]
        cpu = time.process_time() - cpu0
        node.destroy_timer(timer)
        n = st["n"]
        out.update(rate_hz=n / wall, samples=n, cpu_per_sample_us=1e6 * cpu / max(n, 1),
                   latency_p50_ms=1e3 * _pct(lat, 0.5), latency_p99_ms=1e3 * _pct(lat, 0.99),
                   age0_fraction=ages[0] / max(1, sum(ages)) if not lock else 1.0)
    else:
        pending: dict[int, int] = {}
        if role == "controller":
            pub_flow = node.create_publisher(JointState, FLOW_COMMAND, DATA_QOS)
            pub_state = node.create_publisher(JointState, CONTROLLER_STATE, DATA_QOS)
            flow = _js(("Q_theta", "Q_x"), (0.0, 0.0))
            cs = _js([f"v{i}" for i in range(30)], [0.0] * 30)

            def answer(stamp) -> None:
                flow.header.stamp = cs.header.stamp = stamp
                pub_flow.publish(flow)
                pub_state.publish(cs)
        elif role == "guidance":
            pub_g = node.create_publisher(JointState, GUIDANCE_FORCE, DATA_QOS)
            gf = _js(JOINT_NAMES, (), (), (0.0, 0.0))

            def answer(stamp) -> None:
                gf.header.stamp = stamp
                pub_g.publish(gf)
        else:  # recorder: raw subscriptions, count only
            answer = None

        def on_state(msg) -> None:
            if st["t0"] is None:
                st["t0"] = time.monotonic()
                st["cpu0"] = time.process_time()
            st["last"] = time.monotonic()
            if answer is None:
                st["n"] += 1
                return
            ns = time_to_ns(msg.header.stamp)
            c = pending.get(ns, 0) + 1
            if c == 3:
                pending.pop(ns, None)
                st["n"] += 1
                answer(msg.header.stamp)
            else:
                pending[ns] = c
                if len(pending) > 100:
                    pending.pop(next(iter(pending)))

        if answer is None:
            topics = [*STATE, (FLOW_COMMAND, JointState), (CONTROLLER_STATE, JointState)]
            for name, t in topics:
                node.create_subscription(t, name, lambda _b: on_state(None), qos, raw=True)
        else:
            for name, t in STATE:
                node.create_subscription(t, name, on_state, qos)
        print("ready", flush=True)
        deadline = time.monotonic() + duration + 90
        while time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.1)
            if st["t0"] is not None and time.monotonic() - st.get("last", 0) > 2.0:
                break  # the plant stopped
        cpu = time.process_time() - st.get("cpu0", time.process_time())
        out.update(samples=st["n"], cpu_per_sample_us=1e6 * cpu / max(st["n"], 1))
    node.destroy_node()
    rclpy.try_shutdown()
    return out


def main(argv: list[str] | None = None) -> int:
    """Entry point (``python -m hpa_procs.bench_floor``)."""
    ap = argparse.ArgumentParser(prog="python -m hpa_procs.bench_floor", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("role", choices=("plant", "controller", "guidance", "recorder"))
    ap.add_argument("--mode", choices=("realtime", "lockstep"), default="realtime")
    ap.add_argument("--duration", type=float, default=5.0)
    a = ap.parse_args(argv)
    print(json.dumps(run(a.role, a.mode, a.duration)), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
