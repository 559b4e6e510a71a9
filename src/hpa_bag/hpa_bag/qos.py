"""QoS profiles in the rosbag2 (metadata version 9, Jazzy) YAML form, and YAML output.

rosbag2 stores the QoS profiles offered by the recorded publishers both in the MCAP
channel metadata (key ``offered_qos_profiles``, a YAML string) and in ``metadata.yaml``
(a YAML sequence). Version 9 spells the policies as the rmw strings (``keep_last``,
``reliable``, ``volatile``, ``automatic``, ...) and durations as ``{sec, nsec}``, with
"infinite" as ``sec: 9223372036, nsec: 854775807``.
"""

from __future__ import annotations

import io
from typing import Any

import yaml

from .yaml_safe import safe_load

INFINITE_NS = 2**63 - 1

_POLICY_KEYS = ("history", "reliability", "durability", "liveliness")
_DURATION_KEYS = ("deadline", "lifespan", "liveliness_lease_duration")


def duration_to_dict(nanoseconds: int) -> dict[str, int]:
    """Split nanoseconds into the ``{sec, nsec}`` mapping rosbag2 writes.

    Parameters
    ----------
    nanoseconds : int
        Duration in ns (``2**63 - 1`` for infinite).

    Returns
    -------
    dict
        ``{"sec": ..., "nsec": ...}``.

    """
    sec, nsec = divmod(int(nanoseconds), 1_000_000_000)
    return {"sec": sec, "nsec": nsec}


def default_qos_dict(depth: int = 10) -> dict[str, Any]:
    """Return the default profile: reliable, volatile, keep_last ``depth``.

    Parameters
    ----------
    depth : int
        History depth.

    Returns
    -------
    dict
        A rosbag2 v9 QoS mapping.

    """
    inf = duration_to_dict(INFINITE_NS)
    return {
        "history": "keep_last",
        "depth": int(depth),
        "reliability": "reliable",
        "durability": "volatile",
        "deadline": dict(inf),
        "lifespan": dict(inf),
        "liveliness": "automatic",
        "liveliness_lease_duration": dict(inf),
        "avoid_ros_namespace_conventions": False,
    }


def _policy_name(value: Any) -> str:
    name = getattr(value, "name", None)
    if name is None:
        return str(value).lower()
    return "unknown" if name == "UNKNOWN" else name.lower()


def _duration_ns(value: Any) -> int:
    ns = getattr(value, "nanoseconds", value)
    return int(ns)


def qos_to_dict(profile: Any) -> dict[str, Any]:
    """Convert a QoS profile to the rosbag2 v9 mapping.

    Parameters
    ----------
    profile : rclpy.qos.QoSProfile or dict
        An rclpy profile (e.g. ``TopicEndpointInfo.qos_profile``), or a mapping already in
        rosbag2 form (returned normalized).

    Returns
    -------
    dict
        Keys in rosbag2's order: history, depth, reliability, durability, deadline,
        lifespan, liveliness, liveliness_lease_duration, avoid_ros_namespace_conventions.

    """
    if isinstance(profile, dict):
        out = default_qos_dict(int(profile.get("depth", 10)))
        for key in _POLICY_KEYS:
            if key in profile:
                out[key] = str(profile[key]).lower()
        for key in _DURATION_KEYS:
            if key in profile and isinstance(profile[key], dict):
                out[key] = {
                    "sec": int(profile[key].get("sec", 0)),
                    "nsec": int(profile[key].get("nsec", 0)),
                }
        if "avoid_ros_namespace_conventions" in profile:
            out["avoid_ros_namespace_conventions"] = bool(
                profile["avoid_ros_namespace_conventions"]
            )
        return out
    return {
        "history": _policy_name(profile.history),
        "depth": int(profile.depth),
        "reliability": _policy_name(profile.reliability),
        "durability": _policy_name(profile.durability),
        "deadline": duration_to_dict(_duration_ns(profile.deadline)),
        "lifespan": duration_to_dict(_duration_ns(profile.lifespan)),
        "liveliness": _policy_name(profile.liveliness),
        "liveliness_lease_duration": duration_to_dict(
            _duration_ns(profile.liveliness_lease_duration)
        ),
        "avoid_ros_namespace_conventions": bool(profile.avoid_ros_namespace_conventions),
    }


#: strings at least this long have their double-quoted text memoized (all: their analysis)
_MEMO_MIN_LEN = 256
_MEMO_MAX_ENTRIES = 4096
_ANALYSIS_MEMO: dict[tuple[str, bool], Any] = {}
_QUOTED_MEMO: dict[tuple[Any, ...], tuple[str, bool, bool, int, int, bool]] = {}


def _remember(memo: dict[Any, Any], key: Any, value: Any) -> None:
    if len(memo) >= _MEMO_MAX_ENTRIES:
        memo.clear()
    memo[key] = value


