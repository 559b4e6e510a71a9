"""Test helper process: a node /hpa/probe holding parameters of every type, until SIGTERM.

Prints "ready" once its parameter services are up. ``--many N`` declares N more float
parameters (``extra.p<i>``), about the size of the suite's node parameters for N = 400.
"""

import argparse
import signal

import rclpy
from rclpy.signals import SignalHandlerOptions

PARAMETERS = {
    "gain.rho": 7.000000000007,
    "gain.M_v": [3.0, 0.0, 0.0, 6.0],
    "kind": "passive",
    "count": -3,
    "flags": [True, False],
    "ids": [1, 2, 3],
    "names": ["pitch", "reach"],
    "enabled": True,
}


def main():
    stop = {"flag": False}

    def handler(_s, _f):
        stop["flag"] = True

    signal.signal(signal.SIGINT, handler)
    signal.signal(signal.SIGTERM, handler)
    p = argparse.ArgumentParser()
    p.add_argument("--many", type=int, default=0)
    args = p.parse_args()
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("probe", namespace="/hpa")
    for name, value in PARAMETERS.items():
        node.declare_parameter(name, value)
    for i in range(args.many):
        node.declare_parameter(f"extra.p{i}", 0.1 * i + 1e-7)
    print("ready", flush=True)
    while not stop["flag"]:
        rclpy.spin_once(node, timeout_sec=0.05)
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
