"""``hpa-bench``: measure the core's speed (never asserted in tests; figures go to the docs).

Measures, on this machine: the plant's cost per control period (``sim.substeps`` RK4 substeps;
the compiled kernel and the Python reference), the passive controller's step with and without
the storage function W (compiled; the readable reference beside it), W alone, the baseline's
step, and the offline simulator's real-time factor on the reference scenario. The passive step
is also timed inside a run where the passivity layer acts (:func:`acting_step`): guide_circle
with three samples of loop delay, the layer scaling nearly every sample, and the same run with
the pressures led by the delay (``controller.pressure_lead``) and with the layer off.
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time

from hpa_core.kernels import warm_up
from hpa_core.pressure_lead import matched_lead
from hpa_core.setup_run import controller_model, load_run, make_controller, make_guidance
from hpa_core.simulator import simulate


def _best_of(fn, n: int, repeat: int = 5) -> float:
    """Best mean time per call over ``repeat`` batches of ``n`` calls [s]."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        best = min(best, (time.perf_counter() - t0) / n)
    return best


def _controller(run, kind: str, storage: bool, kernel: str | None):
    from hpa_core.controller import VirtualCoordinationController

    if kind == "passive":
        return VirtualCoordinationController(
            run.controller, controller_model(run.rig, run.controller.model_error),
            1.0 / run.loop.rate, storage, kernel)
    return make_controller(run, kind, compute_storage=storage)


#: the run :func:`acting_step` times: guide_circle, 2 s, three samples of delay
ACTING_RUN = {"loop.duration": 2.0, "scenario.sim.sensor_delay": 3}


def acting_step(overrides: dict | None = None) -> tuple[float, float]:
    """The compiled passive step timed inside a delayed guide_circle run.

    Returns (mean step time [µs], fraction of samples the passivity layer acted on). Each
    call of the controller's ``step`` is timed with ``time.perf_counter`` around it, inside
    :func:`hpa_core.simulator.simulate` (kernels loaded beforehand).
    """
    run = load_run("guide_circle", overrides={**ACTING_RUN, **(overrides or {})})
    ctrl = make_controller(run, compute_storage=False)
    spent = [0.0, 0]
    step = ctrl.step

    def timed(m, F_guide=(0.0, 0.0)):
        t0 = time.perf_counter()
        out = step(m, F_guide)
        spent[0] += time.perf_counter() - t0
        spent[1] += 1
        return out

    ctrl.step = timed
    simulate(run.rig, run.scenario, run.loop, ctrl, make_guidance(run))
    layer = getattr(ctrl, "layer_state", None) or {"active": 0}
    return 1e6 * spent[0] / spent[1], layer["active"] / spent[1]


def measure(scenario: str = "amplify_sine") -> dict[str, float | str]:
    """Run every benchmark and return the figures."""
    from hpa_core.plant import Plant, PlantModel
    from hpa_core.sensors import Sensors

    run = load_run(scenario)
    sc = run.scenario
    dt = run.loop.dt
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
    for name, kind, storage, kernel in (
            ("controller_step_us", "passive", False, "compiled"),
            ("controller_step_with_W_us", "passive", True, "compiled"),
            ("controller_step_python_us", "passive", False, "python"),
            ("controller_step_with_W_python_us", "passive", True, "python"),
            ("baseline_step_us", "baseline", False, None)):
        ctrl = _controller(run, kind, storage, kernel)
        out[name] = 1e6 * _best_of(lambda c=ctrl: c.step(meas, (0.0, 0.0)), 500)
    # the storage function alone: the fluid terms of (30) at this sample
    ref = _controller(run, "passive", True, "python")
    o = ref.step(meas, (0.0, 0.0))
    args = (o.P_d, o.P_tilde, ref.act.cylinder.geometry(meas.q[0])[2],
            0.5 * (meas.pressures[2] + meas.pressures[3]))
    out["storage_W_python_us"] = 1e6 * _best_of(lambda: ref._fluid_storage(*args), 500)
    from hpa_core.controller_kernel import fluid_storage, pack_fluid

    F = pack_fluid(run.rig.fluid)
    (Pd, Pt, V1, P_mean), Vm = args, run.rig.motor.V_m
    out["storage_W_us"] = 1e6 * _best_of(
        lambda: fluid_storage(F, Pt[0], Pd[0], Pt[1], Pd[1], V1, Vm, P_mean), 2000)
    # as hpa-sim times it: the whole scenario, controller built and kernels loaded beforehand
    warm_up()
    for key, storage in (("simulator_real_time_factor", False),
                         ("simulator_real_time_factor_with_W", True)):
        ctrl = make_controller(run, compute_storage=storage)
        t0 = time.perf_counter()
        res = simulate(run.rig, sc, run.loop, ctrl)
        wall = time.perf_counter() - t0
        out[key] = float(res.t[-1] + dt) / wall
    # the led run's lead: the matched lead of its delay (recorded: hpa-bench's table names it)
    out["controller_step_layer_acting_led_lead_ms"] = 1e3 * matched_lead(
        ACTING_RUN["scenario.sim.sensor_delay"] / run.loop.rate, run.loop.rate)
    for key, ov in (("controller_step_layer_acting_us", {}),
                    ("controller_step_layer_acting_led_us", {"controller.pressure_lead":
                     1e-3 * out["controller_step_layer_acting_led_lead_ms"]}),
                    ("controller_step_delayed_layer_off_us",
                     {"controller.passivity_layer.enabled": False})):
        out[key], out[key.replace("_us", "_active")] = acting_step(ov)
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
