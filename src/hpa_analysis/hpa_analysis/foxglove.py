"""A Foxglove layout for the suite's bags: force tracking, coordination, pressures, passivity, 3D.

``python -m hpa_analysis.foxglove [-o FILE]`` writes ``config/foxglove/hpa_layout.json`` (the
shipped copy; a test keeps it equal to what this module generates, and checks every topic and
field path it names against a recorded bag). In Foxglove: open the bag's ``.mcap`` file, then
*Layouts → Import from file…* and pick the layout.

The labelled ``JointState`` topics (``/hpa/controller_state``, ``/hpa/pressures``,
``/hpa/sim/ground_truth``) carry their values by position, so every plotted series is a
message path ``/topic.position[i]`` whose index is looked up here from the names the core
publishes (:class:`hpa_core.controller.ControllerOutput`, ``PRESSURE_NAMES``,
``STATE_NAMES`` + ``TRUTH_KEYS``), and labelled with that name.

The passivity panel plots the supply integral of (57), S(t) = ∫ V_Lᵀ[(ρ+1)F_human + F_env] dt,
computed by a Foxglove user script from ``controller_state`` (V_L) and the simulator's
``ground_truth`` (F_human, F_env), next to the storage W (30) the controller publishes. The
script's ρ is the shipped ``controller.rho``; edit it in the script for another run.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

__all__ = ["layout", "layout_paths", "main", "PASSIVITY_TOPIC"]

PASSIVITY_TOPIC = "/studio_script/hpa_passivity"
DEFAULT_OUTPUT = Path("config") / "foxglove" / "hpa_layout.json"


def _controller_state_names() -> list[str]:
    from hpa_core.controller import ControllerOutput
    from hpa_core.records import flat_fields

    zero = {f.name: (0.0, 0.0) if "Vec2" in str(f.type) else 0.0
            for f in dataclasses.fields(ControllerOutput)}
    return list(flat_fields(ControllerOutput(**zero)))


def _names() -> dict[str, list[str]]:
    from hpa_core.plant import STATE_NAMES
    from hpa_core.sensors import PRESSURE_NAMES
    from hpa_core.simulator import TRUTH_KEYS

    return {"/hpa/controller_state": _controller_state_names(),
            "/hpa/pressures": list(PRESSURE_NAMES),
            "/hpa/sim/ground_truth": [*STATE_NAMES, *TRUTH_KEYS]}


def _series(topic: str, name: str, names: dict[str, list[str]]) -> dict[str, Any]:
    return {"value": f"{topic}.position[{names[topic].index(name)}]", "enabled": True,
            "timestampMethod": "headerStamp", "label": name}


def _plot(title: str, paths: list[dict[str, Any]]) -> dict[str, Any]:
    return {"title": title, "paths": paths, "showXAxisLabels": True, "showYAxisLabels": True,
            "showLegend": True, "legendDisplay": "floating", "showPlotValuesInLegend": False,
            "isSynced": True, "xAxisVal": "timestamp", "sidebarDimension": 240}


def _passivity_script(rho: float) -> str:
    return f"""// Supply integral of the passivity inequality (57):
//   S(t) = integral of V_L . [(rho + 1) F_human + F_env] dt   [J]
// V_L from /hpa/controller_state, F_human and F_env from the simulator's ground truth.
// (57) holds when S(t) >= -c^2 for all t; W is the controller's storage (30).
import {{ Input }} from "./types";

export const inputs = ["/hpa/controller_state", "/hpa/sim/ground_truth"];
export const output = "{PASSIVITY_TOPIC}";

const RHO = {rho!r}; // controller.rho of the run
type Out = {{ header: {{ stamp: {{ sec: number; nanosec: number }}; frame_id: string }};
             supply_J: number; W_J: number }};
let supply = 0;
let lastT: number | undefined;
let force: number[] | undefined; // (rho+1) F_human + F_env from the latest ground truth

function value(msg: any, name: string): number {{
  return msg.position[msg.name.indexOf(name)];
}}