class _CppStyleDumper(yaml.SafeDumper):
    """Safe dumper indenting sequences under their key, as yaml-cpp does.

    The long strings of a bag's metadata (``custom_data``, the QoS profiles of each topic)
    are the same at every checkpoint and split, and PyYAML's emitter spends ~20 ms on a
    12 kB string, character by character, holding the GIL the recorder's receive thread
    needs. Their analysis and their double-quoted text are memoized (by the string and the
    emitter state they depend on), so a metadata dump costs about what its short values
    cost; the output is byte for byte the same.
    """

    def increase_indent(self, flow: bool = False, indentless: bool = False) -> None:
        """Never emit indentless sequences."""
        super().increase_indent(flow, False)

    def analyze_scalar(self, scalar: str) -> Any:  # noqa: D102 - PyYAML hook
        key = (scalar, self.allow_unicode)
        analysis = _ANALYSIS_MEMO.get(key)
        if analysis is None:
            analysis = super().analyze_scalar(scalar)
            _remember(_ANALYSIS_MEMO, key, analysis)
        return analysis

    def write_double_quoted(self, text: str, split: bool = True) -> None:  # noqa: D102
        if len(text) < _MEMO_MIN_LEN or self.encoding:
            super().write_double_quoted(text, split)
            return
        key = (text, split, self.whitespace, self.indention, self.column, self.indent,
               self.best_width, self.allow_unicode, self.best_line_break)
        done = _QUOTED_MEMO.get(key)
        if done is None:
            stream, line0 = self.stream, self.line
            self.stream = io.StringIO()
            try:
                super().write_double_quoted(text, split)
                done = (self.stream.getvalue(), self.whitespace, self.indention, self.column,
                        self.line - line0, self.open_ended)
            finally:
                self.stream = stream
            _remember(_QUOTED_MEMO, key, done)
        else:
            (_, self.whitespace, self.indention, self.column, lines, self.open_ended) = done
            self.line += lines
        self.stream.write(done[0])


def _represent_none(dumper: yaml.SafeDumper, _data: None) -> yaml.Node:
    return dumper.represent_scalar("tag:yaml.org,2002:null", "~")


_CppStyleDumper.add_representer(type(None), _represent_none)


def dump_yaml(data: Any) -> str:
    """Dump data as block YAML in the style of rosbag2's yaml-cpp output.

    Parameters
    ----------
    data : Any
        Plain data (dicts keep insertion order).

    Returns
    -------
    str
        YAML text ending with a newline.

    """
    return yaml.dump(
        data,
        Dumper=_CppStyleDumper,
        default_flow_style=False,
        sort_keys=False,
        allow_unicode=True,
        width=1 << 16,
    )


def qos_list_to_yaml(profiles: list[dict[str, Any]]) -> str:
    """Serialize a list of QoS mappings as the channel-metadata string rosbag2 writes.

    Parameters
    ----------
    profiles : list of dict
        rosbag2 v9 QoS mappings.

    Returns
    -------
    str
        YAML sequence text, ``""`` for no profiles.

    """
    if not profiles:
        return ""
    return dump_yaml([qos_to_dict(p) for p in profiles]).rstrip("\n")


def qos_list_from_yaml(text: str | list | None) -> list[dict[str, Any]]:
    """Parse ``offered_qos_profiles`` from channel metadata or ``metadata.yaml``.

    Accepts the v9 strings and the older integer enums (v8 and before).

    Parameters
    ----------
    text : str or list or None
        YAML text, or an already parsed sequence.

    Returns
    -------
    list of dict
        Normalized rosbag2 v9 QoS mappings.

    """
    if not text:
        return []
    items = safe_load(text) if isinstance(text, str) else text
    if not isinstance(items, list):
        return []
    ints = {
        "history": {0: "system_default", 1: "keep_last", 2: "keep_all", 3: "unknown"},
        "reliability": {
            0: "system_default",
            1: "reliable",
            2: "best_effort",
            3: "unknown",
            4: "best_available",
        },
        "durability": {
            0: "system_default",
            1: "transient_local",
            2: "volatile",
            3: "unknown",
            4: "best_available",
        },
        "liveliness": {
            0: "system_default",
            1: "automatic",
            3: "manual_by_topic",
            4: "unknown",
            5: "best_available",
        },
    }
    out = []
    for item in items:
        if not isinstance(item, dict):
            continue
        item = dict(item)
        for key, table in ints.items():
            if isinstance(item.get(key), int):
                item[key] = table.get(item[key], "unknown")
        out.append(qos_to_dict(item))
    return out


def qos_profile_for_replay(profiles: list[dict[str, Any]], depth: int = 100) -> Any:
    """Choose the rclpy QoS profile a player offers for a recorded topic.

    Like rosbag2, the recorded reliability and durability are reused when every recorded
    publisher offered the same ones; otherwise reliable/volatile. History is keep_last.

    Parameters
    ----------
    profiles : list of dict
        Recorded rosbag2 QoS mappings (may be empty).
    depth : int
        Minimum history depth.

    Returns
    -------
    rclpy.qos.QoSProfile
        The profile to publish with.

    """
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    reliability = ReliabilityPolicy.RELIABLE
    durability = DurabilityPolicy.VOLATILE
    rels = {p.get("reliability") for p in profiles}
    durs = {p.get("durability") for p in profiles}
    if rels == {"best_effort"}:
        reliability = ReliabilityPolicy.BEST_EFFORT
    if durs == {"transient_local"}:
        durability = DurabilityPolicy.TRANSIENT_LOCAL
    recorded_depth = max([int(p.get("depth", 0)) for p in profiles] or [0])
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=max(int(depth), recorded_depth, 1),
        reliability=reliability,
        durability=durability,
    )
