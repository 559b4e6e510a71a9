#!/usr/bin/env python3
"""obstacle_push around its shipped point, with loop delay and the passivity layer on.

    python scripts/obstacle_delay_variants.py [--jobs 2] [--delays 1,2,3] [--pressure-lead match]

The person's push (20, 40 N) and the target's offset from the line through the obstacle's
centre (−0.03, 0.01, 0.05 m; the scenario's is 0.01) × ``scenario.sim.sensor_delay``; 4 s
each, ``hpa-sim``'s summary. Prints min S of (57) without allowance and the closest approach.
The table of docs/robustness.md ("The virtual wall").
"""

from __future__ import annotations

import argparse
import itertools
import sys
from multiprocessing import Pool

FORCES = (20.0, 40.0)
OFFSETS = (-0.03, 0.01, 0.05)


def one(job: tuple[int, float, float, bool]
        ) -> tuple[int, float, float, float, float | None]:
    """(delay, push [N], offset [m], min S [J], closest approach [m]) of one run."""
    from hpa_core.pressure_lead import matched_lead
    from hpa_core.run_summary import run_summary
    from hpa_core.setup_run import load_run, make_controller, make_guidance
    from hpa_core.simulator import simulate

    delay, force, offset, lead = job
    o = {"scenario.sim.sensor_delay": delay, "loop.duration": 4.0,
         "scenario.operator.push_force": force, "scenario.operator.target": [0.80, offset]}
    if lead:  # the pressures led by the matched lead of the delay (at 1 kHz)
        o["controller.pressure_lead"] = matched_lead(delay / 1000.0, 1000.0)
    run = load_run("obstacle_push", overrides=o)
    res = simulate(run.rig, run.scenario, run.loop, make_controller(run), make_guidance(run))
    s = run_summary(run, res, run.kind)
    return delay, force, offset, s["supply_min_J"], s.get("min_obstacle_clearance")


def main(argv: list[str] | None = None) -> int:
    """Run the grid; print a markdown table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--delays", default="1,2,3")
    ap.add_argument("--pressure-lead", choices=("off", "match"), default="off",
                    help="match: controller.pressure_lead = the delay + a quarter sample "
                    "(hpa_core.pressure_lead.matched_lead)")
    a = ap.parse_args(argv)
    lead = a.pressure_lead == "match"
    delays = [int(d) for d in a.delays.split(",")]
    with Pool(a.jobs) as pool:
        rows = pool.map(one, [(*j, lead) for j in itertools.product(delays, FORCES, OFFSETS)])
    print("| delay | push [N] | target offset [m] | min S (57) [J] | closest approach [mm] |")
    print("|---|---|---|---|---|")
    for d, f, o, S, c in rows:
        print(f"| {d} | {f:g} | {o:+g} | {S:.3f} | {'–' if c is None else f'{1e3 * c:.1f}'} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
