"""What ``hpa-record`` records: the topic selection and the per-topic counts.

Default selection: every topic under ``/hpa`` plus ``/clock`` and ``/diagnostics``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

CLOCK_TOPIC = "/clock"
DEFAULT_TOPICS = (CLOCK_TOPIC, "/diagnostics")
DEFAULT_PREFIX = "/hpa"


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


__all__ = ["CLOCK_TOPIC", "DEFAULT_PREFIX", "DEFAULT_TOPICS", "TopicCounter", "TopicSelection"]