export default function script(
  event: Input<"/hpa/controller_state"> | Input<"/hpa/sim/ground_truth">,
): Out | undefined {{
  const msg: any = event.message;
  if (event.topic === "/hpa/sim/ground_truth") {{
    force = [0, 1].map((i) => (RHO + 1) * value(msg, `F_human_${{i}}`) + value(msg, `F_env_${{i}}`));
    return undefined;
  }}
  const t = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9;
  if (force !== undefined && lastT !== undefined && t > lastT) {{
    const VL = [value(msg, "V_L_0"), value(msg, "V_L_1")];
    supply += (VL[0] * force[0] + VL[1] * force[1]) * (t - lastT);
  }}
  lastT = t;
  return {{ header: msg.header, supply_J: supply, W_J: value(msg, "W") }};
}}
"""


def layout(rho: float | None = None) -> dict[str, Any]:
    """The Foxglove layout as a JSON-ready mapping.

    Parameters
    ----------
    rho : float, optional
        ρ written into the passivity script (default: the shipped ``controller.rho``).

    Returns
    -------
    dict
        ``configById``, ``layout``, ``userNodes``, ... as Foxglove stores a layout.

    """
    if rho is None:
        from hpa_core.setup_run import load_run

        rho = float(load_run("amplify_sine").controller.rho)
    n = _names()
    cs, pr = "/hpa/controller_state", "/hpa/pressures"
    panels = {
        "Plot!force_pitch": _plot("Pitch force tracking: F_a vs F_a,d [N·m]",
                                  [_series(cs, k, n) for k in ("F_a_0", "F_a_d_0", "F_human_0")]),
        "Plot!force_reach": _plot("Reach force tracking: F_a vs F_a,d [N]",
                                  [_series(cs, k, n) for k in ("F_a_1", "F_a_d_1", "F_human_1")]),
        "Plot!coordination": _plot(
            "Coordination: shape velocity V_E [rad/s, m/s] and virtual velocity",
            [_series(cs, k, n) for k in ("V_E_0", "V_E_1", "qd_v_0", "qd_v_1")]
            + [{"value": "/hpa/joint_states.velocity[0]", "enabled": True,
                "timestampMethod": "headerStamp", "label": "pitch velocity"},
               {"value": "/hpa/joint_states.velocity[1]", "enabled": True,
                "timestampMethod": "headerStamp", "label": "reach velocity"}]),
        "Plot!pressures": _plot("Pressures (gauge) [Pa]",
                                [_series(pr, k, n) for k in n[pr]]
                                + [_series(cs, k, n) for k in ("P_d_0", "P_d_1")]),
        "Plot!passivity": _plot(
            "Passivity (57): supply integral S(t) and storage W [J]",
            [{"value": f"{PASSIVITY_TOPIC}.supply_J", "enabled": True,
              "timestampMethod": "headerStamp", "label": "S(t)"},
             {"value": f"{PASSIVITY_TOPIC}.W_J", "enabled": True,
              "timestampMethod": "headerStamp", "label": "W"}]),
        "3D!arm": {"layers": {"grid": {"layerId": "foxglove.Grid", "visible": True,
                                       "frameLocked": True, "size": 2, "divisions": 20}},
                   "followTf": "hpa_base", "scene": {}, "transforms": {},
                   "topics": {"/hpa/markers": {"visible": True}},
                   "cameraState": {"distance": 2.5, "perspective": True, "phi": 60,
                                   "thetaOffset": 90, "target": [0.5, 0, 0],
                                   "targetOffset": [0, 0, 0], "targetOrientation": [0, 0, 0, 1],
                                   "fovy": 45, "near": 0.01, "far": 100}},
    }
    tree = {"direction": "row", "splitPercentage": 60,
            "first": {"direction": "column",
                      "first": {"direction": "row", "first": "Plot!force_pitch",
                                "second": "Plot!force_reach"},
                      "second": {"direction": "row", "first": "Plot!coordination",
                                 "second": "Plot!pressures"}},
            "second": {"direction": "column", "first": "3D!arm", "second": "Plot!passivity"}}
    return {"configById": panels, "globalVariables": {},
            "userNodes": {"hpa_passivity": {"name": "hpa_passivity",
                                            "sourceCode": _passivity_script(rho)}},
            "linkedGlobalVariables": [],
            "playbackConfig": {"speed": 1, "messageOrder": "receiveTime"},
            "layout": tree}


def layout_paths(doc: dict[str, Any]) -> list[tuple[str, str, str]]:
    """Every plotted path of a layout as ``(topic, field path, label)``.

    Parameters
    ----------
    doc : dict
        A layout (:func:`layout` or a loaded file).

    Returns
    -------
    list of tuple
        ``("/hpa/controller_state", "position[13]", "F_a_0")``, ...; the 3D panel's topics
        come with an empty field path.

    """
    out = []
    for panel in doc["configById"].values():
        for p in panel.get("paths", []):
            topic, _, field = p["value"].partition(".")
            out.append((topic, field, p.get("label", "")))
        for topic in panel.get("topics", {}):
            out.append((topic, "", ""))
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m hpa_analysis.foxglove [-o FILE]``: write the layout."""
    p = argparse.ArgumentParser(prog="python -m hpa_analysis.foxglove",
                                description="Write the suite's Foxglove layout (JSON).")
    p.add_argument("-o", "--output", default=str(DEFAULT_OUTPUT), help=f"default {DEFAULT_OUTPUT}")
    a = p.parse_args(argv)
    out = Path(a.output)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(layout(), indent=2) + "\n")
    print(f"hpa_analysis.foxglove: wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
