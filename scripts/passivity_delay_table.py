#!/usr/bin/env python3
"""The passivity-under-delay table of docs/robustness.md: case × loop delay, layer on and off.

    python scripts/passivity_delay_table.py [--jobs 2] [--cases guide_circle,contact] [--json OUT]
        [--pressure-lead match [--lead-hold 0.25]] [-p NAME:=VALUE ...]

Cases (the bars of issue 19): guide_circle 6 s, obstacle_push 4 s and the ``contact`` block of
config/sweeps/robustness.yaml with operator stiffness 1000 N/m, 4 s; delays of 0–3 samples at
1 kHz and 1 sample at 500 Hz (``scenario.sim.sensor_delay``); plus delay-free amplify_sine at
ρ = 3, 7, 10. Columns: min S of (57) without allowance with the controller's V_L
(``supply_min_J``), the same at the port with the rig's true q̇ (``port_supply_min_J``), and the
most energy handed to the person, min of ∫F_humanᵀq̇ (``human_energy_min_J``). Every run is
``hpa-sim``'s summary (:func:`hpa_core.run_summary.run_summary`), the
layer switched with ``controller.passivity_layer.enabled``. ``--pressure-lead match`` sets
``controller.pressure_lead`` of each run to its own delay plus ``--lead-hold`` samples (the
controller told the loop delay). Prints a markdown table.
"""

from __future__ import annotations

import argparse
import json
import sys
from multiprocessing import Pool

from hpa_core.delay_margin import CONTACT as _CONTACT
from hpa_core.pressure_lead import HOLD_SHARE

#: the contact case of the delay-margin tool (its duration is CASES'), operator arm stiffness 1000 N/m
CONTACT = {**{k: v for k, v in _CONTACT.items() if k != "loop.duration"},
           "scenario.operator.stiffness": 1000.0}
CASES = {"guide_circle": ("guide_circle", 6.0, {}), "obstacle_push": ("obstacle_push", 4.0, {}),
         "contact": ("amplify_sine", 4.0, CONTACT)}
DELAYS = {"0": {}, "1": {"scenario.sim.sensor_delay": 1}, "2": {"scenario.sim.sensor_delay": 2},
          "3": {"scenario.sim.sensor_delay": 3},
          "1@500Hz": {"scenario.sim.sensor_delay": 1, "loop.rate": 500.0}}
KEYS = ("supply_min_J", "port_supply_min_J", "human_energy_min_J", "coordination_error_0",
        "coordination_error_1", "radial_error_rms",
        "rendered_gain_0", "rendered_gain_1", "layer_dissipated_J", "layer_active_fraction",
        "human_energy_J")


def one(job: tuple[str, str, bool, float | None, dict, float | None]) -> dict:
    """Run one case; return its figures."""
    from hpa_core.run_summary import run_summary
    from hpa_core.setup_run import load_run, make_controller, make_guidance
    from hpa_core.simulator import simulate

    case, delay, layer, rho, extra, hold = job
    if case == "amplify_sine":
        scen, dur, ov = "amplify_sine", None, {}
    else:
        scen, dur, ov = CASES[case]
    o = {**ov, **DELAYS[delay], **extra, "controller.passivity_layer.enabled": layer}
    if hold is not None:  # the pressures led by the run's own delay plus ``hold`` samples
        rate = float(o.get("loop.rate", 1000.0))
        o["controller.pressure_lead"] = (o.get("scenario.sim.sensor_delay", 0) + hold) / rate
    if dur:
        o["loop.duration"] = dur
    if rho is not None:
        o["controller.rho"] = rho
    run = load_run(scen, overrides=o)
    res = simulate(run.rig, run.scenario, run.loop, make_controller(run), make_guidance(run))
    s = run_summary(run, res, run.kind)
    return {"case": case, "delay": delay, "layer": layer, "rho": rho,
            **{k: s.get(k) for k in KEYS}}


def _f(v, fmt="{:.3g}"):
    return "–" if v is None else fmt.format(v)


def main(argv: list[str] | None = None) -> int:
    """Run the table; print markdown (and write JSON with ``--json``)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--cases", default="guide_circle,obstacle_push,contact,amplify_sine")
    ap.add_argument("--delays", default=",".join(DELAYS))
    ap.add_argument("--layer", choices=("on", "off", "both"), default="both")
    ap.add_argument("--json", metavar="OUT")
    ap.add_argument("--pressure-lead", choices=("off", "match"), default="off",
                    help="match: controller.pressure_lead = the run's delay + HOLD samples")
    ap.add_argument("--lead-hold", type=float, default=HOLD_SHARE, metavar="HOLD",
                    help="the samples --pressure-lead match adds to the delay "
                    "(default %(default)s: hpa_core.pressure_lead.HOLD_SHARE)")
    ap.add_argument("-p", dest="params", action="append", default=[], metavar="NAME:=VALUE",
                    help="a parameter for every run (e.g. controller.passivity_layer.threshold:=0.03)")
    a = ap.parse_args(argv)
    from hpa_core.loader import parse_override
    extra = dict(parse_override(p) for p in a.params)
    layers = {"on": (True,), "off": (False,), "both": (True, False)}[a.layer]
    lead = a.lead_hold if a.pressure_lead == "match" else None
    jobs = []
    for case in a.cases.split(","):
        for layer in layers:
            if case == "amplify_sine":
                jobs += [(case, "0", layer, r, extra, lead) for r in (3.0, 7.0, 10.0)]
            else:
                jobs += [(case, d, layer, None, extra, lead) for d in a.delays.split(",")]
    with Pool(a.jobs) as pool:
        rows = pool.map(one, jobs)
    print("| case | delay | layer | min S (57) [J] | at the port [J] | to the person [J] | "
          "V_E RMS pitch, reach | radial RMS [mm] | rendered gain | layer work [J] | "
          "layer active |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        name = r["case"] + (f" ρ={r['rho']:g}" if r["rho"] is not None else "")
        rad = None if r["radial_error_rms"] is None else 1e3 * r["radial_error_rms"]
        print(f"| {name} | {r['delay']} | {'on' if r['layer'] else 'off'} | "
              f"{_f(r['supply_min_J'], '{:.3f}')} | {_f(r['port_supply_min_J'], '{:.3f}')} | "
              f"{_f(r['human_energy_min_J'], '{:.3f}')} | {_f(r['coordination_error_0'], '{:.4f}')}, "
              f"{_f(r['coordination_error_1'], '{:.4f}')} | {_f(rad, '{:.1f}')} | "
              f"{_f(r['rendered_gain_0'])}, {_f(r['rendered_gain_1'])} | "
              f"{_f(r['layer_dissipated_J'] if r['layer'] else None)} | "
              f"{_f(r['layer_active_fraction'] if r['layer'] else None, '{:.1%}')} |")
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(rows, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
