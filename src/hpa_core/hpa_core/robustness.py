"""Robustness study: the passive controller against the direct-force baseline (issue 3).

Both controllers run the same scenario under the same perturbations: sensor noise, one
sample of sensor delay, a slower transformer (2x lag), and a controller model that is off by
±20 % in the arm inertia, the fluid bulk modulus and the chamber volumes. Each run reports
stability (finite, bounded coordination and pressures) and passivity (57), both without an
allowance (c² = 0) and with the static-model-error allowance c² of
:func:`static_error_bound`. The lag conditions slow the plant's devices only: the controller's
lag compensation keeps the nominal device model, so they measure a model error.
"""

from __future__ import annotations

import dataclasses as dc
import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from .analysis import rms
from .config import ControllerParams, ModelErrorParams, RigConfig, ScenarioConfig
from .controller import DirectForceController, VirtualCoordinationController
from .setup_run import RunConfig, controller_model
from .simulator import simulate


def perturbed_model(rig: RigConfig, err: float, flow_err: float = 0.0) -> RigConfig:
    """The controller's model of ``rig``: inertia, β and volumes scaled by 1 ± err.

    ``flow_err`` scales the displacement-to-flow gains (cap area A_1 and motor displacement
    D_m) by 1 + flow_err: the velocity feed-forward of both controllers then over-delivers.
    The same as ``controller.model_error`` = {inertia: 1 + err, bulk_modulus: 1 − err,
    volumes: 1 + err, flow_gain: 1 + flow_err} (:func:`hpa_core.setup_run.controller_model`).
    """
    return controller_model(rig, ModelErrorParams(inertia=1 + err, bulk_modulus=1 - err,
                                                  volumes=1 + err, flow_gain=1 + flow_err))


def slow_devices(rig: RigConfig, factor: float) -> RigConfig:
    """The plant with the transformer lag and the valve period scaled by ``factor``."""
    return dc.replace(
        rig,
        transformer=dc.replace(rig.transformer, tau=rig.transformer.tau * factor),
        valve=dc.replace(rig.valve, omega_n=rig.valve.omega_n / factor),
    )


CONDITIONS = {
    "nominal": dict(noise=False, delay=0, lag=1.0, err=0.0),
    "stiff wall": dict(noise=True, delay=1, lag=1.0, err=0.0, wall=True),
    "noise": dict(noise=True, delay=0, lag=1.0, err=0.0),
    "noise+delay": dict(noise=True, delay=1, lag=1.0, err=0.0),
    "model +20%": dict(noise=True, delay=1, lag=1.0, err=0.2),
    "model -20%": dict(noise=True, delay=1, lag=1.0, err=-0.2),
    "flow gain +20%": dict(noise=True, delay=1, lag=1.0, err=0.0, flow_err=0.2),
    "flow gain -20%": dict(noise=True, delay=1, lag=1.0, err=0.0, flow_err=-0.2),
    "lag x1.5": dict(noise=True, delay=1, lag=1.5, err=0.0),
    "lag x2": dict(noise=True, delay=1, lag=2.0, err=0.0),
    "all, lag x1.5, model +20%": dict(noise=True, delay=1, lag=1.5, err=0.2),
    "all, lag x1.5, model -20%": dict(noise=True, delay=1, lag=1.5, err=-0.2),
}


