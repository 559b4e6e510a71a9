"""What each per-sample message of the suite costs: building it, and publishing it.

Each message the nodes send every sample is built with the nodes' own converters from one
real sample of ``amplify_sine`` (the sensor trio, ground truth, flow command, controller state,
guidance force, /clock; the markers, which the plant sends decimated, for comparison), then
published 2000 times in bursts (one per "sample", the order rotated) with 0, 1 and 2
subscriptions in a separate process (the
recorder and a controller are such subscribers). The figures: the publishing thread's CPU
time per call (``time.thread_time``: serialization and the DDS write), median over the calls;
the whole process's CPU per publish, one topic at a time (DDS's own threads included), mean,
minus the same loop without the publish; and the CPU time of building the message from the
core's values. Never asserted in tests; a machine shared with other jobs adds noise.

::

    python -m hpa_analysis.bench_messages [--n 2000] [--json]

``subscribe`` is the child's entry point.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from typing import Any

__all__ = ["MESSAGES", "suite_messages", "build_messages", "main"]

#: the three sensor messages of a sample, built in one call (``measurement_to_msgs``)
TRIO = ("/hpa/joint_states", "/hpa/pressures", "/hpa/handle_wrench")

#: (topic, who sends it per sample, when)
MESSAGES = (
    ("/hpa/joint_states", "plant", "every sample"),
    ("/hpa/pressures", "plant", "every sample"),
    ("/hpa/handle_wrench", "plant", "every sample"),
    ("/clock", "plant", "every sample in lock-step (and with plant.slow_clock)"),
    ("/hpa/sim/ground_truth", "plant", "lock-step: every sample; real time: while subscribed"),
    ("/hpa/flow_command", "controller", "every sample"),
    ("/hpa/controller_state", "controller",
     "lock-step: every sample; real time: while subscribed (with W)"),
    ("/hpa/guidance_force", "guidance", "every sample, in guidance scenarios"),
    ("/hpa/markers", "plant", "decimated (plant.marker_rate)"),
)


def _builders(stamp_ns: int) -> dict[str, Callable[[], Any]]:
    """Builders of every per-sample message from one sample of ``amplify_sine``.

    Keyed by topic; ``"trio"`` builds the three sensor messages in one call, as the nodes do.
    """
    from hpa_core.setup_run import load_run, make_controller
    from hpa_core.sim_rig import SimulatedRig
    from hpa_ros.convert import (
        controller_state,
        flow_command,
        guidance_force,
        labelled,
        measurement_to_msgs,
        ns_to_time,
    )
    from hpa_ros.markers import arm_markers
    from rosgraph_msgs.msg import Clock

    run = load_run("amplify_sine")
    rig = SimulatedRig(run.rig, run.scenario, run.loop)
    rig.open()
    m = rig.read()
    out = make_controller(run).step(m, (0.0, 0.0))
    flat = out.flat()
    stamp = ns_to_time(stamp_ns)
    F_a = rig.actuator_force(m)
    names, values = rig.truth_row()
    return {
        "trio": lambda: measurement_to_msgs(m, stamp, F_a),
        "/clock": lambda: Clock(clock=stamp),
        "/hpa/sim/ground_truth": lambda: labelled(stamp, names, values),
        "/hpa/flow_command": lambda: flow_command(stamp, 1e-5, 2e-5),
        "/hpa/controller_state": lambda: controller_state(stamp, flat),
        "/hpa/guidance_force": lambda: guidance_force(stamp, (1.0, 2.0)),
        "/hpa/markers": lambda: arm_markers(stamp, rig.tip(), m.F_handle),
    }


def suite_messages(topics: Sequence[str], stamp_ns: int = 1) -> list[tuple[str, Any]]:
    """``(topic, message)`` for each of ``topics``, built as the nodes build them."""
    b = _builders(stamp_ns)
    msgs = dict(zip(TRIO, b.pop("trio")(), strict=True))
    msgs.update((t, f()) for t, f in b.items())
    return [(t, msgs[t]) for t in topics]


def build_messages() -> dict[str, tuple[object, float]]:
    """Every message of :data:`MESSAGES` from one sample, with its build time [s]."""
    res: dict[str, tuple[object, float]] = {}
    for key, fn in _builders(1_000_000).items():
        fn()
        t0 = time.thread_time()
        for _ in range(500):
            msg = fn()
        dt = (time.thread_time() - t0) / 500
        if key == "trio":
            for topic, x in zip(TRIO, msg, strict=True):
                res[topic] = (x, dt / 3)  # the trio is built in one call: a third each
        else:
            res[key] = (msg, dt)
    return res


def subscribe(count: int, seconds: float) -> None:
    """(child) ``count`` subscriptions on every topic, spun for ``seconds``."""
    import rclpy
    from hpa_ros.topics import DATA_QOS
    from rclpy.experimental import EventsExecutor

    msgs = build_messages()
    rclpy.init()
    node = rclpy.create_node("bench_messages_sub", namespace="hpa")
    subs = [node.create_subscription(type(msg), topic, lambda _m: None, DATA_QOS)
            for topic, (msg, _) in msgs.items() for _ in range(count)]
    ex = EventsExecutor()
    ex.add_node(node)
    print("ready", flush=True)
    end = time.monotonic() + seconds
    try:
        while time.monotonic() < end:
            ex.spin_once(timeout_sec=0.05)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        return  # SIGTERM from the parent: rclpy's handler has shut the context down
    del subs
    node.destroy_node()
    rclpy.shutdown()


def _publish_costs(n: int, subscribers: int, domain: int) -> dict[str, tuple[float, float]]:
    """Per topic, with ``subscribers`` subscriptions in another process, two costs [µs].

    The median CPU of the publishing thread per call in a burst, and the process's mean CPU
    per publish (DDS threads included).
    """
    import rclpy
    from hpa_ros.topics import DATA_QOS

    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    child = None
    if subscribers:
        child = subprocess.Popen([sys.executable, "-m", "hpa_analysis.bench_messages",
                                  "subscribe", "--count", str(subscribers), "--seconds", "600"],
                                 stdout=subprocess.PIPE, text=True, env=env)
        if child.stdout.readline().strip() != "ready":
            raise RuntimeError("the subscriber process did not start")
    msgs = build_messages()
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    try:
        node = rclpy.create_node("bench_messages_pub", namespace="hpa", context=ctx)
        pubs = {t: node.create_publisher(type(x), t, DATA_QOS) for t, (x, _) in msgs.items()}
        end = time.monotonic() + 30
        while subscribers and time.monotonic() < end and not all(
                p.get_subscription_count() >= subscribers for p in pubs.values()):
            time.sleep(0.05)
        time.sleep(0.5)
        costs: dict[str, list[float]] = {t: [] for t in pubs}
        order = list(pubs)
        for i in range(n):
            # a burst per "sample", its order rotated: the first publish after a pause costs
            # more (the thread's caches are cold), and no topic should always pay for it
            for t in order[i % len(order):] + order[:i % len(order)]:
                p, msg = pubs[t], msgs[t][0]
                c0 = time.thread_time()
                p.publish(msg)
                costs[t].append(time.thread_time() - c0)
            time.sleep(0.0005)
        # the whole process (DDS threads included), one topic at a time, minus an idle loop
        def loop(publish) -> float:
            c0 = time.process_time()
            for _ in range(n):
                publish()
                time.sleep(0.0005)
            return (time.process_time() - c0) / n
        idle = loop(lambda: None)
        proc = {t: max(0.0, loop(lambda p=p, m=msgs[t][0]: p.publish(m)) - idle)
                for t, p in pubs.items()}
        return {t: (1e6 * statistics.median(v), 1e6 * proc[t]) for t, v in costs.items()}
    finally:
        rclpy.shutdown(context=ctx)
        if child is not None:
            child.terminate()
            child.wait(timeout=30)


def main(argv: list[str] | None = None) -> int:
    """``python -m hpa_analysis.bench_messages``: the table (markdown) or one JSON object."""
    ap = argparse.ArgumentParser(prog="python -m hpa_analysis.bench_messages",
                                 description="Cost of each per-sample message (see the module).")
    sub = ap.add_subparsers(dest="cmd")
    s = sub.add_parser("subscribe", help="(the child) subscriptions on every topic")
    s.add_argument("--count", type=int, required=True)
    s.add_argument("--seconds", type=float, required=True)
    ap.add_argument("--n", type=int, default=2000, help="publishes per topic and count")
    ap.add_argument("--domain", type=int, default=(os.getpid() % 50) + 150)
    ap.add_argument("--json", action="store_true", help="one JSON object instead of the table")
    args = ap.parse_args(argv)
    if args.cmd == "subscribe":
        subscribe(args.count, args.seconds)
        return 0
    load0 = os.getloadavg()
    built = {t: 1e6 * dt for t, (_, dt) in build_messages().items()}
    try:
        pub = {k: _publish_costs(args.n, k, args.domain) for k in (0, 1, 2)}
    except RuntimeError as exc:
        print(f"bench_messages: {exc}", file=sys.stderr)
        return 1
    res = {"load_before": load0, "load_after": os.getloadavg(), "build_us": built,
           "publish_us": pub}
    if args.json:
        print(json.dumps(res))
        return 0
    print(f"Load average {load0[0]:.2f} before, {res['load_after'][0]:.2f} after "
          f"(1 min); medians over {args.n} publishes per topic and subscriber count.\n")
    print("| message | sent by | when | build [µs] | publish in a burst, thread CPU, 0 / 1 / 2 "
          "subscribers [µs] | publish, process CPU, 0 / 1 / 2 subscribers [µs] |")
    print("|---|---|---|---|---|---|")
    for topic, who, when in MESSAGES:
        p = " / ".join(f"{pub[k][topic][0]:.0f}" for k in (0, 1, 2))
        q = " / ".join(f"{pub[k][topic][1]:.0f}" for k in (0, 1, 2))
        print(f"| `{topic}` | {who} | {when} | {built[topic]:.1f} | {p} | {q} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
