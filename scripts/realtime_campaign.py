#!/usr/bin/env python3
"""Real-time campaign: (57) of the separate-process suite at 1 kHz, passivity layer on and off.

    python scripts/realtime_campaign.py [--runs 10] [--duration 6] [--domain 31]
                                        [--scenarios amplify_sine,guide_circle] [--layers on,off]
                                        [--out runs/campaign] [-p NAME:=VALUE ...]

Each run is ``scripts/run_suite.sh SCENARIO --mode realtime --record DIR`` (plant, controller,
guidance when the scenario has it, recorder: separate processes at the files' 1 kHz), with
``-p controller.passivity_layer.enabled:=true|false`` and ``-p loop.duration:=D``,
then ``hpa-report DIR --json --no-figures``. Prints one markdown row per run (verdict, min S of
(57) without allowance, worst margin with it, the layer's activity, coordination and radial
errors, and the measured loop delay: the share of the rig's periods run with the answer to
the previous sample (command age 0) and the controller's median sample age, from the bag's
/diagnostics via hpa-report) and writes every report to OUT/campaign.json. A short case for
CI (tests/nodes/test_realtime_campaign.py):

    python scripts/realtime_campaign.py --runs 1 --duration 1 --scenarios amplify_sine --layers on

Exit 0 when every run with the layer on is passive, 1 otherwise (2 when a run fails to start).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def run_one(scen: str, layer: bool, duration: float, domain: int, out: Path,
            params: tuple[str, ...] = ()) -> dict:
    """One real-time run and its report (the JSON of hpa-report)."""
    bag = out / f"{scen}_{'on' if layer else 'off'}_{out.name}"
    cmd = [str(ROOT / "scripts" / "run_suite.sh"), scen, "--mode", "realtime", "--record",
           str(bag), "--domain", str(domain), "--", "-p", f"loop.duration:={duration}",
           "-p", f"controller.passivity_layer.enabled:={'true' if layer else 'false'}",
           *(x for p in params for x in ("-p", p))]
    env = {**os.environ, "ROS_DOMAIN_ID": str(domain)}
    p = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=120 + 10 * duration)
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({p.returncode}): {p.stderr.strip()[-300:]}")
    r = subprocess.run(["hpa-report", str(bag), "--json", "--no-figures"], capture_output=True,
                       text=True, timeout=300)
    if r.returncode != 0:
        raise RuntimeError(f"hpa-report {bag} failed: {r.stderr.strip()}")
    return json.loads(r.stdout)


def _f(v, fmt="{:.3f}"):
    return "–" if v is None else fmt.format(v)


def main(argv: list[str] | None = None) -> int:
    """Run the campaign; print markdown."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--duration", type=float, default=6.0)
    ap.add_argument("--domain", type=int, default=int(os.environ.get("ROS_DOMAIN_ID", "31")))
    ap.add_argument("--scenarios", default="amplify_sine,guide_circle")
    ap.add_argument("--layers", default="on,off")
    ap.add_argument("--out", default="runs/campaign")
    ap.add_argument("-p", dest="params", action="append", default=[], metavar="NAME:=VALUE",
                    help="a parameter for every node of every run (e.g. "
                    "controller.pressure_lead:=0.00125)")
    a = ap.parse_args(argv)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    print("| scenario | layer | run | verdict | min S (57) [J] | worst S + c² [J] | to the person "
          "[J] | layer active | V_E RMS pitch, reach | radial RMS [mm] | command age 0 | "
          "sample age median [ms] |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for scen in a.scenarios.split(","):
        for lay in a.layers.split(","):
            layer = lay == "on"
            for i in range(a.runs):
                d = out / f"run{i}"
                d.mkdir(exist_ok=True)
                try:
                    m = run_one(scen, layer, a.duration, a.domain, d, tuple(a.params))
                except (RuntimeError, subprocess.TimeoutExpired) as exc:
                    print(f"realtime_campaign: {exc}", file=sys.stderr)
                    return 2
                rows.append({"scenario": scen, "layer": layer, "run": i, **m})
                rad = m.get("radial_error_rms")
                delay = m.get("loop_delay_measured") or {}
                print(f"| {scen} | {lay} | {i} | {'passive' if m.get('verdict_passive') else 'NOT passive'}"
                      f" | {_f(m.get('supply_min_J'))} | {_f(m.get('passivity_margin_min_J'))} | "
                      f"{_f(m.get('human_energy_min_J'))} | "
                      f"{_f(m.get('layer_active_fraction'), '{:.1%}')} | "
                      f"{_f(m.get('coordination_error_0'), '{:.4f}')}, "
                      f"{_f(m.get('coordination_error_1'), '{:.4f}')} | "
                      f"{_f(None if rad is None else 1e3 * rad, '{:.1f}')} | "
                      f"{_f(delay.get('age0_fraction'), '{:.1%}')} | "
                      f"{_f(delay.get('controller_median_ms'))} |", flush=True)
    (out / "campaign.json").write_text(json.dumps(rows, indent=1, default=str))
    bad = [r for r in rows if r["layer"] and r.get("verdict_passive") is not True]
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
