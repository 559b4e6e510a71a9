"""Metrics of a closed-loop run: the paper's figures of merit (section 6) and passivity (57).

Works on a mapping of equal-length numpy arrays (a :class:`~hpa_core.simulator.SimResult`'s
``data``, or the same columns read back from a bag), so the offline simulator and the bag
report share one implementation.

Column names: plant states ``theta, x, theta_dot, x_dot``; true generalized forces
``F_human_0/1`` and ``F_env_0/1``; the controller's ``ctrl_*`` (see ControllerOutput.flat()).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from .arm import Arm, mtv2, quad2
from .config import ControllerParams, RigConfig
from .decomposition import decompose_f


def rms(v: np.ndarray) -> float:
    """Root mean square, NaN-free input expected."""
    v = np.asarray(v, dtype=float)
    return float(np.sqrt(np.mean(v * v))) if v.size else math.nan


def force_tracking(d: Mapping[str, np.ndarray], cp: ControllerParams, model: RigConfig
                   ) -> dict[str, float]:
    """RMS actuator-force errors [N·m, N].

    ``force_error_*``: F_a − F_a,d (the pressure loop renders the shape-control force);
    ``amplification_error_*``: F_a − (ρ F_human + G_comp), where G_comp = G(q) with gravity
    compensation and 0 without: the paper's torque/force tracking of ρ F_human (Figs. 6–7).
    """
    arm = Arm(model.arm, model.motor)
    out = {}
    G = np.array([arm.G_f(a, b) for a, b in zip(d["theta"], d["x"], strict=True)])
    for i in range(2):
        Fa = d[f"ctrl_F_a_{i}"]
        out[f"force_error_{i}"] = rms(Fa - d[f"ctrl_F_a_d_{i}"])
        G_comp = G[:, i] if cp.gravity_compensation else 0.0
        target = cp.rho * d[f"ctrl_F_human_{i}"] + G_comp
        out[f"amplification_error_{i}"] = rms(Fa - target)
        out[f"rho_F_human_rms_{i}"] = rms(cp.rho * d[f"ctrl_F_human_{i}"])
    return out


def coordination(d: Mapping[str, np.ndarray]) -> dict[str, float]:
    """RMS coordination error V_E = q̇ − q̇_v per DoF [rad/s, m/s]."""
    return {f"coordination_error_{i}": rms(d[f"ctrl_V_E_{i}"]) for i in range(2)}


def apparent_inertia(t: np.ndarray, d: Mapping[str, np.ndarray], skip: float = 0.5
                     ) -> dict[str, float]:
    """Inertia felt at the handle per DoF, identified by least squares.

    Fits q̈_i ≈ F_human,i / m_i + b_i q̇_i + f_i tanh(q̇_i / v_s) + c_i over the run (after
    ``skip`` seconds), with q̈ from central differences of the sampled velocities. Regressing
    q̈ on the force (not the reverse) keeps the estimate unbiased when sensor noise makes the
    machine jitter. The rendered tool (10) gives m_i = M_L,ii/(ρ+1) when gravity is compensated.
    """
    dt = float(t[1] - t[0])
    sel = t >= skip
    out = {}
    for i, (v, f) in enumerate((("theta_dot", "F_human_0"), ("x_dot", "F_human_1"))):
        qd = d[v]
        qdd = np.gradient(qd, dt)
        vs = 0.01 if i == 0 else 0.002  # rad/s, m/s: Coulomb regressor smoothing
        A = np.column_stack([d[f][sel], qd[sel], np.tanh(qd[sel] / vs), np.ones(sel.sum())])
        coef, *_ = np.linalg.lstsq(A, qdd[sel], rcond=None)
        out[f"apparent_inertia_{i}"] = float(1.0 / coef[0]) if coef[0] != 0 else math.inf
    return out


def storage_and_supply(t: np.ndarray, d: Mapping[str, np.ndarray], cp: ControllerParams,
                       model: RigConfig) -> dict[str, np.ndarray]:
    """Total storage W_total (56), the supply integral of (57), and the passivity margins.

    Returns arrays (N,):

    - ``supply``: S(t) = ∫₀ᵗ V_Lᵀ[(ρ+1) F_human + F_env] dτ [J] (true forces, the
      controller's V_L; rectangle rule at the samples);
    - ``W_total``: W (30) incl. the adaptation term with F̃_E1 = F̂_E1 − φᵀF_env, plus
      ½V_LᵀM_L V_L, the flywheel ½M_F q̇_F² and U_oa when logged (``guide_*``), plus
      V_G − min V_G over the travel without gravity compensation (so W_total ≥ 0 and
      c² = W_total(0) bounds what the machine can return) [J];
    - ``margin``: S(t) + c² with c² = W_total(0): (57) requires margin ≥ 0;
    - ``dissipation``: S(t) − (W_total(t) − W_total(0)): the energy the closed loop
      dissipated, ≥ 0 up to discretisation for a passive loop.
    """
    arm = Arm(model.arm, model.motor)
    Mv = cp.M_v
    n = len(t)
    dt = float(t[1] - t[0]) if n > 1 else 0.0
    VL = np.column_stack([d["ctrl_V_L_0"], d["ctrl_V_L_1"]])
    Fh = np.column_stack([d["F_human_0"], d["F_human_1"]])
    Fe = np.column_stack([d["F_env_0"], d["F_env_1"]])
    power = np.sum(VL * ((cp.rho + 1.0) * Fh + Fe), axis=1)
    supply = np.concatenate([[0.0], np.cumsum(power[:-1]) * dt])
    W_total = np.zeros(n)
    th, x = d["theta"], d["x"]
    a = model.arm
    V_G_min = min(arm.V_G_f(float(p), float(r)) for p in np.linspace(a.theta_min, a.theta_max, 21)
                  for r in np.linspace(a.x_min, a.x_max, 21))
    zero = (0.0, 0.0, 0.0, 0.0)
    for k in range(n):
        # M_L and φ as the controller forms them (16)-(18); F_E1 = φᵀ F_env (22)
        dec = decompose_f(arm.M_f(float(th[k]), float(x[k])), zero, zero, Mv)
        FE1 = mtv2(dec.phi, (float(Fe[k, 0]), float(Fe[k, 1])))
        Ft = (d["ctrl_F_E1_hat_0"][k] - FE1[0], d["ctrl_F_E1_hat_1"][k] - FE1[1])
        kin = 0.5 * quad2(dec.M_L, (float(VL[k, 0]), float(VL[k, 1])))
        W_total[k] = (d["ctrl_W"][k] + (Ft[0] ** 2 + Ft[1] ** 2) / (2.0 * cp.sigma) + kin)
        if not cp.gravity_compensation:
            W_total[k] += arm.V_G_f(float(th[k]), float(x[k])) - V_G_min
    if "guide_flywheel_energy" in d:
        W_total = W_total + d["guide_flywheel_energy"]
    if "guide_U_oa" in d:
        W_total = W_total + d["guide_U_oa"]
    c2 = float(W_total[0])
    return {
        "supply": supply,
        "W_total": W_total,
        "margin": supply + c2,
        "dissipation": supply - (W_total - c2),
        "c2": np.full(n, c2),
    }


def guidance_metrics(t: np.ndarray, d: Mapping[str, np.ndarray],
                     circle: tuple[float, float, float] | None = None,
                     settle: float | None = None) -> dict[str, float]:
    """PVFC and obstacle figures (Figs. 8–10): velocity errors against β V̄, path and clearance.

    ``pvfc_velocity_error_{0,1,F}``: RMS of V_L − β V and q̇_F − β V_F [rad/s, m/s, rad/s];
    ``radial_error_{rms,max}``: | |tip − c| − R | after ``settle`` seconds (default 5 s, or
    half the run when it is shorter) when a circle is given [m];
    ``min_obstacle_clearance``: smallest clearance to any obstacle boundary [m].
    Needs the ``guide_*`` columns (GuidanceOutput.flat()) and ``ctrl_V_L_*``.
    """
    out: dict[str, float] = {}
    if "guide_beta_track" not in d:
        return out
    b = d["guide_beta_track"]
    for i in range(2):
        out[f"pvfc_velocity_error_{i}"] = rms(d[f"ctrl_V_L_{i}"] - b * d[f"guide_V_{i}"])
    out["pvfc_velocity_error_F"] = rms(d["guide_qd_F"] - b * d["guide_V_F"])
    if circle is not None:
        cx, cy, R = circle
        X, Y = d["x"] * np.cos(d["theta"]), d["x"] * np.sin(d["theta"])
        if settle is None:
            settle = min(5.0, 0.5 * float(t[-1] - t[0]))
        sel = t >= t[0] + settle
        e = np.abs(np.hypot(X[sel] - cx, Y[sel] - cy) - R)
        out["radial_error_rms"] = rms(e)
        out["radial_error_max"] = float(np.max(e))
    if "guide_clearance" in d:
        c = d["guide_clearance"]
        out["min_obstacle_clearance"] = float(np.min(c)) if np.all(np.isfinite(c)) else math.inf
    return out


def summary(t: np.ndarray, d: Mapping[str, np.ndarray], cp: ControllerParams, model: RigConfig
            ) -> dict[str, float]:
    """All scalar figures of a run with the passive controller (JSON-friendly)."""
    out: dict[str, float] = {"duration_s": float(t[-1] - t[0]) if len(t) > 1 else 0.0}
    out.update(coordination(d))
    out.update(force_tracking(d, cp, model))
    out.update(apparent_inertia(t, d))
    arm = Arm(model.arm, model.motor)
    th_mean, x_mean = float(np.mean(d["theta"])), float(np.mean(d["x"]))
    m11, _, _, m22 = arm.M_f(th_mean, x_mean)
    out["expected_apparent_inertia_0"] = (m11 + cp.M_v[0]) / (cp.rho + 1.0)
    out["expected_apparent_inertia_1"] = (m22 + cp.M_v[3]) / (cp.rho + 1.0)
    ps = storage_and_supply(t, d, cp, model)
    out["passivity_margin_min_J"] = float(np.min(ps["margin"]))
    out["c2_J"] = float(ps["c2"][0])
    out["dissipation_min_J"] = float(np.min(ps["dissipation"]))
    out["human_energy_J"] = float(np.sum(d["F_human_0"] * d["theta_dot"] + d["F_human_1"] * d["x_dot"])
                                  * (t[1] - t[0]))
    out["max_abs_V_E_end_0"] = float(np.max(np.abs(d["ctrl_V_E_0"][-len(t) // 10:])))
    out["max_abs_V_E_end_1"] = float(np.max(np.abs(d["ctrl_V_E_1"][-len(t) // 10:])))
    out["pressure_max_Pa"] = float(max(np.max(d["P_theta"]), np.max(d["P_m1"]), np.max(d["P_m2"])))
    out["pressure_min_Pa"] = float(min(np.min(d["P_theta"]), np.min(d["P_m1"]), np.min(d["P_m2"])))
    return out
