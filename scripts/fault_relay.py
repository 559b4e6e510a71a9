"""A fault-injecting relay between the plant and the controller (issue 11's fault harness).

The plant publishes its sensors on ``/hpa/raw/<topic>`` and the controller its flow commands
on ``/hpa/raw/flow_command`` (remapped); this node (``/hpa/fault_relay``, the plant's
``plant.command_source``) forwards them to the suite's names, injecting one fault after the
other on a schedule of its own wall clock from the first sensor sample::

    warm-up WARMUP s, then for each fault: ACTIVE s with the fault, CLEAR s without

Faults (both directions unless said): ``none`` (a baseline window), ``drop`` (every second
message), ``delay`` (held 20 ms), ``duplicate`` (each message twice), ``reorder`` (pairs
swapped), ``corrupt`` (a random bit of one value flipped), ``nan_storm`` (every value NaN),
``huge`` (every value 1e12), ``future`` (stamps +2 s), ``past`` (stamps −2 s),
``second_publisher`` (a second node publishes ``flow_command`` 1e-3 m³/s at 200 Hz),
``clock_jump`` (the senders' clocks step +0.3 s: every stamp shifted while active).

At the end it prints one JSON line: the schedule (relay wall time and ROS time of each
window) and the messages injected per fault.

    python scripts/fault_relay.py [--faults drop,delay,...] [--warmup 1] [--active 0.5]
        [--clear 1] [--seed 1] --ros-args ...
"""

from __future__ import annotations

import argparse
import json
import math
import random
import struct
import sys
import time
from collections import Counter, deque

FAULTS = ("none", "drop", "delay", "duplicate", "reorder", "corrupt", "nan_storm", "huge", "future",
          "past", "second_publisher", "clock_jump")
SENSORS = ("joint_states", "pressures", "handle_wrench")


def _values(msg):
    """(getter, setter) pairs of every float of a JointState or WrenchStamped."""
    if hasattr(msg, "wrench"):
        out = []
        for part in (msg.wrench.force, msg.wrench.torque):
            for f in ("x", "y", "z"):
                out.append((lambda p=part, f=f: getattr(p, f),
                            lambda v, p=part, f=f: setattr(p, f, v)))
        return out
    out = []
    for field in ("position", "velocity", "effort"):
        n = len(getattr(msg, field))
        for i in range(n):
            def get(field=field, i=i):
                return getattr(msg, field)[i]

            def put(v, field=field, i=i):
                vals = list(getattr(msg, field))
                vals[i] = v
                setattr(msg, field, vals)
            out.append((get, put))
    return out


def _flip_bit(x: float, rng: random.Random) -> float:
    (bits,) = struct.unpack("<Q", struct.pack("<d", x))
    bits ^= 1 << rng.randrange(64)
    return struct.unpack("<d", struct.pack("<Q", bits))[0]


def _shift(msg, ns: int) -> None:
    t = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec + ns
    t = max(t, 0)
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(t, 1_000_000_000)


