"""Generate docs/parameters.md from the schema: ``python -m hpa_core.paramdoc > docs/parameters.md``."""

from __future__ import annotations

from .config import ControllerParams, RigConfig, ScenarioConfig
from .params import iter_specs


def schema_sections() -> list[tuple[str, type, str]]:
    """(title, schema class, dotted prefix) of every documented section."""
    out = [("Rig (`config/rig.yaml`)", RigConfig, ""),
           ("Controller (`config/controller.yaml`)", ControllerParams, "controller."),
           ("Scenario (`config/scenarios/*.yaml`)", ScenarioConfig, "scenario.")]
    try:
        from .guidance_config import GuidanceParams

        out.append(("Guidance (`config/guidance.yaml`)", GuidanceParams, "guidance."))
    except ImportError:  # pragma: no cover - guidance not installed
        pass
    return out


def render() -> str:
    """The whole parameter reference as markdown."""
    lines = ["# Parameter reference", "",
             "Generated from the schema in `src/hpa_core/hpa_core/` by "
             "`python -m hpa_core.paramdoc`; a test keeps it current. Every parameter is a ROS 2 "
             "parameter with the dotted name shown; SI units, gauge pressures.", ""]
    for title, cls, prefix in schema_sections():
        lines += [f"## {title}", "", "| parameter | units | range | default | description |",
                  "|---|---|---|---|---|"]
        for s in iter_specs(cls, prefix):
            default = "required" if s.required else f"`{s.default}`"
            lines.append(f"| `{s.name}` | {s.units} | {s.range_text()} | {default} | {s.description} |")
        lines.append("")
    return "\n".join(lines)


if __name__ == "__main__":  # pragma: no cover
    print(render(), end="")
