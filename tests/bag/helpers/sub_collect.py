"""Test helper process: collect messages until SIGTERM/SIGINT, then print them as JSON.

Usage: sub_collect.py KIND:TOPIC ...   KIND: float (data[0]), string (data), clock (ns)
Prints "ready" once the subscriptions exist, and at exit one JSON line {topic: [values]}.
"""

import json
import signal
import sys

import rclpy
from rclpy.qos import QoSProfile
from rclpy.signals import SignalHandlerOptions
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64MultiArray, String

KINDS = {
    "float": (Float64MultiArray, lambda m: m.data[0] if len(m.data) else None),
    "string": (String, lambda m: m.data),
    "clock": (Clock, lambda m: m.clock.sec * 1_000_000_000 + m.clock.nanosec),
}


def main():
    stop = {"flag": False}

    def handler(_s, _f):
        stop["flag"] = True

    signal.signal(signal.SIGINT, handler)
    signal.signal(signal.SIGTERM, handler)
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("hpa_test_sub")
    got = {}
    for spec in sys.argv[1:]:
        kind, topic = spec.split(":", 1)
        cls, extract = KINDS[kind]
        got[topic] = []
        node.create_subscription(
            cls, topic, lambda m, t=topic, f=extract: got[t].append(f(m)), QoSProfile(depth=1000)
        )
    print("ready", flush=True)
    while not stop["flag"]:
        rclpy.spin_once(node, timeout_sec=0.05)
    print(json.dumps(got), flush=True)
    node.destroy_node()
    rclpy.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
