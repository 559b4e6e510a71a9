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
from datetime import datetime
from pathlib import Path
from typing import Any

from hpa_bag.writer import (
    DEFAULT_CHUNK_SIZE,
    DEFAULT_FLUSH_INTERVAL,
    BagVanishedError,
    BagWriter,
    BagWriterError,
)

from .cli import (
    bad_numbers,
    default_discovery_range,
    install_stop_handlers,
    one_line,
    split_ros_args,
)
from .node_params import DEFAULT_NODE_PATTERN, ParameterCapture
from .recording import Recorder
from .topics import CLOCK_TOPIC, DEFAULT_PREFIX, DEFAULT_TOPICS, TopicCounter, TopicSelection

READY_PREFIX = "hpa-record: ready"
#: how often the recorder's own node is spun [s] (parameter answers; an idle spin costs
#: ~90 us here, too much for every wake-up of the take loop)
EXECUTOR_PERIOD = 0.005
#: how often new /hpa nodes are looked for to store their parameters [s]
PARAMETER_POLL_PERIOD = 0.1
#: how often the bag's files are checked to be still on disk [s] (a vanished folder is
#: reported within this period plus one loop)
DISK_CHECK_PERIOD = 0.25


def default_bag_name() -> str:
    """Return ``hpa_bag_YYYY_MM_DD-HH_MM_SS`` (rosbag2 style) for the current local time."""
    return datetime.now().strftime("hpa_bag_%Y_%m_%d-%H_%M_%S")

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
        f"dropped {summary['dropped']}, "
        + (f"lost with the bag folder {summary['lost']}, " if summary.get("lost") else "")
        + f"lost in DDS {summary.get('lost_dds', 0)}, sequence "
        f"gaps {summary.get('sequence_gaps', 0)}"
    )
    return "\n".join(lines)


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


def vanished_line(exc: BaseException) -> str:
    """The one line of a bag folder deleted or replaced under the recorder."""
    return f"hpa-record: {one_line(exc)}; recording stopped, nothing of it is left to repair"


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

    The rule of every hpa tool (``hpa_tools.progress``; the bag tools do not depend on the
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
    bad = bad_numbers(args, [
        ("--max-bag-size", "max_bag_size", 0, False), ("--max-bag-duration", "max_bag_duration", 0, False),
        ("--chunk-size", "chunk_size", 1, False), ("--flush-interval", "flush_interval", 0, False),
        ("--qos-depth", "qos_depth", 1, False), ("--discovery-interval", "discovery_interval", 0, True),
        ("--warn-after", "warn_after", 0, False)])
    if bad:
        print(f"hpa-record: {bad}", file=sys.stderr)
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
    said_vanished = False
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
        spin_timeout = min(0.05, max(args.flush_interval / 4, 0.005))
        next_disk_check = time.monotonic() + DISK_CHECK_PERIOD
        while not flag.stop and recorder.failed is None:
            # Wake when the open chunk is due, so no received message waits longer than the
            # flush interval to reach the OS, also when messages stop arriving.
            due = writer.flush_due_in()
            recorder.take_ready(spin_timeout if due is None else min(spin_timeout,
                                                                     max(due, 0.0005)))
            if recorder.failed is not None:
                break
            now = time.monotonic()
            if now >= next_disk_check:  # a bag folder deleted or replaced under us
                next_disk_check = now + DISK_CHECK_PERIOD
                try:
                    writer.check_on_disk()
                except BagVanishedError as exc:
                    recorder.failed = exc
                    print(vanished_line(exc), file=sys.stderr, flush=True)  # at once
                    said_vanished = True
                    break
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
    if isinstance(recorder.failed, BagVanishedError):
        if not said_vanished:
            print(vanished_line(recorder.failed), file=sys.stderr, flush=True)
        return 1
    if recorder.failed is not None:
        print(f"hpa-record: writing {output} failed: {one_line(recorder.failed)}; recording "
              f"stopped, the bag is left as written: repair it with: hpa-recover {output}",
              file=sys.stderr, flush=True)
        return 1
    return 0


__all__ = [
    "CLOCK_TOPIC",
    "DEFAULT_PREFIX",
    "DEFAULT_TOPICS",
    "READY_PREFIX",
    "Recorder",
    "TopicCounter",
    "TopicSelection",
    "build_parser",
    "format_summary",
    "main",
    "progress_bar",
]


if __name__ == "__main__":
    sys.exit(main())
