"""``hpa-record``: record ROS 2 topics to a rosbag2-compatible MCAP bag.

The recorder node polls the ROS graph (every ``--discovery-interval`` seconds) for topics
matching the selection, subscribes to each new one with ``raw=True`` and a QoS adapted to
what its publishers offer (as rosbag2 does), and writes the serialized messages unchanged
with log time = receive time on the node's clock (sim time under ``use_sim_time``).
SIGINT/SIGTERM finish the bag (index, summary, ``metadata.yaml``) and exit 0 after printing
a summary of received vs written messages per topic.

Default selection: every topic under ``/hpa`` plus ``/clock`` and ``/diagnostics``.

The parameters of the nodes under ``/hpa`` are fetched once per node and stored in the bag's
``custom_data["hpa.parameters"]`` (see :mod:`hpa_bag_tools.node_params`; ``--node-params``,
``--no-node-params``), so ``hpa-report`` and ``hpa-replay-check`` know the configuration of
the run. They are checkpointed into the open file (a ``rosbag2`` metadata record) and
``metadata.yaml`` as soon as they arrive, so a recorder killed with SIGKILL leaves a bag that
``hpa-recover`` repairs with its parameters.

Losses are counted where they happen: ``dropped`` (received, not written), ``lost in DDS``
(the subscriptions' message-lost events, taken in the same wait set as the messages) and
``sequence gaps`` (gaps in the publication sequence numbers of a topic with one publisher).
A write error (a full disk, a removed directory) ends the recording: the bag is closed as it
is (complete chunks on disk), one line says how to repair it, and the exit code is 1.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path
from typing import Any

from hpa_bag.writer import DEFAULT_CHUNK_SIZE, DEFAULT_FLUSH_INTERVAL, BagWriter, BagWriterError

from .cli import default_discovery_range, install_stop_handlers, one_line, split_ros_args
from .node_params import DEFAULT_NODE_PATTERN, ParameterCapture

CLOCK_TOPIC = "/clock"
DEFAULT_TOPICS = (CLOCK_TOPIC, "/diagnostics")
DEFAULT_PREFIX = "/hpa"
READY_PREFIX = "hpa-record: ready"
#: how often the recorder's own node is spun [s] (parameter answers; an idle spin costs
#: ~90 us here, too much for every wake-up of the take loop)
EXECUTOR_PERIOD = 0.005
#: how often new /hpa nodes are looked for to store their parameters [s]
PARAMETER_POLL_PERIOD = 0.1


def default_bag_name() -> str:
    """Return ``hpa_bag_YYYY_MM_DD-HH_MM_SS`` (rosbag2 style) for the current local time."""
    return datetime.now().strftime("hpa_bag_%Y_%m_%d-%H_%M_%S")


def _absolute(topic: str) -> str:
    return topic if topic.startswith("/") else "/" + topic


def _is_hidden(topic: str) -> bool:
    return any(part.startswith("_") for part in topic.split("/") if part)


@dataclass
class TopicSelection:
    """Which topics to record.

    Attributes
    ----------
    topics : tuple of str
        Explicit names.
    regex : str or None
        Pattern (``re.search``) on the topic name.
    all_topics : bool
        Every topic (hidden ones only with ``include_hidden``).
    exclude : str or None
        Pattern of topics never recorded.
    include_hidden : bool
        Allow hidden topics (a name part starting with ``_``).

    """

    topics: tuple[str, ...] = ()
    regex: str | None = None
    all_topics: bool = False
    exclude: str | None = None
    include_hidden: bool = False

    def __post_init__(self) -> None:
        self.topics = tuple(_absolute(t) for t in self.topics)
        self._regex = re.compile(self.regex) if self.regex else None
        self._exclude = re.compile(self.exclude) if self.exclude else None

    @property
    def is_default(self) -> bool:
        """True when nothing was chosen: record ``/hpa/**``, ``/clock``, ``/diagnostics``."""
        return not (self.topics or self.regex or self.all_topics)

    def matches(self, topic: str) -> bool:
        """Whether ``topic`` is to be recorded.

        Parameters
        ----------
        topic : str
            Fully qualified topic name.

        Returns
        -------
        bool
            The decision.

        """
        if self._exclude is not None and self._exclude.search(topic):
            return False
        if topic in self.topics:
            return True
        if _is_hidden(topic) and not self.include_hidden:
            return False
        if self.is_default:
            return (
                topic == DEFAULT_PREFIX
                or topic.startswith(DEFAULT_PREFIX + "/")
                or topic in DEFAULT_TOPICS
            )
        if self.all_topics:
            return True
        return bool(self._regex is not None and self._regex.search(topic))


@dataclass
class TopicCounter:
    """Per-topic counts.

    Attributes
    ----------
    type_name : str
        Recorded type.
    received : int
        Messages delivered to the subscription callback.
    written : int
        Messages written to the bag.

    """

    type_name: str
    received: int = 0
    written: int = 0
    lost_dds: int = 0
    sequence_gaps: int = 0
    last_sequence: int | None = None
    single_publisher: bool = False

    @property
    def dropped(self) -> int:
        """Received but not written."""
        return self.received - self.written


class Recorder:
    """Records selected topics of the ROS graph into a :class:`~hpa_bag.writer.BagWriter`.

    Parameters
    ----------
    node : rclpy.node.Node
        Node that owns the subscriptions (its clock stamps the messages).
    writer : BagWriter
        Open bag.
    selection : TopicSelection
        Topics to record.
    qos_depth : int
        History depth of the subscriptions.

    """

    def __init__(
        self,
        node: Any,
        writer: BagWriter,
        selection: TopicSelection,
        *,
        qos_depth: int = 1000,
        take_node: Any = None,
        sim_time: bool = False,
    ) -> None:
        self.node = node
        self.take_node = take_node if take_node is not None else node
        self.sim_time = bool(sim_time)
        self._sim_now_ns = 0  # latest /clock [ns]; 0 before the first one, as a ROS clock
        self._clock_sub: Any = None
        self.writer = writer
        self.selection = selection
        self.qos_depth = int(qos_depth)
        self.counters: dict[str, TopicCounter] = {}
        self._subscriptions: dict[str, Any] = {}
        self._wait_set: Any = None
        self._warned: set[str] = set()
        self._events: dict[str, list[Any]] = {}  # topic -> message-lost event handlers
        self.failed: BaseException | None = None  # the write error that ended the bag
        self.write_errors = 0
        self.started_monotonic = time.monotonic()

    # -- discovery ----------------------------------------------------------------------------
    def discover(self) -> list[str]:
        """Subscribe to matching topics not recorded yet.

        Returns
        -------
        list of str
            Topics newly subscribed.

        """
        new: list[str] = []
        for topic, types in self.node.get_topic_names_and_types():
            if topic in self._subscriptions:
                # sequence gaps are meaningful only with one publisher (one sequence)
                single = self.node.count_publishers(topic) == 1
                counter = self.counters[topic]
                if single != counter.single_publisher:
                    counter.single_publisher, counter.last_sequence = single, None
                continue
            if not self.selection.matches(topic):
                continue
            if not types:
                continue
            if len(types) > 1 and topic not in self._warned:
                self._warned.add(topic)
                self.node.get_logger().warning(
                    f"topic {topic} has several types {types}; recording {types[0]}"
                )
            if self._subscribe(topic, types[0]):
                new.append(topic)
        return new

    def _subscribe(self, topic: str, type_name: str) -> bool:
        from hpa_bag.schema import get_message_class
        from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

        try:
            publishers = self.node.get_publishers_info_by_topic(topic)
        except Exception:  # noqa: BLE001 - graph query failed: try next round
            return False
        if not publishers:
            return False  # only subscribers so far: wait for a publisher to adapt the QoS
        key = f"{topic}:{type_name}"
        try:
            msg_class = get_message_class(type_name)
        except (ImportError, ValueError) as exc:
            if key not in self._warned:
                self._warned.add(key)
                self.node.get_logger().error(f"cannot record {topic}: {exc}")
            return False
        profiles = [p.qos_profile for p in publishers]
        hashes = {str(p.topic_type_hash) for p in publishers}
        hashes = {h for h in hashes if h.startswith("RIHS01_") and h[7:].strip("0")}
        # the publishers' hash when they agree, else the installed type description's
        type_hash = hashes.pop() if len(hashes) == 1 else None
        try:
            self.writer.add_topic(topic, type_name, qos_profiles=profiles, type_hash=type_hash)
        except Exception as exc:  # noqa: BLE001 - e.g. no .msg definition installed
            if key not in self._warned:
                self._warned.add(key)
                self.node.get_logger().error(f"cannot record {topic}: {exc}")
            return False
        reliable = all(p.reliability == ReliabilityPolicy.RELIABLE for p in profiles)
        transient = all(p.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in profiles)
        qos = QoSProfile(
            history=HistoryPolicy.KEEP_LAST,
            depth=self.qos_depth,
            reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
            durability=(
                DurabilityPolicy.TRANSIENT_LOCAL if transient else DurabilityPolicy.VOLATILE
            ),
        )
        counter = self.counters.setdefault(topic, TopicCounter(type_name))
        # Never called: take_ready() takes the messages with their message info, and the
        # message-lost events in the same wait set.
        from rclpy.event_handler import SubscriptionEventCallbacks

        events = SubscriptionEventCallbacks(
            message_lost=lambda status, c=counter: _count_lost(c, status),
            use_default_callbacks=False)
        sub = self.take_node.create_subscription(
            msg_class, topic, _never_called, qos, raw=True, event_callbacks=events
        )
        self._subscriptions[topic] = sub
        self._events[topic] = list(sub.event_handlers)
        counter.single_publisher = len(publishers) == 1
        self._wait_set = None  # rebuilt with the new subscription
        if topic == CLOCK_TOPIC and self._clock_sub is not None:
            self.take_node.destroy_subscription(self._clock_sub)  # the recorded one serves
            self._clock_sub = None
        return True

    def _subscribe_clock(self) -> Any:
        """The /clock subscription of the sim-time base (when /clock is not recorded)."""
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from rosgraph_msgs.msg import Clock

        if CLOCK_TOPIC in self._subscriptions:
            return self._subscriptions[CLOCK_TOPIC]
        qos = QoSProfile(depth=self.qos_depth, reliability=ReliabilityPolicy.BEST_EFFORT)
        return self.take_node.create_subscription(Clock, CLOCK_TOPIC, _never_called, qos,
                                                  raw=True)

    # -- taking messages ----------------------------------------------------------------------
    def take_ready(self, timeout_s: float) -> int:
        """Wait up to ``timeout_s`` for messages, then take and write every one that is ready.

        The subscriptions live on :attr:`take_node`, which no executor spins: a wait set over
        them (as :func:`rclpy.wait_for_message.wait_for_message` does) and
        ``take_message`` give each message with its DDS message info, so the bag stores, as
        rosbag2 does, log time = receive time on :attr:`node`'s clock (sim time under
        ``use_sim_time``) and publish time = the publisher's source timestamp.

        Parameters
        ----------
        timeout_s : float
            Longest wait [s] when nothing is ready.

        Returns
        -------
        int
            Messages taken.

        """
        from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy

        if self.sim_time and self._clock_sub is None:
            self._clock_sub = self._subscribe_clock()
        if self._wait_set is None:
            subs = list(self._subscriptions.items())
            if self._clock_sub is not None and CLOCK_TOPIC not in self._subscriptions:
                subs.append((CLOCK_TOPIC, self._clock_sub))
            # /clock first: the messages of one wake-up get the newest sim time
            subs.sort(key=lambda item: item[0] != CLOCK_TOPIC)
            if not subs:
                time.sleep(timeout_s)
                return 0
            handlers = [h for t, _ in subs for h in self._events.get(t, ())]
            self._wait_set = (
                _rclpy.WaitSet(len(subs), 0, 0, 0, 0, len(handlers),
                               self.take_node.context.handle),
                subs,
                handlers,
            )
        wait_set, subs, handlers = self._wait_set
        wait_set.clear_entities()
        for _, sub in subs:
            wait_set.add_subscription(sub.handle)
        for handler in handlers:
            handler.add_to_wait_set(wait_set)
        wait_set.wait(int(timeout_s * 1e9))
        ready = set(wait_set.get_ready_entities("subscription"))
        for handler in handlers:  # message-lost events: the callback counts them
            if handler.is_ready(wait_set):
                data = handler.take_data()
                if data is not None:
                    handler.callback(data)
        taken = 0
        clock = self.node.get_clock()
        for topic, sub in subs:
            if sub.handle.pointer not in ready:
                continue
            counter = self.counters.get(topic)
            while True:
                with sub.handle:
                    got = sub.handle.take_message(sub.msg_type, sub.raw)
                if got is None:
                    break
                data, info = got
                if topic == CLOCK_TOPIC and self.sim_time:
                    self._sim_now_ns = _clock_ns(data)
                if counter is None:
                    continue  # /clock taken for the time base only
                taken += 1
                counter.received += 1
                seq = info.get("publication_sequence_number")
                if seq is not None and counter.single_publisher:
                    if counter.last_sequence is not None and seq > counter.last_sequence + 1:
                        counter.sequence_gaps += seq - counter.last_sequence - 1
                    counter.last_sequence = seq
                stamp = self._sim_now_ns if self.sim_time else clock.now().nanoseconds
                sent = int(info.get("source_timestamp") or 0) or stamp
                try:
                    self.writer.write(topic, data, stamp, sent)
                except (BagWriterError, OSError, ValueError) as exc:
                    self.write_errors += 1
                    if self.writer.failed is not None:
                        self.failed = self.writer.failed
                        return taken  # the bag is dead: the main loop ends the recording
                    if self.write_errors <= 5:
                        self.node.get_logger().error(f"write failed on {topic}: {exc}")
                    continue
                counter.written += 1
        return taken

    @property
    def subscribed_topics(self) -> dict[str, str]:
        """Recorded topic to type."""
        return {t: c.type_name for t, c in self.counters.items()}

    # -- results ---------------------------------------------------------------------------------
    def summary(self) -> dict[str, Any]:
        """Return the per-topic and total counts.

        Returns
        -------
        dict
            ``{"bag", "files", "topics": {name: {type, received, written, dropped}},
            "received", "written", "dropped", "write_errors", "wall_duration_s"}``.

        """
        topics = {
            name: {
                "type": c.type_name,
                "received": c.received,
                "written": c.written,
                "dropped": c.dropped,
                "lost_dds": c.lost_dds,
                "sequence_gaps": c.sequence_gaps,
            }
            for name, c in sorted(self.counters.items())
        }
        return {
            "bag": str(self.writer.path),
            "files": self.writer.relative_file_paths,
            "topics": topics,
            "received": sum(c.received for c in self.counters.values()),
            "written": sum(c.written for c in self.counters.values()),
            "dropped": sum(c.dropped for c in self.counters.values()),
            "lost_dds": sum(c.lost_dds for c in self.counters.values()),
            "sequence_gaps": sum(c.sequence_gaps for c in self.counters.values()),
            "write_errors": self.write_errors,
            "failed": None if self.failed is None else str(self.failed),
            "wall_duration_s": round(time.monotonic() - self.started_monotonic, 3),
        }

    def close(self) -> dict[str, Any]:
        """Destroy the subscriptions, finish the bag, and return :meth:`summary`."""
        self._wait_set = None
        if self._clock_sub is not None and CLOCK_TOPIC not in self._subscriptions:
            self.take_node.destroy_subscription(self._clock_sub)
        self._clock_sub = None
        for sub in self._subscriptions.values():
            try:
                self.take_node.destroy_subscription(sub)
            except Exception:  # noqa: BLE001,S110 - shutting down anyway
                pass
        self._subscriptions.clear()
        self._events.clear()
        if self.failed is not None:
            self.writer.abandon()
        else:
            try:
                self.writer.close()
            except (BagWriterError, OSError) as exc:
                self.failed = exc
                self.writer.abandon()
        return self.summary()


def format_summary(summary: dict[str, Any]) -> str:
    """Render a recorder summary as text lines.

    Parameters
    ----------
    summary : dict
        Output of :meth:`Recorder.summary`.

    Returns
    -------
    str
        Human-readable table.

    """
    lines = [
        f"hpa-record: stopped; bag {summary['bag']} ({len(summary['files'])} file(s))",
    ]
    for name, t in summary["topics"].items():
        lines.append(
            f"  {name} [{t['type']}]: received {t['received']}, written {t['written']}, "
            f"dropped {t['dropped']}, lost in DDS {t.get('lost_dds', 0)}, sequence gaps "
            f"{t.get('sequence_gaps', 0)}"
        )
    lines.append(
        f"hpa-record: total received {summary['received']}, written {summary['written']}, "
        f"dropped {summary['dropped']}, lost in DDS {summary.get('lost_dds', 0)}, sequence "
        f"gaps {summary.get('sequence_gaps', 0)}"
    )
    return "\n".join(lines)


def _clock_ns(data: bytes) -> int:
    """The time of a serialized ``rosgraph_msgs/msg/Clock`` [ns]."""
    from rclpy.serialization import deserialize_message
    from rosgraph_msgs.msg import Clock

    c = deserialize_message(data, Clock).clock
    return c.sec * 1_000_000_000 + c.nanosec


def _count_lost(counter: TopicCounter, status: Any) -> None:
    """Message-lost event of a subscription: add the newly lost messages to its counter."""
    counter.lost_dds += int(getattr(status, "total_count_change", 0) or 0)


def _never_called(_msg: bytes) -> None:  # pragma: no cover - no executor spins take_node
    raise AssertionError("recorder subscriptions are taken by Recorder.take_ready")


def nothing_recorded_warning(recorder: Recorder, now: float) -> str:
    """The line printed while a recorder has written no message yet.

    Parameters
    ----------
    recorder : Recorder
        The running recorder.
    now : float
        ``time.monotonic()`` [s].

    Returns
    -------
    str
        One line naming the DDS domain and discovery range, the usual cause of an empty bag.

    """
    import os

    waited = now - recorder.started_monotonic
    domain = os.environ.get("ROS_DOMAIN_ID", "0 (unset)")
    scope = os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE", "SUBNET (unset)")
    topics = len(recorder.subscribed_topics)
    what = "no matching topic" if topics == 0 else f"{topics} topic(s) but no message"
    return (
        f"hpa-record: WARNING: {what} after {waited:.0f} s on ROS_DOMAIN_ID={domain}, "
        f"ROS_AUTOMATIC_DISCOVERY_RANGE={scope}; the publishers must use the same domain "
        "(scripts/run_suite.sh prints its ROS_DOMAIN_ID; set it with --domain N)"
    )


def build_parser() -> argparse.ArgumentParser:
    """Return the ``hpa-record`` argument parser."""
    p = argparse.ArgumentParser(
        prog="hpa-record",
        description="Record ROS 2 topics to a rosbag2-compatible MCAP bag directory. "
        "Default: every topic under /hpa plus /clock and /diagnostics.",
    )
    p.add_argument("--topics", nargs="+", default=[], metavar="TOPIC", help="topics to record")
    p.add_argument("--regex", "-e", help="record topics matching this regular expression")
    p.add_argument("--exclude", "-x", help="never record topics matching this expression")
    p.add_argument("--all", "-a", action="store_true", help="record every topic")
    p.add_argument("--include-hidden-topics", action="store_true", help="also record hidden topics")
    p.add_argument("-o", "--output", help="bag directory (default hpa_bag_<date-time>)")
    p.add_argument("--overwrite", action="store_true", help="replace an existing bag directory")
    p.add_argument(
        "--max-bag-size", type=int, default=0, metavar="BYTES", help="split files at this size"
    )
    p.add_argument(
        "--max-bag-duration",
        type=float,
        default=0.0,
        metavar="SECONDS",
        help="split files after this much log time",
    )
    p.add_argument("--chunk-size", type=int, default=DEFAULT_CHUNK_SIZE, metavar="BYTES")
    p.add_argument(
        "--flush-interval",
        type=float,
        default=DEFAULT_FLUSH_INTERVAL,
        metavar="SECONDS",
        help="max age of unwritten data (bounds the loss on a crash)",
    )
    p.add_argument("--compression", choices=("zstd", "lz4", "none"), default="zstd")
    p.add_argument("--qos-depth", type=int, default=1000, help="subscription history depth")
    p.add_argument(
        "--discovery-interval",
        type=float,
        default=0.5,
        metavar="SECONDS",
        help="how often to look for new topics",
    )
    p.add_argument(
        "--warn-after",
        type=float,
        default=10.0,
        metavar="SECONDS",
        help="warn (and again every SECONDS) while nothing has been recorded (0: never)",
    )
    p.add_argument("--executor", choices=("events", "single"), default="events")
    p.add_argument("--node-name", default="hpa_recorder")
    p.add_argument(
        "--node-params",
        default=DEFAULT_NODE_PATTERN,
        metavar="REGEX",
        help="store the parameters of the nodes whose full name matches (default ^/hpa/)",
    )
    p.add_argument(
        "--no-node-params", action="store_true", help="do not store node parameters in the bag"
    )
    p.add_argument(
        "--json", action="store_true", help="print the final summary as one JSON line on stdout"
    )
    return p


def progress_bar(enabled: bool | None = None, stream: Any = None) -> Any:
    """The counter of messages written so far: a tqdm bar on stderr.

    The rule of every hpa tool (``hpa_core.progress``; the bag tools do not depend on the
    core): drawn on ``stream`` (stderr), only when it is a terminal, never with ``--json``.

    Parameters
    ----------
    enabled : bool or None
        True: always; False: never (``--json``); None: when ``stream`` is a terminal.
    stream : file, optional
        Where to draw (default ``sys.stderr``).

    Returns
    -------
    tqdm.tqdm
        A disabled bar accepts ``update``/``close`` and prints nothing.

    """
    from tqdm import tqdm

    stream = sys.stderr if stream is None else stream
    if enabled is None:
        enabled = bool(getattr(stream, "isatty", lambda: False)())
    return tqdm(total=None, desc="hpa-record", unit="msg", file=stream, disable=not enabled,
                dynamic_ncols=True, leave=True, mininterval=0.5)


def make_executor(kind: str) -> Any:
    """Return an rclpy executor: ``events`` (EventsExecutor) or ``single``."""
    if kind == "events":
        from rclpy.experimental import EventsExecutor

        return EventsExecutor()
    from rclpy.executors import SingleThreadedExecutor

    return SingleThreadedExecutor()


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``hpa-record``.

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
    flag = install_stop_handlers()
    try:
        selection = TopicSelection(
            topics=tuple(args.topics),
            regex=args.regex,
            all_topics=args.all,
            exclude=args.exclude,
            include_hidden=args.include_hidden_topics,
        )
        re.compile(args.node_params)
    except re.error as exc:
        print(f"hpa-record: invalid regular expression: {exc}", file=sys.stderr)
        return 2
    output = Path(args.output or default_bag_name())
    try:
        writer = BagWriter(
            output,
            max_bag_size=args.max_bag_size,
            max_bag_duration=args.max_bag_duration,
            chunk_size=args.chunk_size,
            flush_interval=args.flush_interval,
            compression=args.compression,
            overwrite=args.overwrite,
        )
    except (BagWriterError, OSError) as exc:
        print(f"hpa-record: cannot write {output}: {one_line(exc)}", file=sys.stderr)
        return 2

    default_discovery_range()  # localhost only unless the user chose (docs/security.md)
    rclpy.init(args=["hpa-record", *ros_args], signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node(args.node_name)
    # The subscriptions' node is in no executor: Recorder.take_ready takes its messages.
    take_node = rclpy.create_node(args.node_name + "_subscriptions")
    executor = make_executor(args.executor)
    executor.add_node(node)
    sim_time = bool(node.get_parameter("use_sim_time").value)
    recorder = Recorder(node, writer, selection, qos_depth=args.qos_depth, take_node=take_node,
                        sim_time=sim_time)
    human_out = sys.stderr if args.json else sys.stdout
    capture = None if args.no_node_params else ParameterCapture(node, args.node_params)
    bar = progress_bar(enabled=False if args.json else None)
    try:
        recorder.discover()
        if capture is not None and capture.poll():
            writer.custom_data.update(capture.custom_data())
            writer.checkpoint()
        print(
            f"{READY_PREFIX}, recording to {output} "
            f"({len(recorder.subscribed_topics)} topic(s) so far)",
            flush=True,
        )
        for topic, type_name in recorder.subscribed_topics.items():
            print(f"hpa-record: subscribed {topic} [{type_name}]", file=human_out, flush=True)
        next_discovery = time.monotonic() + args.discovery_interval
        next_warning = time.monotonic() + args.warn_after if args.warn_after > 0 else None
        next_spin = next_capture = time.monotonic()
        # Wake often enough to honour the flush interval when messages stop arriving.
        spin_timeout = min(0.05, max(args.flush_interval / 4, 0.005))
        while not flag.stop and recorder.failed is None:
            recorder.take_ready(spin_timeout)
            if recorder.failed is not None:
                break
            now = time.monotonic()
            if now >= next_spin:  # the node's own events (parameter answers) at their rate
                executor.spin_once(timeout_sec=0.0)
                next_spin = now + EXECUTOR_PERIOD
            try:
                writer.flush_if_due(now)
            except OSError as exc:
                recorder.failed = exc
                break
            if now >= next_discovery:
                for topic in recorder.discover():
                    print(
                        f"hpa-record: subscribed {topic} [{recorder.counters[topic].type_name}]",
                        file=human_out,
                        flush=True,
                    )
                next_discovery = now + args.discovery_interval
            if capture is not None and now >= next_capture:
                # often: a short lock-step run's plant is gone within a second
                next_capture = now + PARAMETER_POLL_PERIOD
                new_params = capture.poll()
                for name in new_params:
                    print(
                        f"hpa-record: parameters of {name} ({len(capture.parameters[name])})",
                        file=human_out,
                        flush=True,
                    )
                if new_params:  # into the open file and metadata.yaml now (crash safety)
                    writer.custom_data.update(capture.custom_data())
                    writer.checkpoint()
            if not bar.disable and now - bar.last_print_t >= 0.5:
                bar.update(sum(c.written for c in recorder.counters.values()) - bar.n)
            if next_warning is not None and now >= next_warning:
                next_warning = now + args.warn_after
                if recorder.summary()["written"] == 0:
                    print(nothing_recorded_warning(recorder, now), file=sys.stderr, flush=True)
    except KeyboardInterrupt:
        pass
    finally:
        bar.close()
        if capture is not None:
            capture.poll()
            writer.custom_data.update(capture.custom_data())
            capture.close()
        summary = recorder.close()
        try:
            executor.shutdown(timeout_sec=1.0)
        except Exception:  # noqa: BLE001,S110 - best effort at exit
            pass
        try:
            take_node.destroy_node()
            node.destroy_node()
        finally:
            if rclpy.ok():
                rclpy.shutdown()
    print(format_summary(summary), file=human_out, flush=True)
    if args.json:
        print(json.dumps(summary), flush=True)
    if recorder.failed is not None:
        print(f"hpa-record: writing {output} failed: {one_line(recorder.failed)}; recording "
              f"stopped, the bag is left as written: repair it with: hpa-recover {output}",
              file=sys.stderr, flush=True)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