def main(argv: list[str] | None = None) -> int:
    """Run the relay until SIGINT/SIGTERM or the end of the schedule (+ CLEAR)."""
    import rclpy
    from geometry_msgs.msg import WrenchStamped
    from hpa_ros.convert import flow_command
    from hpa_ros.topics import DATA_QOS, REALTIME_INPUT_QOS
    from rclpy.signals import SignalHandlerOptions
    from sensor_msgs.msg import JointState

    argv = list(sys.argv[1:] if argv is None else argv)
    ros = argv[argv.index("--ros-args"):] if "--ros-args" in argv else []
    own = argv[:len(argv) - len(ros)]
    p = argparse.ArgumentParser(description="fault-injecting relay")
    p.add_argument("--faults", default=",".join(FAULTS))
    p.add_argument("--warmup", type=float, default=1.0)
    p.add_argument("--active", type=float, default=0.5)
    p.add_argument("--clear", type=float, default=1.0)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--lockstep", action="store_true",
                   help="deep reliable QoS (every sample matters in lock-step)")
    a = p.parse_args(own)
    faults = [f for f in a.faults.split(",") if f]
    unknown = set(faults) - set(FAULTS)
    if unknown:
        print(f"fault_relay: unknown faults {sorted(unknown)}", file=sys.stderr)
        return 2
    rng = random.Random(a.seed)
    stop = {"flag": False}
    import signal

    signal.signal(signal.SIGINT, lambda *_: stop.update(flag=True))
    signal.signal(signal.SIGTERM, lambda *_: stop.update(flag=True))
    from hpa_ros.discovery import default_discovery_range

    default_discovery_range()  # localhost only, loopback transports (docs/security.md)
    rclpy.init(args=["fault_relay", *ros], signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("fault_relay", namespace="hpa")
    qos = DATA_QOS if a.lockstep else REALTIME_INPUT_QOS
    types = {"joint_states": JointState, "pressures": JointState,
             "handle_wrench": WrenchStamped, "flow_command": JointState}
    pubs = {t: node.create_publisher(c, t, qos) for t, c in types.items()}
    injected: Counter[str] = Counter()
    schedule: list[dict] = []
    t0 = [None]
    held: deque = deque()          # (release monotonic, topic, msg) for "delay"
    pending: dict[str, object] = {}  # reorder: the message waiting for its successor
    second = {"node": None, "pub": None, "next": 0.0}

    def current(now: float) -> str | None:
        if t0[0] is None:
            return None
        t = now - t0[0] - a.warmup
        if t < 0:
            return None
        i, r = divmod(t, a.active + a.clear)
        i = int(i)
        if i >= len(faults) or r >= a.active:
            return None
        return faults[i]

    def forward(topic: str, msg, fault: str | None, now: float) -> None:
        if fault is None or fault == "none":  # "none": a baseline window
            pubs[topic].publish(msg)
            return
        if fault == "drop":
            if injected["drop_seen_" + topic] % 2 == 0:
                injected["drop_seen_" + topic] += 1
                injected[fault] += 1
                return
            injected["drop_seen_" + topic] += 1
        elif fault == "delay":
            held.append((now + 0.02, topic, msg))
            injected[fault] += 1
            return
        elif fault == "duplicate":
            pubs[topic].publish(msg)
            injected[fault] += 1
        elif fault == "reorder":
            if topic in pending:
                pubs[topic].publish(msg)
                pubs[topic].publish(pending.pop(topic))
                injected[fault] += 1
                return
            pending[topic] = msg
            return
        elif fault == "corrupt":
            vals = _values(msg)
            get, put = vals[rng.randrange(len(vals))]
            put(_flip_bit(float(get()), rng))
            injected[fault] += 1
        elif fault in ("nan_storm", "huge"):
            for _get, put in _values(msg):
                put(math.nan if fault == "nan_storm" else 1e12)
            injected[fault] += 1
        elif fault in ("future", "past", "clock_jump"):
            _shift(msg, {"future": 2_000_000_000, "past": -2_000_000_000,
                         "clock_jump": 300_000_000}[fault])
            injected[fault] += 1
        pubs[topic].publish(msg)

    def make_cb(topic: str):
        def cb(msg) -> None:
            now = time.monotonic()
            if t0[0] is None and topic in SENSORS:
                t0[0] = now
            forward(topic, msg, current(now), now)
        return cb

    subs = [node.create_subscription(c, f"raw/{t}", make_cb(t), qos) for t, c in types.items()]
    del subs  # kept alive by the node
    from rclpy.executors import SingleThreadedExecutor

    ex = SingleThreadedExecutor()
    ex.add_node(node)
    last_fault = None
    end = None
    while not stop["flag"]:
        ex.spin_once(timeout_sec=0.001)
        now = time.monotonic()
        while held and held[0][0] <= now:
            _, topic, msg = held.popleft()
            pubs[topic].publish(msg)
        for topic in list(pending):
            if current(now) != "reorder":
                pubs[topic].publish(pending.pop(topic))
        fault = current(now)
        if fault != last_fault:
            ros_ns = node.get_clock().now().nanoseconds
            if last_fault is not None:
                schedule[-1].update(end_wall=now - t0[0], end_ros_ns=ros_ns)
            if fault is not None:
                schedule.append({"fault": fault, "start_wall": now - t0[0], "start_ros_ns": ros_ns})
            if fault == "second_publisher":
                second["node"] = rclpy.create_node("intruder", namespace="hpa")
                second["pub"] = second["node"].create_publisher(JointState, "flow_command", qos)
            elif last_fault == "second_publisher" and second["node"] is not None:
                second["node"].destroy_publisher(second["pub"])
                second["node"].destroy_node()
                second["node"] = None
            last_fault = fault
        if fault == "second_publisher" and now >= second["next"]:
            second["pub"].publish(flow_command(node.get_clock().now().to_msg(), 1e-3, 1e-3))
            injected[fault] += 1
            second["next"] = now + 0.005
        if t0[0] is not None and end is None and len(schedule) == len(faults) and fault is None:
            end = now + a.clear
        if end is not None and now >= end:
            break
    info = {"schedule": schedule,
            "injected": {f: injected[f] for f in faults},
            "warmup": a.warmup, "active": a.active, "clear": a.clear}
    print(json.dumps(info), flush=True)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
