"""Test helper process: publish numbered messages on several topics.

Usage: pub_seq.py [--count N | --forever] [--rate HZ] [--sim-clock START_S] KIND:TOPIC ...

KIND is ``float`` (Float64MultiArray data=[seq, wall_time]), ``joint`` (JointState
name=["j<seq>"], position=[seq], header.stamp=wall time) or ``diag`` (DiagnosticArray with
status name "s<seq>"). With --sim-clock, /clock is published before each round with
START_S + seq / RATE seconds. Waits until every data publisher has a subscriber, prints
"matched", publishes, then prints one JSON line {"sent": {topic: [[seq, wall_time], ...]}}.
"""

import argparse
import json
import signal
import sys
import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.qos import QoSProfile
from rclpy.signals import SignalHandlerOptions
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray


def make(kind, seq, now):
    if kind == "float":
        return Float64MultiArray(data=[float(seq), now])
    if kind == "joint":
        msg = JointState(name=[f"j{seq}"], position=[float(seq)])
        msg.header.stamp.sec, ns = divmod(int(now * 1e9), 1_000_000_000)
        msg.header.stamp.nanosec = ns
        msg.header.frame_id = "base"
        return msg
    if kind == "diag":
        return DiagnosticArray(status=[DiagnosticStatus(name=f"s{seq}", message=repr(now))])
    raise ValueError(kind)


TYPES = {"float": Float64MultiArray, "joint": JointState, "diag": DiagnosticArray}


def main():
    p = argparse.ArgumentParser()
    p.add_argument("specs", nargs="+")
    p.add_argument("--count", type=int, default=100)
    p.add_argument("--forever", action="store_true")
    p.add_argument("--rate", type=float, default=300.0)
    p.add_argument("--sim-clock", type=float, default=None)
    p.add_argument("--match-timeout", type=float, default=30.0)
    args = p.parse_args()
    stop = {"flag": False}

    def handler(_s, _f):
        stop["flag"] = True

    signal.signal(signal.SIGINT, handler)
    signal.signal(signal.SIGTERM, handler)
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("hpa_test_pub")
    pubs = []
    for spec in args.specs:
        kind, topic = spec.split(":", 1)
        pubs.append((kind, topic, node.create_publisher(TYPES[kind], topic, QoSProfile(depth=100))))
    clock_pub = None
    if args.sim_clock is not None:
        clock_pub = node.create_publisher(Clock, "/clock", QoSProfile(depth=100))
    deadline = time.monotonic() + args.match_timeout
    while not all(pub.get_subscription_count() > 0 for _, _, pub in pubs):
        if time.monotonic() > deadline or stop["flag"]:
            print("match timeout", flush=True)
            return 3
        time.sleep(0.02)
    print("matched", flush=True)
    # Let the other side finish matching the endpoints too.
    time.sleep(0.3)
    sent = {topic: [] for _, topic, _ in pubs}
    period = 1.0 / args.rate
    t_next = time.monotonic()
    seq = 0
    while not stop["flag"] and (args.forever or seq < args.count):
        if clock_pub is not None:
            clock = Clock()
            t = int(args.sim_clock * 1e9) + int(seq * period * 1e9)
            clock.clock.sec, clock.clock.nanosec = divmod(t, 1_000_000_000)
            clock_pub.publish(clock)
        for kind, topic, pub in pubs:
            now = time.time()
            pub.publish(make(kind, seq, now))
            sent[topic].append([seq, now])
        seq += 1
        t_next += period
        delay = t_next - time.monotonic()
        if delay > 0:
            time.sleep(delay)
    print("published", seq, flush=True)
    # Reliable delivery of the last samples before the writers go away.
    end = time.monotonic() + 1.0
    while time.monotonic() < end and not (args.forever and stop["flag"]):
        time.sleep(0.05)
    print(json.dumps({"sent": sent}), flush=True)
    node.destroy_node()
    rclpy.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
