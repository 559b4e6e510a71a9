"""Reading the YAML inside a bag (``metadata.yaml``, the ``rosbag2`` record, QoS profiles).

A bag comes from elsewhere: its YAML is read with aliases refused and nesting bounded, so a
file built to explode (an alias bomb) ends in :class:`YamlRefused` (a ``yaml.YAMLError``,
which the readers already turn into one line) at once instead of exhausting memory.
rosbag2 writes no aliases. The same rule for parameter files is :mod:`hpa_core.ros_yaml`
(the storage package depends on no other package of the suite, so it keeps its own copy of
this rule).
"""

from __future__ import annotations

from typing import Any

import yaml

__all__ = ["MAX_DEPTH", "YamlRefused", "safe_load"]

#: deepest nesting of mappings and sequences read
MAX_DEPTH = 64


class YamlRefused(yaml.YAMLError):
    """An alias or too deep nesting; the message is one line with line and column."""


class _Loader(yaml.SafeLoader):
    def __init__(self, stream: Any) -> None:
        super().__init__(stream)
        self._depth = 0

    def compose_node(self, parent: Any, index: Any) -> Any:  # noqa: D102 - PyYAML hook
        mark = self.peek_event().start_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}"
        if self.check_event(yaml.AliasEvent):
            raise YamlRefused(f"{where}: YAML aliases (*name) are not allowed")
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                raise YamlRefused(f"{where}: nested deeper than {MAX_DEPTH} levels")
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1


def safe_load(text: str | bytes) -> Any:
    """``yaml.safe_load`` without aliases and with bounded nesting.

    Raises
    ------
    YamlRefused
        On an alias or nesting deeper than :data:`MAX_DEPTH`.
    yaml.YAMLError
        On invalid YAML.

    """
    return yaml.load(text, Loader=_Loader)  # noqa: S506 - SafeLoader subclass
