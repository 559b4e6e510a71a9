#!/usr/bin/env python3
"""Which delayed input breaks (57)? Groups of the controller's inputs delayed, one at a time.

    python scripts/delay_channels.py [--jobs 2] [--samples 2]

The controller sees the measured q and q̇, the pressures or F_handle (or a combination)
``--samples`` samples late while its other inputs are current; layer off, 1 kHz, the cases
of scripts/passivity_delay_table.py (guide_circle 6 s, contact 4 s). The delay is a FIFO in
front of the controller, not the simulator's ``scenario.sim.sensor_delay`` (which delays all
of them). Prints min S of (57) without allowance: the first table of docs/robustness.md's
"The pressure lead".
"""

from __future__ import annotations

import argparse
import collections
import dataclasses as dc
import sys
from multiprocessing import Pool
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from passivity_delay_table import CASES  # noqa: E402

#: the input groups: their names and the Measurement fields each delays
GROUPS = {"all": ("q", "qd", "pressures", "F_handle"), "q and qd": ("q", "qd"),
          "F_handle": ("F_handle",), "q, qd and F_handle": ("q", "qd", "F_handle"),
          "pressures": ("pressures",), "q, qd and pressures": ("q", "qd", "pressures"),
          "pressures and F_handle": ("pressures", "F_handle")}


class Delayed:
    """A controller whose ``fields`` of every sample arrive ``n`` samples late."""

    def __init__(self, inner, n: int, fields: tuple[str, ...]) -> None:
        self.inner, self.n, self.fields = inner, n, fields
        self.buf: collections.deque = collections.deque(maxlen=n + 1)

    def __getattr__(self, name):
        return getattr(self.inner, name)

    def step(self, m, F_guide=(0.0, 0.0)):
        """The inner controller's step on ``m`` with the delayed fields of n samples back."""
        self.buf.append(m)
        old = self.buf[0]  # the oldest kept: n samples back once the FIFO is full
        return self.inner.step(dc.replace(m, **{f: getattr(old, f) for f in self.fields}),
                               F_guide)


def one(job: tuple[str, str, int]) -> tuple[str, str, float]:
    """(case, group, min S [J]) of one run."""
    from hpa_core.analysis import supply_without_allowance
    from hpa_core.setup_run import load_run, make_controller, make_guidance
    from hpa_core.simulator import simulate

    case, group, n = job
    scen, dur, ov = CASES[case]
    run = load_run(scen, overrides={**ov, "loop.duration": dur,
                                    "controller.passivity_layer.enabled": False})
    ctl = Delayed(make_controller(run), n, GROUPS[group])
    res = simulate(run.rig, run.scenario, run.loop, ctl, make_guidance(run))
    S = supply_without_allowance(res.data, run.controller, 1.0 / run.loop.rate)
    return case, group, float(S.min())


def main(argv: list[str] | None = None) -> int:
    """Run the grid; print a markdown table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--samples", type=int, default=2)
    a = ap.parse_args(argv)
    cases = ("guide_circle", "contact")
    with Pool(a.jobs) as pool:
        got = pool.map(one, [(c, g, a.samples) for g in GROUPS for c in cases])
    S = {(c, g): v for c, g, v in got}
    print(f"| delayed by {a.samples} samples | " + " | ".join(cases) + " |")
    print("|---|" + "---|" * len(cases))
    for g in GROUPS:
        print(f"| {g} | " + " | ".join(f"{S[c, g]:.3f} J" for c in cases) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