def static_error_bound(plant: RigConfig, model: RigConfig, gravity_compensation: bool) -> float:
    """Energy [J] a static force-model error can release over the travel: Σ_i max|e_i| · range_i.

    At rest the controller commands the pressures its model says hold gravity (27)-(28); the
    real actuator then produces F_a,true ≠ G_true. The difference e(q) is a static force field
    that the mismatched machine carries; whatever energy the machine returns through it is
    bounded by this number, which therefore belongs to c² in (57) whenever the model is wrong.
    """
    if not gravity_compensation:
        return 0.0
    from .actuators import Actuators
    from .arm import Arm

    am, at = Arm(model.arm, model.motor), Arm(plant.arm, plant.motor)
    acm = Actuators.from_config(model.cylinder, model.motor, model.arm)
    act = Actuators.from_config(plant.cylinder, plant.motor, plant.arm)
    a = plant.arm
    e1 = e2 = 0.0
    for th in np.linspace(a.theta_min, a.theta_max, 25):
        for x in np.linspace(a.x_min, a.x_max, 25):
            Gm, Gt = am.G_f(th, x), at.G_f(th, x)
            P_d = acm.cylinder.pressure_for_torque(Gm[0], th)
            T = act.cylinder.J_A(th) * act.cylinder.force(P_d)
            F = act.motor.force(acm.motor.pressure_for_force(Gm[1]))
            e1, e2 = max(e1, abs(T - Gt[0])), max(e2, abs(F - Gt[1]))
    return e1 * (a.theta_max - a.theta_min) + e2 * (a.x_max - a.x_min)


@dataclass(frozen=True)
class Outcome:
    """One cell of the comparison."""

    controller: str
    condition: str
    stable: bool
    passive: bool
    passive_no_allowance: bool
    margin_min_J: float
    c2_J: float
    rms_force_error: tuple[float, float]
    rms_velocity: tuple[float, float]
    max_pressure_MPa: float


def _quiet(rig: RigConfig) -> RigConfig:
    return dc.replace(rig, sensors=rig.sensors.exact())


def run_condition(run: RunConfig, kind: str, condition: str, duration: float = 4.0) -> Outcome:
    """Simulate one controller under one named condition of :data:`CONDITIONS`."""
    c = CONDITIONS[condition]
    plant = run.rig if c["noise"] else _quiet(run.rig)
    plant = slow_devices(plant, c["lag"])
    model = perturbed_model(run.rig if c["noise"] else _quiet(run.rig), c["err"], c.get("flow_err", 0.0))
    sim = dc.replace(run.scenario.sim, sensor_delay=c["delay"])
    loop = run.loop
    if "rate" in c:  # slower sampling, same 0.25 ms plant substep
        sim = dc.replace(sim, substeps=int(round(sim.substeps * loop.rate / c["rate"])))
        loop = dc.replace(loop, rate=c["rate"])
    sc: ScenarioConfig = dc.replace(run.scenario, sim=sim)
    if c.get("wall"):
        # a stiff wall just beyond the start point: the operator's push brings the tip into it
        X0 = sc.initial.x * math.cos(sc.initial.theta)
        env = dc.replace(sc.environment, wall_enabled=True, wall_point=(X0 + 0.01, 0.0),
                         wall_normal=(-1.0, 0.0), wall_stiffness=2e5, wall_damping=50.0)
        sc = dc.replace(sc, environment=env)
    dt = loop.dt
    ctrl = (VirtualCoordinationController if kind == "passive" else DirectForceController)(
        run.controller, model, dt, compute_storage=False)
    res = simulate(plant, sc, loop, ctrl, duration=duration)
    m = port_metrics(res.t, res.data, plant, model, run.controller)
    d = res.data
    ferr = tuple(rms(d[f"ctrl_F_a_{i}"] - d[f"ctrl_F_a_d_{i}"]) for i in range(2))
    qd = np.column_stack([d["theta_dot"], d["x_dot"]])
    return Outcome(kind, condition, m["stable"], m["passive"], m["passive_no_allowance"],  # type: ignore[arg-type]
                   m["port_supply_min_J"], m["static_error_bound_J"], ferr,
                   (rms(qd[:, 0]), rms(qd[:, 1])), m["pressure_peak_Pa"] / 1e6)


SPEED_LIMIT = 1.0
"""|q̇| [rad/s, m/s] above which a run counts as run away (not stable)."""

PASSIVITY_SLACK_J = 0.05
"""[J] allowed for the sampled supply integral in the passivity checks."""


