"""The delay margin of a tuning: the largest effective loop delay at which (57) holds.

::

    python -m hpa_core.delay_margin [--params-file FILE]... [-p NAME:=VALUE]... [--case contact]
                                    [--check SECONDS] [--map] [--json]

The margin is a time, not a sample count: the effective delay is the delay plus half a sample
(the zero-order hold), d_eff = (n + ½)/f at n samples of ``scenario.sim.sensor_delay`` and
control rate f. The tool runs the chosen case *without* the passivity layer at each candidate
d_eff (n = 1, f = 1.5/d_eff; d_eff = ½/f for n = 0 at the file's rate) and reports the largest
candidate below the first at which min S(t) of (57) without allowance falls below −0.05 J,
with the controller's V_L or at the port with the rig's true q̇ (:func:`passes`).

Cases: ``contact`` (default; the ``contact`` block of config/sweeps/robustness.yaml with the
operator arm stiffness of ``--stiffness``, 4 s) and ``guide_circle`` (6 s). ``--check D`` exits 1
when the margin is below D seconds (a lab's CI can gate a tuning on its expected delay).
``--map`` prints the margin over M_v scale × ρ × the hand–handle grip stiffness
(``scenario.operator.grip_stiffness``, :data:`MAP_GRIP`; docs/robustness.md).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Mapping, Sequence
from typing import Any

__all__ = ["CANDIDATES", "MAP_GRIP", "margin", "passes", "main"]

#: candidate effective delays [s], ascending
CANDIDATES = (0.5e-3, 1.0e-3, 1.25e-3, 1.5e-3, 2.0e-3, 3.0e-3)
TOLERANCE_J = 0.05
#: the hand–handle grip stiffnesses of ``--map`` [N/m] (the scenario default is 2e4)
MAP_GRIP = (5e3, 2e4, 8e4)

CONTACT = {"scenario.initial.theta": 0.0, "scenario.initial.x": 0.62,
           "scenario.operator.model": "impedance", "scenario.operator.intent": "point_to_point",
           "scenario.operator.target": [0.75, 0.0], "scenario.operator.move_time": 1.5,
           "scenario.environment.wall_enabled": True,
           "scenario.environment.wall_point": [0.70, 0.0],
           "scenario.environment.wall_normal": [-1.0, 0.0], "loop.duration": 4.0}
CASES = {"contact": ("amplify_sine", CONTACT), "guide_circle": ("guide_circle",
                                                               {"loop.duration": 6.0})}


def _timing(d_eff: float, rate: float) -> dict[str, Any]:
    """(sensor_delay, loop.rate) overrides giving the effective delay d_eff [s]."""
    if abs(d_eff - 0.5 / rate) < 1e-9:
        return {"scenario.sim.sensor_delay": 0}
    return {"scenario.sim.sensor_delay": 1, "loop.rate": 1.5 / d_eff}


def passes(d_eff: float, case: str = "contact", files: Sequence[str] = (),
           overrides: Mapping[str, Any] | None = None, stiffness: float = 1000.0) -> float:
    """Min S of (57) without allowance [J] of ``case`` at d_eff, the layer off.

    The smaller of two: S with the controller's V_L (``supply_min_J``) and S at the port, with
    the rig's true q̇ (``port_supply_min_J``). Under delay V_L is computed from delayed samples
    and the first can hold while the person is handed energy: at one sample of 1 kHz
    (1.5 ms) the contact case gives −0.000 J with V_L and −4.2 J at the port.
    """
    from .loader import load
    from .run_summary import run_summary
    from .setup_run import default_files, make_controller, make_guidance
    from .simulator import simulate

    scen, ov = CASES[case]
    base = load([*default_files(scen), *files], {**ov, **(overrides or {})})
    o = {**ov, **(overrides or {}), **_timing(d_eff, base.loop.rate),
         "controller.passivity_layer.enabled": False}
    if case == "contact":
        o["scenario.operator.stiffness"] = stiffness
    run = load([*default_files(scen), *files], o)
    res = simulate(run.rig, run.scenario, run.loop, make_controller(run), make_guidance(run))
    s = run_summary(run, res, run.kind)
    vals = [s.get("supply_min_J"), s.get("port_supply_min_J")]
    if any(v is None or v != v for v in vals):
        return float("-inf")
    return float(min(vals))


def margin(case: str = "contact", files: Sequence[str] = (),
           overrides: Mapping[str, Any] | None = None, stiffness: float = 1000.0,
           candidates: Sequence[float] = CANDIDATES) -> tuple[float, dict[float, float]]:
    """(margin [s], {d_eff: min S [J]}): the largest candidate below the first failing one.

    0.0 when the smallest candidate already fails.
    """
    seen: dict[float, float] = {}
    best = 0.0
    for d in candidates:
        seen[d] = passes(d, case, files, overrides, stiffness)
        if seen[d] < -TOLERANCE_J:
            break
        best = d
    return best, seen


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; exit 0, 1 when ``--check`` fails, 2 on a configuration error."""
    from .loader import parse_override
    from .params import ConfigError

    ap = argparse.ArgumentParser(prog="python -m hpa_core.delay_margin",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--params-file", action="append", default=[])
    ap.add_argument("-p", "--param", action="append", default=[], metavar="NAME:=VALUE")
    ap.add_argument("--case", choices=sorted(CASES), default="contact")
    ap.add_argument("--stiffness", type=float, default=1000.0,
                    help="operator arm stiffness of the contact case [N/m]")
    ap.add_argument("--check", type=float, metavar="SECONDS",
                    help="exit 1 when the margin is below this effective delay")
    ap.add_argument("--map", action="store_true",
                    help="margin over M_v x {1, 2, 3.3}, rho {3, 5, 7, 10}, grip stiffness "
                         "{5e3, 2e4, 8e4} N/m")
    ap.add_argument("--candidates", metavar="S,S,...",
                    help="candidate effective delays [s], ascending (default: "
                         + ",".join(f"{d:g}" for d in CANDIDATES) + ")")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(list(sys.argv[1:] if argv is None else argv))
    try:
        ov = dict(parse_override(t) for t in a.param)
        if a.map:
            from .loader import load
            from .setup_run import default_files

            Mv = load(default_files("amplify_sine")).controller.M_v
            rows = []
            for f in (1.0, 2.0, 3.3):
                for rho in (3.0, 5.0, 7.0, 10.0):
                    for k in MAP_GRIP:
                        o = {**ov, "controller.M_v": [f * Mv[0], Mv[1], Mv[2], f * Mv[3]],
                             "controller.rho": rho, "scenario.operator.grip_stiffness": k}
                        m, _ = margin(a.case, a.params_file, o, a.stiffness)
                        rows.append({"M_v_scale": f, "rho": rho, "grip_stiffness": k,
                                     "margin_s": m})
                        print(f"M_v x{f:g} rho {rho:g} grip {k:g} N/m: margin "
                              f"{m * 1e3:.2f} ms", flush=True)
            if a.json:
                print(json.dumps(rows))
            return 0
        cands = (tuple(sorted(float(v) for v in a.candidates.split(",")))
                 if a.candidates else CANDIDATES)
        m, seen = margin(a.case, a.params_file, ov, a.stiffness, cands)
    except (ConfigError, FileNotFoundError, ValueError) as exc:
        print(f"delay_margin: {exc}", file=sys.stderr)
        return 2
    if a.json:
        print(json.dumps({"margin_s": m, "case": a.case,
                          "min_supply_J": {f"{d:.6g}": v for d, v in seen.items()}}))
    else:
        for d, v in seen.items():
            print(f"  effective delay {d * 1e3:5.2f} ms: min S of (57), V_L or port {v:10.4f} J "
                  f"{'ok' if v >= -TOLERANCE_J else 'FAILS'}")
        print(f"delay margin ({a.case}, layer off): {m * 1e3:.2f} ms")
    if a.check is not None and m < a.check:
        print(f"delay_margin: the tuning's margin {m * 1e3:.2f} ms is below the expected "
              f"{a.check * 1e3:.2f} ms", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
