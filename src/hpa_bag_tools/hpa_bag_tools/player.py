"""``hpa-play``: replay a bag with its original timing.

Messages are published as the recorded CDR bytes (no deserialization) by publishers of the
recorded types, with the recorded QoS (reliability/durability, as rosbag2 adapts them),
at wall times following their log times scaled by ``--rate``. ``--clock HZ`` also publishes
``/clock`` (``rosgraph_msgs/msg/Clock``) with the current bag time, so nodes running with
``use_sim_time`` follow the bag.

Prints ``hpa-play: ready ...`` when publishers are up (after ``--wait-for-subscribers`` /
``--delay``), then ``hpa-play: done ...`` at the end, and exits 0; with ``--loop`` it
repeats until SIGINT/SIGTERM.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from hpa_bag.errors import BagError
from hpa_bag.qos import qos_profile_for_replay
from hpa_bag.reader import BagReader, IncompleteBagError
from hpa_bag.schema import get_message_class

from .cli import (
    bad_numbers,
    default_discovery_range,
    install_stop_handlers,
    one_line,
    split_ros_args,
)

READY_PREFIX = "hpa-play: ready"
DONE_PREFIX = "hpa-play: done"


def parse_remaps(remaps: Sequence[str]) -> dict[str, str]:
    """Parse ``from:=to`` topic remappings.

    Parameters
    ----------
    remaps : sequence of str
        Rules; names are made absolute.

    Returns
    -------
    dict
        Old name to new name.

    Raises
    ------
    ValueError
        For a rule without ``:=``.

    """
    out: dict[str, str] = {}
    for rule in remaps:
        old, sep, new = rule.partition(":=")
        if not sep or not old or not new:
            raise ValueError(f"invalid remap {rule!r}, expected from:=to")
        old = old if old.startswith("/") else "/" + old
        new = new if new.startswith("/") else "/" + new
        out[old] = new
    return out


class Player:
    """Publishes the messages of a bag with their recorded timing.

    Parameters
    ----------
    node : rclpy.node.Node
        Node that owns the publishers.
    bag : BagReader
        Bag to play.
    rate : float
        Playback speed factor (2 plays twice as fast).
    topics : sequence of str, optional
        Recorded topic names to play (all if empty).
    remap : dict, optional
        Recorded name to published name.
    start_offset : float
        Seconds of bag time to skip from the start.
    clock_hz : float
        Publish ``/clock`` at this rate (0: not at all).
    qos_depth : int
        Minimum history depth of the publishers.

    """

    def __init__(
        self,
        node: Any,
        bag: BagReader,
        *,
        rate: float = 1.0,
        topics: Sequence[str] | None = None,
        remap: dict[str, str] | None = None,
        start_offset: float = 0.0,
        clock_hz: float = 0.0,
        qos_depth: int = 100,
    ) -> None:
        if rate <= 0:
            raise ValueError("rate must be > 0")
        self.node = node
        self.bag = bag
        self.rate = float(rate)
        self.remap = dict(remap or {})
        self.clock_hz = float(clock_hz)
        wanted = {t if t.startswith("/") else "/" + t for t in (topics or [])}
        infos = bag.topics
        self.topics = [t for t in infos if not wanted or t in wanted]
        if self.clock_hz > 0 and "/clock" in self.topics and self.remap.get("/clock", "/clock") == "/clock":
            # One time source only: the generated /clock replaces the recorded one.
            self.topics.remove("/clock")
        missing = sorted(wanted - set(infos))
        if missing:
            node.get_logger().warning(f"topics not in the bag: {missing}")
        self.bag_start_ns = bag.start_time_ns
        self.bag_end_ns = bag.end_time_ns
        self.play_start_ns = self.bag_start_ns + int(float(start_offset) * 1e9)
        self.publishers: dict[str, Any] = {}
        for topic in self.topics:
            info = infos[topic]
            qos = qos_profile_for_replay(info.offered_qos_profiles or [], depth=qos_depth)
            self.publishers[topic] = node.create_publisher(
                get_message_class(info.type_name), self.remap.get(topic, topic), qos
            )
        self.clock_pub = None
        if self.clock_hz > 0:
            from rclpy.qos import QoSProfile, ReliabilityPolicy
            from rosgraph_msgs.msg import Clock

            self._clock_cls = Clock
            self.clock_pub = node.create_publisher(
                Clock, "/clock", QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
            )
        self.published = 0
        self.published_per_topic: dict[str, int] = dict.fromkeys(self.topics, 0)
        self.clock_published = 0
        self.loops = 0

    # -- helpers --------------------------------------------------------------------------------
    def publish_clock(self, bag_time_ns: int) -> None:
        """Publish ``/clock`` with a bag time (clamped into the bag's time range)."""
        if self.clock_pub is None:
            return
        t = min(max(int(bag_time_ns), self.bag_start_ns), max(self.bag_end_ns, self.bag_start_ns))
        msg = self._clock_cls()
        msg.clock.sec, msg.clock.nanosec = divmod(t, 1_000_000_000)
        self.clock_pub.publish(msg)
        self.clock_published += 1

    def subscriber_counts(self) -> dict[str, int]:
        """Return the matched subscriptions per played (output) topic."""
        return {
            self.remap.get(t, t): pub.get_subscription_count() for t, pub in self.publishers.items()
        }

    def wait_for_subscribers(self, count: int, timeout: float, stop: Any) -> bool:
        """Wait until every played topic has ``count`` subscribers (publishing ``/clock``).

        Parameters
        ----------
        count : int
            Required subscriptions per topic.
        timeout : float
            Give up after this many seconds.
        stop : object
            Flag with a ``stop`` attribute.

        Returns
        -------
        bool
            Whether the condition was met.

        """
        deadline = time.monotonic() + timeout
        while not stop.stop:
            if all(n >= count for n in self.subscriber_counts().values()):
                return True
            if time.monotonic() >= deadline:
                return False
            self.idle(0.05, stop)
        return False

    def idle(self, seconds: float, stop: Any, clock_ns: int | None = None) -> None:
        """Sleep, publishing ``/clock`` meanwhile.

        Parameters
        ----------
        seconds : float
            How long.
        stop : object
            Flag with a ``stop`` attribute.
        clock_ns : int, optional
            Bag time to publish (default: the playback start time).

        """
        end = time.monotonic() + seconds
        period = 1.0 / self.clock_hz if self.clock_hz > 0 else seconds
        stamp = self.play_start_ns if clock_ns is None else clock_ns
        while not stop.stop:
            self.publish_clock(stamp)
            left = end - time.monotonic()
            if left <= 0:
                return
            time.sleep(min(left, period, 0.05))

    def drain(self, timeout: float, stop: Any) -> bool:
        """Wait until every reliable reader acknowledged everything published (``/clock`` on).

        A reliable writer repairs a lost datagram only while it exists, after the reader's
        negative acknowledgement: a player that exits right after its last message (it
        waited a fixed 0.2 s before) may leave the last samples of a fast replay missing for
        good. Best-effort publishers count as acknowledged at once.

        Parameters
        ----------
        timeout : float
            Give up after this many seconds.
        stop : object
            Flag with a ``stop`` attribute.

        Returns
        -------
        bool
            Whether every publisher's readers acknowledged all its messages.

        """
        from rclpy.duration import Duration

        deadline = time.monotonic() + timeout
        waiting = list(self.publishers.values())
        while waiting and not stop.stop:
            waiting = [p for p in waiting
                       if not p.wait_for_all_acked(Duration(nanoseconds=20_000_000))]
            self.publish_clock(self.bag_end_ns)
            if waiting and time.monotonic() >= deadline:
                return False
        return not waiting

    # -- playback -------------------------------------------------------------------------------
    def play_once(self, stop: Any) -> int:
        """Play the bag once.

        Parameters
        ----------
        stop : object
            Flag with a ``stop`` attribute; checked between messages and while waiting.

        Returns
        -------
        int
            Messages published.

        """
        count = 0
        clock_period = 1.0 / self.clock_hz if self.clock_hz > 0 else None
        wall0 = time.monotonic()
        next_clock = wall0
        scale = 1.0 / (1e9 * self.rate)

        def bag_now(now: float) -> int:
            return self.play_start_ns + int((now - wall0) * self.rate * 1e9)

        for raw in self.bag.read_raw(self.topics, start_ns=self.play_start_ns):
            target = wall0 + (raw.log_time_ns - self.play_start_ns) * scale
            while True:
                if stop.stop:
                    return count
                now = time.monotonic()
                if clock_period is not None and now >= next_clock:
                    self.publish_clock(bag_now(now))
                    next_clock += clock_period
                    if next_clock < now:  # fell behind: do not burst
                        next_clock = now + clock_period
                if now >= target:
                    break
                wake = target if clock_period is None else min(target, next_clock)
                time.sleep(min(max(wake - now, 0.0), 0.05))
            self.publishers[raw.topic].publish(raw.data)
            count += 1
            self.published += 1
            self.published_per_topic[raw.topic] += 1
        if clock_period is not None and not stop.stop:
            self.publish_clock(self.bag_end_ns)
        self.loops += 1
        return count


def build_parser() -> argparse.ArgumentParser:
    """Return the ``hpa-play`` argument parser."""
    p = argparse.ArgumentParser(
        prog="hpa-play", description="Replay a rosbag2 MCAP bag with its original timing."
    )
    p.add_argument("bag", help="bag directory or .mcap file")
    p.add_argument("--rate", "-r", type=float, default=1.0, help="speed factor (default 1)")
    p.add_argument("--loop", "-l", action="store_true", help="repeat until SIGINT/SIGTERM")
    p.add_argument(
        "--start-offset", type=float, default=0.0, metavar="SECONDS", help="skip bag time"
    )
    p.add_argument("--topics", nargs="+", default=[], metavar="TOPIC", help="play only these")
    p.add_argument(
        "--remap",
        "-m",
        action="append",
        default=[],
        metavar="FROM:=TO",
        help="publish topic FROM as TO (repeatable)",
    )
    p.add_argument(
        "--clock", type=float, default=0.0, metavar="HZ", help="publish /clock at this rate"
    )
    p.add_argument(
        "--wait-for-subscribers",
        type=int,
        default=0,
        metavar="N",
        help="wait until every played topic has N subscribers",
    )
    p.add_argument(
        "--wait-timeout", type=float, default=10.0, metavar="SECONDS", help="max wait (10)"
    )
    p.add_argument(
        "--delay",
        type=float,
        default=0.5,
        metavar="SECONDS",
        help="settle time before the first message (0.5)",
    )
    p.add_argument("--qos-depth", type=int, default=100, help="publisher history depth (100)")
    p.add_argument(
        "--ack-timeout",
        type=float,
        default=10.0,
        metavar="SECONDS",
        help="at the end, wait at most this long for reliable subscribers to acknowledge (10)",
    )
    p.add_argument("--node-name", default="hpa_player")
    p.add_argument("--json", action="store_true", help="print the final counts as one JSON line")
    return p


def nothing_to_play(bag: BagReader, topics: Sequence[str]) -> str:
    """Why a bag (with a ``--topics`` filter) gives nothing to publish: one line.

    Parameters
    ----------
    bag : BagReader
        The bag.
    topics : sequence of str
        The ``--topics`` filter (empty: all).

    Returns
    -------
    str
        The reason, naming what the bag holds.

    """
    if bag.message_count == 0:
        return (f"{bag.path} holds no messages ({len(bag.topics)} topic(s)): nothing was "
                "recorded; was the recorder on the publishers' ROS_DOMAIN_ID?")
    held = ", ".join(sorted(bag.topics))
    return f"none of the topics {' '.join(topics)} is in {bag.path} (it holds {held})"


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``hpa-play``.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments (default ``sys.argv[1:]``); anything after ``--ros-args`` goes to rclpy.

    Returns
    -------
    int
        Exit status.

    """
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    own, ros_args = split_ros_args(list(sys.argv[1:] if argv is None else argv))
    args = build_parser().parse_args(own)
    stop = install_stop_handlers()
    try:
        remap = parse_remaps(args.remap)
        bag = BagReader(Path(args.bag))
        _ = bag.topics
    except (ValueError, OSError, BagError, IncompleteBagError) as exc:
        print(f"hpa-play: {one_line(exc)}", file=sys.stderr)
        return 2
    bad = bad_numbers(args, [("--rate", "rate", 0, True), ("--start-offset", "start_offset", 0, False),
                             ("--delay", "delay", 0, False), ("--wait-timeout", "wait_timeout", 0, False),
                             ("--clock", "clock", 0, False), ("--qos-depth", "qos_depth", 1, False),
                             ("--ack-timeout", "ack_timeout", 0, False),
                             ("--wait-for-subscribers", "wait_for_subscribers", 0, False)])
    if bad:
        print(f"hpa-play: {bad}", file=sys.stderr)
        return 2

    default_discovery_range()  # localhost only unless the user chose (docs/security.md)
    rclpy.init(args=["hpa-play", *ros_args], signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node(args.node_name)
    player = None
    try:
        player = Player(
            node,
            bag,
            rate=args.rate,
            topics=args.topics,
            remap=remap,
            start_offset=args.start_offset,
            clock_hz=args.clock,
            qos_depth=args.qos_depth,
        )
        if args.wait_for_subscribers > 0:
            ok = player.wait_for_subscribers(args.wait_for_subscribers, args.wait_timeout, stop)
            if not ok and not stop.stop:
                print(
                    f"hpa-play: warning: subscribers after {args.wait_timeout}s: "
                    f"{player.subscriber_counts()}",
                    file=sys.stderr,
                    flush=True,
                )
        if not player.topics or bag.message_count == 0:
            print(f"hpa-play: {nothing_to_play(bag, args.topics)}", file=sys.stderr)
            return 2
        player.idle(max(args.delay, 0.0), stop)
        names = [remap.get(t, t) for t in player.topics]
        print(
            f"{READY_PREFIX}, playing {len(names)} topic(s) from {args.bag} at rate "
            f"{args.rate:g}: {' '.join(names)}",
            flush=True,
        )
        while not stop.stop:
            player.play_once(stop)
            if not args.loop:
                break
        # Let reliable transport deliver (and repair) everything before the publishers go away.
        if not stop.stop and not player.drain(args.ack_timeout, stop) and not stop.stop:
            print(f"hpa-play: warning: not every reliable subscriber acknowledged all "
                  f"messages within --ack-timeout {args.ack_timeout:g} s", file=sys.stderr,
                  flush=True)
    except (ImportError, ValueError, OSError, BagError) as exc:
        print(f"hpa-play: {one_line(exc)}", file=sys.stderr)
        return 2
    except Exception as exc:  # noqa: BLE001 - one line, never a traceback
        print(f"hpa-play: unexpected error: {type(exc).__name__}: {one_line(exc)}",
              file=sys.stderr)
        return 2
    finally:
        node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    print(
        f"{DONE_PREFIX}, published {player.published} messages in {player.loops} pass(es)"
        + (" (interrupted)" if stop.stop else ""),
        flush=True,
    )
    if args.json:
        print(
            json.dumps(
                {
                    "published": player.published,
                    "per_topic": player.published_per_topic,
                    "loops": player.loops,
                    "clock_published": player.clock_published,
                    "interrupted": bool(stop.stop),
                }
            ),
            flush=True,
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
