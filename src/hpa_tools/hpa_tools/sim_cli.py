"""``hpa-sim``: run a scenario in the offline (ROS-free) simulator and print its summary."""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np
from hpa_core.analysis import json_safe
from hpa_core.kernels import warm_up
from hpa_core.loader import load, parse_override
from hpa_core.params import ConfigError
from hpa_core.run_summary import guidance_geometry, run_summary
from hpa_core.setup_run import default_files, make_controller, make_guidance
from hpa_core.simulator import simulate

from hpa_tools.progress import progress_bar

DEFAULT_PLOT_DIR = "runs/figures"


def sim_main(argv: list[str] | None = None) -> int:
    """Entry point of ``hpa-sim``."""
    ap = argparse.ArgumentParser(prog="hpa-sim", description=__doc__)
    ap.add_argument("scenario", nargs="?", default="amplify_sine",
                    help="scenario name under config/scenarios or a YAML path")
    ap.add_argument("--params-file", action="append", default=[],
                    help="extra ROS parameter file(s) overriding the defaults")
    ap.add_argument("-p", "--param", action="append", default=[], metavar="NAME:=VALUE",
                    help="override one parameter, as ros2 run's -p (e.g. "
                         "-p loop.rate:=500.0); after the files")
    ap.add_argument("--controller", choices=("passive", "baseline", "none"),
                    help="override loop.controller")
    ap.add_argument("--duration", type=float, help="override loop.duration [s]")
    ap.add_argument("--save", help="write all time series to this .npz file")
    ap.add_argument("--plot", metavar="DIR", nargs="?", const=DEFAULT_PLOT_DIR,
                    help="write the figures (PNG, named <scenario>_<figure>.png) to DIR "
                         f"(default {DEFAULT_PLOT_DIR})")
    ap.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    ap.add_argument("--command-ages", metavar="FILE",
                    help="replay measured command ages [s], one a line, on top of "
                         "scenario.sim.sensor_delay (hpa_core.loop_delay)")
    a = ap.parse_args(argv)
    try:
        overrides = dict(parse_override(text) for text in a.param)
        # --controller is the override controller.kind:=KIND (it wins over -p)
        if a.controller:
            overrides["controller.kind"] = a.controller
        if a.duration is not None:  # checked by the schema as the parameter: (0, 1e5] s
            overrides["loop.duration"] = a.duration
        given = [o for o, on in (("-p", a.param), ("--controller", a.controller),
                                 ("--duration", a.duration is not None)) if on]
        run = load([*default_files(a.scenario), *a.params_file], overrides,
                   override_source=" or ".join(given) or "-p")
        ctrl = make_controller(run)
        guide = make_guidance(run)
    except (ConfigError, FileNotFoundError) as exc:
        print(f"hpa-sim: {exc}", file=sys.stderr)
        return 2
    n = run.loop.samples
    ages = None
    if a.command_ages:
        from hpa_core.loop_delay import ages_from_file

        try:
            ages = ages_from_file(a.command_ages, run.loop.dt, n)
        except (OSError, ValueError) as exc:
            print(f"hpa-sim: --command-ages: {exc}", file=sys.stderr)
            return 2
    bar = progress_bar(n, f"hpa-sim {run.scenario.name}", unit="sample",
                       enabled=False if a.json else None)
    warm_up()  # the kernels' one-off load is not part of the real-time factor
    t0 = time.perf_counter()
    res = simulate(run.rig, run.scenario, run.loop, ctrl, guide, duration=a.duration,
                   progress=lambda k, _n: bar.update(k - bar.n), command_ages=ages)
    wall = time.perf_counter() - t0
    bar.update(n - bar.n)
    bar.close()
    out: dict[str, object] = run_summary(run, res, run.kind)
    out.update({"wall_time_s": round(wall, 3),
                "real_time_factor": round(float(res.t[-1] + res.meta["dt"]) / wall, 2)})
    circle, obstacles = guidance_geometry(run)
    if a.save:
        np.savez_compressed(a.save, t=res.t, **res.data)
        out["saved"] = a.save
    if a.plot:
        from hpa_tools.plots import all_figures

        figs = all_figures(res.t, res.data, run.controller, run.rig, a.plot, circle, obstacles,
                           prefix=f"{run.scenario.name}_")
        out["figures"] = [str(p) for p in figs]
    if a.json:
        print(json.dumps(json_safe(out), sort_keys=True, allow_nan=False))
    else:
        print(f"hpa-sim: scenario {run.scenario.name} ({run.scenario.description})")
        for k, v in out.items():
            print(f"  {k:32s} {v:.6g}" if isinstance(v, float) else f"  {k:32s} {v}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(sim_main())
