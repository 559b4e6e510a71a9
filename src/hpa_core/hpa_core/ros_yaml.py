"""YAML as the nodes read it: the one parser of every parameter file and override.

The nodes' parameter files are parsed by rcl's YAML parser, which reads ``1e-4`` as a
float and refuses aliases (``*name``). Every offline tool (``hpa-sim``, ``hpa-sweep``,
``hpa-udp-rig``, ``hpa-udp-host``, ``hpa-report``, ``hpa-replay-check``,
``hpa-driver-check`` ...) reads its files through :func:`parse_yaml`, which does the same,
so a file one accepts the other accepts too, and a file built to explode (an alias bomb:
nine aliases of nine aliases ... expand to 10^9 values from a few hundred bytes) ends in
:class:`YamlRefused` (a ``yaml.YAMLError``) at once instead of exhausting memory.

Expansion is bounded: without aliases the parsed document is at most proportional to the
text, which is limited to :data:`MAX_BYTES`; nesting is limited to :data:`MAX_DEPTH` levels
(PyYAML's composer recurses once per level, so a deep file would otherwise end in a
``RecursionError``).
"""

from __future__ import annotations

import re
from typing import Any

import yaml

__all__ = ["MAX_BYTES", "MAX_DEPTH", "YamlRefused", "parse_yaml"]

#: largest YAML text read [bytes] (a full parameter file is ~20 kB)
MAX_BYTES = 16 * 1024 * 1024
#: deepest nesting of mappings and sequences (the parameter files use 5)
MAX_DEPTH = 64


class YamlRefused(yaml.YAMLError):
    """A YAML text the nodes' parser refuses too: an alias, too deep, too large.

    Its message is one line naming what and where (line, column).
    """


class _Loader(yaml.SafeLoader):
    """SafeLoader as rcl's parser: no aliases, bounded depth, ``1e-4`` and ``3.0e5`` floats."""

    def __init__(self, stream: Any) -> None:
        super().__init__(stream)
        self._depth = 0

    def compose_node(self, parent: Any, index: Any) -> Any:  # noqa: D102 - PyYAML hook
        if self.check_event(yaml.AliasEvent):
            mark = self.peek_event().start_mark
            raise YamlRefused(f"line {mark.line + 1}, column {mark.column + 1}: YAML aliases "
                              "(*name) are not allowed (the nodes' parameter parser refuses "
                              "them too)")
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                mark = self.peek_event().start_mark
                raise YamlRefused(f"line {mark.line + 1}, column {mark.column + 1}: nested "
                                  f"deeper than {MAX_DEPTH} levels")
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(
        r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
        |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
        |\.[0-9_]+(?:[eE][-+][0-9]+)?
        |[-+]?\.(?:inf|Inf|INF)
        |\.(?:nan|NaN|NAN))$""",
        re.X,
    ),
    list("-+0123456789."),
)


def parse_yaml(text: str) -> Any:
    """Parse YAML text as the nodes do (ROS number resolution, no aliases, bounded).

    Parameters
    ----------
    text : str
        The YAML document.

    Returns
    -------
    object
        The parsed document (``None`` for an empty one).

    Raises
    ------
    YamlRefused
        On an alias, nesting deeper than :data:`MAX_DEPTH` or a text over :data:`MAX_BYTES`.
    yaml.YAMLError
        On invalid YAML.

    """
    if len(text) > MAX_BYTES:
        raise YamlRefused(f"{len(text)} characters, more than the {MAX_BYTES} a parameter "
                          "file may have")
    return yaml.load(text, Loader=_Loader)  # noqa: S506 - SafeLoader subclass
