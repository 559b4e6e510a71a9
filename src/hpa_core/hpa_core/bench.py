"""``hpa-bench``: measure the core's speed (never asserted in tests; figures go to the docs).

Measures, on this machine: the plant's cost per control period (``sim.substeps`` RK4 substeps;
the compiled kernel and the Python reference),
the passive controller's step with and without the storage function W, the baseline's step,
and the offline simulator's real-time factor on the reference scenario.
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time

from .setup_run import load_run, make_controller
from .simulator import simulate


def _best_of(fn, n: int, repeat: int = 5) -> float:
    """Best mean time per call over ``repeat`` batches of ``n`` calls [s]."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        best = min(best, (time.perf_counter() - t0) / n)
    return best


def measure(scenario: str = "amplify_sine") -> dict[str, float | str]:
    """Run every benchmark and return the figures."""
    from .plant import Plant, PlantModel
    from .sensors import Sensors

    run = load_run(scenario)
    sc = run.scenario
    dt = 1.0 / sc.sim.control_rate
    model = PlantModel.build(run.rig, sc)
    plant = Plant(model, model.initial_state(sc.initial), dt / sc.sim.substeps, "compiled")
    ref = Plant(model, model.initial_state(sc.initial), dt / sc.sim.substeps, "python")
    sensors = Sensors(run.rig.sensors, 0)
    meas = sensors.measure(model.exact_measurement(0.0, plant.y))
    out: dict[str, float | str] = {"python": platform.python_version(), "machine": platform.machine()}
    out["plant_period_us"] = 1e6 * _best_of(lambda: plant.advance(0.0, 0.0, sc.sim.substeps), 2000)
    out["plant_period_python_us"] = 1e6 * _best_of(
        lambda: ref.advance(0.0, 0.0, sc.sim.substeps), 200)
    out["sensors_us"] = 1e6 * _best_of(lambda: sensors.measure(meas), 2000)
    for name, kind, storage in (("controller_step_us", "passive", False),
                                ("controller_step_with_W_us", "passive", True),
                                ("baseline_step_us", "baseline", False)):
        ctrl = make_controller(run, kind, compute_storage=storage)
        out[name] = 1e6 * _best_of(lambda c=ctrl: c.step(meas, (0.0, 0.0)), 500)
    for key, storage in (("simulator_real_time_factor", False),
                         ("simulator_real_time_factor_with_W", True)):
        t0 = time.perf_counter()
        res = simulate(run.rig, sc, make_controller(run, compute_storage=storage), duration=3.0)
        wall = time.perf_counter() - t0
        out[key] = float(res.t[-1] + dt) / wall
    return out


def bench_main(argv: list[str] | None = None) -> int:
    """Entry point of ``hpa-bench``."""
    ap = argparse.ArgumentParser(prog="hpa-bench", description=__doc__)
    ap.add_argument("--scenario", default="amplify_sine")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    a = ap.parse_args(argv)
    out = measure(a.scenario)
    if a.json:
        print(json.dumps(out, sort_keys=True))
    else:
        for k, v in out.items():
            print(f"  {k:30s} {v:.4g}" if isinstance(v, float) else f"  {k:30s} {v}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(bench_main())