def port_metrics(t: np.ndarray, d: Mapping[str, np.ndarray], plant: RigConfig, model: RigConfig,
                 cp: ControllerParams) -> dict[str, float | bool]:
    """Stability and port passivity (57) of a run, for any controller.

    ``stable``: finite, max |q̇| < :data:`SPEED_LIMIT` and pressures below 98 % of the relief
    setting. ``port_supply_min_J``: min over t of S(t) = ∫₀ᵗ q̇ᵀ[(ρ+1)F_h + F_env] dτ with the
    true velocities and forces (the analysis summary's ``supply_min_J`` uses the controller's
    V_L). ``static_error_bound_J``: :func:`static_error_bound` of the controller's model.
    ``passive``: finite and S(t) > −(bound + :data:`PASSIVITY_SLACK_J`) throughout;
    ``passive_no_allowance``: the same with no static-error allowance (c² = 0).
    ``speed_max`` [rad/s or m/s], ``pressure_peak_Pa`` [Pa].
    """
    dt = float(t[1] - t[0]) if len(t) > 1 else 0.0
    rho = cp.rho
    qd = np.column_stack([d["theta_dot"], d["x_dot"]])
    Fh = np.column_stack([d["F_human_0"], d["F_human_1"]])
    Fe = np.column_stack([d["F_env_0"], d["F_env_1"]])
    supply = np.cumsum(np.sum(qd * ((rho + 1) * Fh + Fe), axis=1)) * dt
    finite = bool(np.all(np.isfinite(qd)) and np.all(np.isfinite(d["P_theta"])))
    Pmax = float(max(np.max(d["P_theta"]), np.max(d["P_m1"]), np.max(d["P_m2"])))
    # stable: no state ran away (stops not hammered, pressures below relief, speeds moderate)
    vmax = float(np.max(np.abs(qd))) if finite else math.inf
    stable = finite and vmax < SPEED_LIMIT and Pmax < 0.98 * plant.supply.P_relief
    # passive (57): the machine never gave back more than c²: zero storage at rest, plus the
    # static-model-error bound when the model is wrong; 0.05 J allows for the sampled integral
    c2 = static_error_bound(plant, model, cp.gravity_compensation)
    margin = float(np.min(supply)) if finite else -math.inf
    passive = finite and margin > -(c2 + PASSIVITY_SLACK_J)
    passive_strict = finite and margin > -PASSIVITY_SLACK_J  # c² = 0: no static-error allowance
    return {"stable": bool(stable), "passive": bool(passive), "passive_no_allowance": bool(passive_strict),
            "port_supply_min_J": margin, "static_error_bound_J": c2, "speed_max": vmax,
            "pressure_peak_Pa": Pmax}


def comparison_table(run: RunConfig, duration: float = 4.0) -> list[Outcome]:
    """Every controller under every condition."""
    return [run_condition(run, k, c, duration) for c in CONDITIONS for k in ("passive", "baseline")]


def to_markdown(rows: list[Outcome]) -> str:
    """The comparison as a markdown table."""
    out = ["| condition | controller | stable | passive, c² = 0 | passive with allowance c² | "
           "min ∫ q̇ᵀ[(ρ+1)F_h+F_env] [J] | c² [J] | "
           "RMS q̇ pitch, reach | RMS F_a − F_a,d | max pressure [MPa] |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        out.append(f"| {r.condition} | {r.controller} | {'yes' if r.stable else 'NO'} | "
                   f"{'yes' if r.passive_no_allowance else 'NO'} | "
                   f"{'yes' if r.passive else 'NO'} | {r.margin_min_J:.3g} | {r.c2_J:.3g} | "
                   f"{r.rms_velocity[0]:.3g}, {r.rms_velocity[1]:.3g} | "
                   f"{r.rms_force_error[0]:.3g}, {r.rms_force_error[1]:.3g} | {r.max_pressure_MPa:.3g} |")
    return "\n".join(out)


def main() -> None:  # pragma: no cover - documentation generator
    """Print the comparison table for the reference scenario (``python -m hpa_core.robustness``)."""
    from .setup_run import load_run

    print(to_markdown(comparison_table(load_run("amplify_sine"))))


if __name__ == "__main__":  # pragma: no cover
    main()
