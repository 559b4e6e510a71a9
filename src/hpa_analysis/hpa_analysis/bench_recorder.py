"""End-to-end recorder benchmark: the suite's messages through DDS into ``hpa-record``.

The write path alone (``hpa_analysis.bench.recorder_throughput``) leaves out what a recording
really costs: DDS delivery, the recorder's take loop and its counters. Here a publisher process
sends the suite's five per-sample messages (joint_states, pressures, handle_wrench,
controller_state, flow_command, in turn) at a fixed total rate for a few seconds, while
``hpa-record`` (a separate process, as in the suite) records them. A rate passes when every
message published is in the bag: ``written`` equals ``published`` on every topic and the
recorder counts no drop, no DDS loss and no sequence gap. The publisher sends the messages
already serialized (``Publisher.publish(bytes)``, the CDR of the real messages), so that the
publisher, one process on one core, is not what limits the rate; the recorder takes raw CDR and
never deserializes, as rosbag2 does.

::

    python -m hpa_analysis.bench_recorder [--rates 5000,10000,20000,30000] [--seconds 3]

prints one JSON object (per rate: published, written, lost, achieved rates, the verdict) and
the highest rate with zero loss. ``publish`` is the child's entry point.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

__all__ = ["TOPICS", "run_rate", "ladder", "main"]

TOPICS = ("/hpa/joint_states", "/hpa/pressures", "/hpa/handle_wrench",
          "/hpa/controller_state", "/hpa/flow_command")


def _messages() -> list[tuple[str, object, bytes]]:
    """The suite's per-sample messages, built by the nodes' own converters, and their CDR."""
    from rclpy.serialization import serialize_message

    from .bench_messages import suite_messages

    return [(t, x, serialize_message(x)) for t, x in suite_messages(TOPICS)]


def publish(rate: float, seconds: float, serialize: bool = False) -> dict:
    """Publish the five messages in turn at ``rate`` msg/s in total for ``seconds`` (child).

    ``serialize``: publish the message objects (rclpy serializes each one) instead of their
    CDR.
    """
    import rclpy
    from hpa_ros.topics import DATA_QOS

    msgs = _messages()
    rclpy.init()
    node = rclpy.create_node("bench_publisher", namespace="hpa")
    pubs = [node.create_publisher(type(x), t, DATA_QOS) for t, x, _ in msgs]
    end = time.monotonic() + 30.0
    while time.monotonic() < end and not all(p.get_subscription_count() for p in pubs):
        time.sleep(0.05)
    if not all(p.get_subscription_count() for p in pubs):
        raise SystemExit("bench_recorder publish: no recorder subscribed within 30 s")
    time.sleep(0.5)  # let the matches settle on both sides
    raws = [x if serialize else raw for _, x, raw in msgs]
    n = 0
    per = [0] * len(pubs)
    t0 = time.monotonic()
    while True:
        now = time.monotonic()
        if now - t0 >= seconds:
            break
        due = int((now - t0) * rate) + 1
        while n < due:  # catch up in a burst after a stall: the rate is a total, not a cadence
            i = n % len(pubs)
            pubs[i].publish(raws[i])
            per[i] += 1
            n += 1
        time.sleep(0.0005)
    wall = time.monotonic() - t0
    time.sleep(1.0)  # reliable QoS: let the last messages be delivered before leaving
    node.destroy_node()
    rclpy.shutdown()
    return {"published": n, "seconds": wall, "rate": n / wall,
            "per_topic": dict(zip(TOPICS, per, strict=True))}


def _env(domain: int) -> dict[str, str]:
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(domain)
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    return env


def run_rate(rate: float, seconds: float, domain: int, serialize: bool = False) -> dict:
    """One rate: ``hpa-record`` and the publisher as two processes; counts compared."""
    tmp = Path(tempfile.mkdtemp(prefix="hpa-bench-e2e."))
    env = _env(domain)
    rec = subprocess.Popen(
        [shutil.which("hpa-record") or "hpa-record", "-o", str(tmp / "bag"), "--topics", *TOPICS,
         "--no-node-params", "--json", "--warn-after", "0"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        pub = subprocess.run([sys.executable, "-m", "hpa_analysis.bench_recorder", "publish",
                              "--rate", str(rate), "--seconds", str(seconds),
                              *(["--serialize"] if serialize else [])],
                             capture_output=True, text=True, env=env, timeout=seconds + 90)
        if pub.returncode != 0:
            raise RuntimeError(pub.stderr.strip().splitlines()[-1] if pub.stderr.strip()
                               else f"publisher exit {pub.returncode}")
        sent = json.loads(pub.stdout.strip().splitlines()[-1])
        rec.terminate()
        out, err = rec.communicate(timeout=60)
    finally:
        if rec.poll() is None:
            rec.kill()
            rec.communicate()
        shutil.rmtree(tmp, ignore_errors=True)
    lines = [ln for ln in out.splitlines() if ln.startswith("{")]
    if not lines:
        raise RuntimeError(f"hpa-record printed no summary (exit {rec.returncode}): "
                           f"{err.strip().splitlines()[-1:]}")
    summary = json.loads(lines[-1])
    topics = summary.get("topics", {})
    written = {t: int(topics.get(t, {}).get("written", 0)) for t in TOPICS}
    missing = {t: sent["per_topic"][t] - written[t] for t in TOPICS}
    lost = sum(max(v, 0) for v in missing.values())
    counters = {k: int(summary.get(k, 0)) for k in ("dropped", "lost_dds", "sequence_gaps")}
    return {"target_rate": rate, "published": sent["published"],
            "publish_rate": sent["rate"], "written": sum(written.values()),
            "missing": lost, "recorder_counters": counters,
            "zero_loss": lost == 0 and not any(counters.values()),
            "load_after": os.getloadavg()[0]}


def ladder(rates: list[float], seconds: float, domain: int, serialize: bool = False,
           log=None) -> dict:
    """Every rate of ``rates`` in turn; the highest achieved rate with zero loss."""
    rows = []
    for r in rates:
        rows.append(run_rate(r, seconds, domain, serialize))
        if log is not None:
            row = rows[-1]
            log(f"bench_recorder: {r:g} msg/s: published {row['published']} at "
                f"{row['publish_rate']:.0f} msg/s, missing {row['missing']}, "
                f"counters {row['recorder_counters']}")
    best = max((row["publish_rate"] for row in rows if row["zero_loss"]), default=0.0)
    return {"serialize": serialize, "seconds": seconds, "rows": rows,
            "zero_loss_max_msg_per_s": best}


def main(argv: list[str] | None = None) -> int:
    """``python -m hpa_analysis.bench_recorder``: the rate ladder, one JSON object."""
    ap = argparse.ArgumentParser(prog="python -m hpa_analysis.bench_recorder",
                                 description="End-to-end recorder throughput (see the module).")
    sub = ap.add_subparsers(dest="cmd")
    p = sub.add_parser("publish", help="(the child) publish at a rate")
    p.add_argument("--rate", type=float, required=True, help="total messages per second")
    p.add_argument("--seconds", type=float, required=True, help="how long [s]")
    p.add_argument("--serialize", action="store_true", help="publish message objects")
    ap.add_argument("--rates", default="5000,10000,15000,20000,25000,30000",
                    help="comma-separated total rates to try [msg/s]")
    ap.add_argument("--seconds", type=float, default=3.0, help="per rate [s] (default 3)")
    ap.add_argument("--domain", type=int, default=(os.getpid() % 100) + 130)
    ap.add_argument("--serialize", action="store_true",
                    help="the publisher serializes every message (rclpy) instead of sending "
                    "the CDR: then the single publisher process may be the limit")
    args = ap.parse_args(argv)
    if args.cmd == "publish":
        print(json.dumps(publish(args.rate, args.seconds, args.serialize)), flush=True)
        return 0
    try:
        rates = [float(r) for r in args.rates.split(",") if r.strip()]
    except ValueError:
        print(f"bench_recorder: --rates must be numbers, got {args.rates!r}", file=sys.stderr)
        return 2
    load0 = os.getloadavg()
    try:
        res = ladder(rates, args.seconds, args.domain, args.serialize,
                     log=lambda m: print(m, file=sys.stderr, flush=True))
    except (RuntimeError, subprocess.TimeoutExpired, json.JSONDecodeError) as exc:
        print(f"bench_recorder: {exc}", file=sys.stderr)
        return 1
    print(json.dumps({"load_before": load0, **res}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
