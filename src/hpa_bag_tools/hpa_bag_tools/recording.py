"""The recorder: subscribes to the selected topics and writes what it takes into a bag.

:class:`Recorder` polls the ROS graph (:meth:`Recorder.discover`) for topics matching the
selection, subscribes to each new one with ``raw=True`` and a QoS adapted to what its
publishers offer (as rosbag2 does), and writes the serialized messages unchanged with log
time = receive time on the node's clock (sim time under ``use_sim_time``).

Losses are counted where they happen: ``dropped`` (received, not written), ``lost in DDS``
(the subscriptions' message-lost events, taken in the same wait set as the messages) and
``sequence gaps`` (gaps in the publication sequence numbers of a topic with one publisher).
The command line (``hpa-record``) is :mod:`hpa_bag_tools.recorder`.
"""

from __future__ import annotations

import time
from typing import Any

from hpa_bag.writer import BagVanishedError, BagWriter, BagWriterError

from .topics import CLOCK_TOPIC, TopicCounter, TopicSelection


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

        ``written`` counts what is on disk: messages written to files that were deleted
        under the recorder (a vanished bag folder, :meth:`BagWriter.check_on_disk`) are
        ``lost`` instead; ``received = written + dropped + lost``.

        Returns
        -------
        dict
            ``{"bag", "files", "topics": {name: {type, received, written, dropped, lost,
            lost_dds, sequence_gaps}}, "received", "written", "dropped", "lost", "lost_dds",
            "sequence_gaps", "write_errors", "failed", "wall_duration_s"}``.

        """
        gone = self.writer.lost_counts()
        topics = {
            name: {
                "type": c.type_name,
                "received": c.received,
                "written": c.written - gone.get(name, 0),
                "dropped": c.dropped,
                "lost": gone.get(name, 0),
                "lost_dds": c.lost_dds,
                "sequence_gaps": c.sequence_gaps,
            }
            for name, c in sorted(self.counters.items())
        }
        return {
            "bag": str(self.writer.path),
            "files": self.writer.relative_file_paths,
            "topics": topics,
            "received": sum(t["received"] for t in topics.values()),
            "written": sum(t["written"] for t in topics.values()),
            "dropped": sum(t["dropped"] for t in topics.values()),
            "lost": sum(t["lost"] for t in topics.values()),
            "lost_dds": sum(t["lost_dds"] for t in topics.values()),
            "sequence_gaps": sum(t["sequence_gaps"] for t in topics.values()),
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
        if self.failed is None:
            try:  # a bag folder deleted since the last check: say so, never "written"
                self.writer.check_on_disk()
            except BagVanishedError as exc:
                self.failed = exc
        if self.failed is not None:
            self.writer.abandon()
        else:
            try:
                self.writer.close()
            except (BagWriterError, OSError) as exc:
                self.failed = exc
                self.writer.abandon()
        return self.summary()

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


__all__ = ["Recorder"]
