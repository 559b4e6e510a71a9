"""Generate docs/parameters.md from the schema: ``python -m hpa_core.paramdoc > docs/parameters.md``.

The sections are those of :func:`hpa_core.loader.sections`: the core's physics schema, then
the settings of the ROS nodes registered by ``hpa_ros.schema`` and ``hpa_driver.schema``,
under their own heading.
"""

from __future__ import annotations

from .loader import Section, sections
from .params import iter_specs


def _table(sec: Section, level: str) -> list[str]:
    lines = [f"{level} {sec.title}", "", "| parameter | units | range | default | description |",
             "|---|---|---|---|---|"]
    for s in iter_specs(sec.cls, sec.prefix):
        default = "required" if s.required else f"`{s.default}`"
        flag = " (safety)" if s.safety else ""
        lines.append(f"| `{s.name}`{flag} | {s.units} | {s.range_text()} | {default} "
                     f"| {s.description} |")
    return [*lines, ""]


def render() -> str:
    """The whole parameter reference as markdown."""
    lines = ["# Parameter reference", "",
             "Generated from the schema (`src/hpa_core/hpa_core/` for the physics, "
             "`src/hpa_ros/hpa_ros/schema.py` and `src/hpa_driver/hpa_driver/schema.py` for "
             "the nodes' own settings) by "
             "`python -m hpa_core.paramdoc`; a test keeps it current. Every parameter is a ROS 2 "
             "parameter with the dotted name shown; SI units, gauge pressures. Every tool and "
             "node rejects an unknown name or a value of the wrong type, naming it and the file "
             "(or `-p`) it came from.", ""]
    all_sections = sections()
    for sec in all_sections:
        if not sec.node:
            lines += _table(sec, "##")
    nodes = [sec for sec in all_sections if sec.node]
    if nodes:
        lines += ["## Node settings", "",
                  "Settings of the ROS nodes only (watchdogs, timing, lock-step handshake, "
                  "markers, the driver's adapter). They may stand in the same parameter "
                  "files; the offline simulator (`hpa-sim`, `hpa-sweep`) checks and ignores "
                  "them.", ""]
        for sec in nodes:
            lines += _table(sec, "###")
    return "\n".join(lines)


if __name__ == "__main__":  # pragma: no cover
    print(render(), end="")
