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
    Without an operator force (or fewer than 10 samples after ``skip``) the inertia is not
    identifiable: the value is NaN and ``apparent_inertia_{i}_reason`` says why.
    """
    dt = float(t[1] - t[0]) if len(t) > 1 else 0.0
    sel = t >= skip
    out: dict[str, float | str] = {}
    for i, (v, f) in enumerate((("theta_dot", "F_human_0"), ("x_dot", "F_human_1"))):
        key = f"apparent_inertia_{i}"
        if sel.sum() < 10 or dt <= 0.0:
            out[key], out[key + "_reason"] = math.nan, f"fewer than 10 samples after {skip} s"
            continue
        if not np.any(np.abs(d[f][sel]) > 1e-6):
            out[key], out[key + "_reason"] = math.nan, "no operator force: not identifiable"
            continue
        qd = d[v]
        qdd = np.gradient(qd, dt)
        vs = 0.01 if i == 0 else 0.002  # rad/s, m/s: Coulomb regressor smoothing
        A = np.column_stack([d[f][sel], qd[sel], np.tanh(qd[sel] / vs), np.ones(sel.sum())])
        coef, *_ = np.linalg.lstsq(A, qdd[sel], rcond=None)
        if coef[0] > 0.0 and math.isfinite(coef[0]):
            out[key] = float(1.0 / coef[0])
        else:
            out[key], out[key + "_reason"] = math.nan, "the force does not accelerate the handle"
    return out


def gains(t: np.ndarray, d: Mapping[str, np.ndarray], cp: ControllerParams, model: RigConfig,
          virtual: bool = True) -> dict[str, float | str]:
    """Amplification figures per DoF: what the actuators and the virtual inertia render.

    By (11), F_a − G_comp = ρ F_human − M_v q̈_v + w' (+ F_guide), so the actuator force alone
    equals ρ F_human only when the virtual inertia is not accelerated:

    - ``rendered_gain_{i}``: least-squares gain of (F_a − G_comp + M_v q̈_v)_i on F_human,i
      (q̈_v by central differences of the virtual velocity): ρ when the controller renders
      (11); only with a virtual inertia (``virtual``);
    - ``raw_force_ratio_{i}``: least-squares gain of (F_a − G_comp)_i on F_human,i, the raw
      actuator-to-human force ratio, below ρ by the virtual inertia's share;
    - ``rendered_gain_unclipped_{i}``: ``rendered_gain_{i}`` over the samples on which the
      virtual-speed clip was inactive on that axis (and on both neighbours of the central
      difference), when the controller logs ``qd_v_clipped``.

    G_comp = G(q) with gravity compensation, else 0; F_human is the ``F_human_*`` column (the
    true force in simulation). NaN with a ``*_reason`` when there is no operator force.
    """
    arm = Arm(model.arm, model.motor)
    G = np.array([arm.G_f(a, b) for a, b in zip(d["theta"], d["x"], strict=True)])
    out: dict[str, float | str] = {}
    dt = float(t[1] - t[0]) if len(t) > 2 else 0.0
    acc = None
    if virtual and dt > 0.0 and "ctrl_qd_v_0" in d:
        qdd_v = np.column_stack([np.gradient(d["ctrl_qd_v_0"], dt), np.gradient(d["ctrl_qd_v_1"], dt)])
        Mv = np.array(cp.M_v).reshape(2, 2)
        acc = qdd_v @ Mv.T
    for i in range(2):
        Fh = d[f"F_human_{i}"]
        Fa = d[f"ctrl_F_a_{i}"] - (G[:, i] if cp.gravity_compensation else 0.0)
        den = float(np.sum(Fh * Fh))
        keys = [f"raw_force_ratio_{i}"] + ([f"rendered_gain_{i}"] if acc is not None else [])
        if not den > 0.0:
            for k in keys:
                out[k], out[k + "_reason"] = math.nan, "no operator force"
            continue
        out[f"raw_force_ratio_{i}"] = float(np.sum(Fa * Fh) / den)
        if acc is not None:
            out[f"rendered_gain_{i}"] = float(np.sum((Fa + acc[:, i]) * Fh) / den)
            if f"ctrl_qd_v_clipped_{i}" in d:
                c = d[f"ctrl_qd_v_clipped_{i}"] > 0.5
                free = ~(c | np.roll(c, 1) | np.roll(c, -1))
                den_f = float(np.sum(Fh[free] ** 2))
                out[f"rendered_gain_unclipped_{i}"] = (
                    float(np.sum((Fa + acc[:, i])[free] * Fh[free]) / den_f) if den_f > 0.0
                    else math.nan)
    return out


def rating_metrics(d: Mapping[str, np.ndarray], cp: ControllerParams, model: RigConfig
                   ) -> dict[str, float]:
    """How far the adapted load F̂_E1 went beyond what the rated payload explains.

    ``F_E1_beyond_rating_fraction``: fraction of samples on which |F̂_E1,i| (the adaptive
    state, without the friction feed-forward) exceeds the rated payload's share, the
    projection bound divided by ``F_E1_margin`` (:func:`hpa_core.controller.F_E1_bound`): a
    payload heavier than ``arm.rated_payload`` that the margin still lets the estimate follow.
    """
    from .controller import F_E1_bound

    b = F_E1_bound(cp, model)
    r = (b[0] / cp.F_E1_margin, b[1] / cp.F_E1_margin)
    beyond = np.zeros(len(d["ctrl_F_E1_hat_0"]), dtype=bool)
    for i in range(2):
        est = d[f"ctrl_F_E1_hat_{i}"] - d.get(f"ctrl_F_E1_ff_{i}", 0.0)
        beyond |= np.abs(est) > r[i]
    return {"F_E1_beyond_rating_fraction": float(np.mean(beyond))}


def supply_without_allowance(d: Mapping[str, np.ndarray], cp: ControllerParams, dt: float
                             ) -> np.ndarray:
    """S(t) = ∫₀ᵗ V_Lᵀ[(ρ+1) F_human + F_env] dτ [J] (rectangle rule), no allowance c².

    (57) with c² = 0: min S ≥ 0 says the machine never returned energy at all. V_L is the
    controller's (the measured q̇ for the baseline).
    """
    VL = np.column_stack([d["ctrl_V_L_0"], d["ctrl_V_L_1"]])
    Fh = np.column_stack([d["F_human_0"], d["F_human_1"]])
    Fe = np.column_stack([d["F_env_0"], d["F_env_1"]])
    power = np.sum(VL * ((cp.rho + 1.0) * Fh + Fe), axis=1)
    return np.concatenate([[0.0], np.cumsum(power[:-1]) * dt])


def json_safe(m: Mapping[str, object]) -> dict[str, object]:
    """A copy of ``m`` without NaN/Infinity, for JSON.

    Each non-finite float becomes None with a ``<key>_reason`` (kept when present, else
    "not finite").
    """
    out: dict[str, object] = {}
    for k, v in m.items():
        if isinstance(v, (bool, np.bool_)):
            out[k] = bool(v)
        elif isinstance(v, (float, np.floating)) and not math.isfinite(float(v)):
            out[k] = None
            out.setdefault(k + "_reason", m.get(k + "_reason", "not finite"))
        elif isinstance(v, np.floating):
            out[k] = float(v)
        elif isinstance(v, np.integer):
            out[k] = int(v)
        elif isinstance(v, Mapping):
            out[k] = json_safe(v)
        elif isinstance(v, (list, tuple)):
            out[k] = [None if isinstance(x, float) and not math.isfinite(x) else x for x in v]
        else:
            out[k] = v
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
    Fe = np.column_stack([d["F_env_0"], d["F_env_1"]])
    supply = supply_without_allowance(d, cp, dt)
    W_total = np.zeros(n)
    th, x = d["theta"], d["x"]
    a = model.arm
    V_G_min = min(arm.V_G_f(float(p), float(r)) for p in np.linspace(a.theta_min, a.theta_max, 21)
                  for r in np.linspace(a.x_min, a.x_max, 21))
    zero = (0.0, 0.0, 0.0, 0.0)
    # the adaptive state of (29): the estimate used in (24) minus the friction feed-forward
    FE1_hat = np.column_stack([d["ctrl_F_E1_hat_0"] - d.get("ctrl_F_E1_ff_0", 0.0),
                               d["ctrl_F_E1_hat_1"] - d.get("ctrl_F_E1_ff_1", 0.0)])
    for k in range(n):
        # M_L and φ as the controller forms them (16)-(18); F_E1 = φᵀ F_env (22)
        dec = decompose_f(arm.M_f(float(th[k]), float(x[k])), zero, zero, Mv)
        FE1 = mtv2(dec.phi, (float(Fe[k, 0]), float(Fe[k, 1])))
        Ft = (FE1_hat[k, 0] - FE1[0], FE1_hat[k, 1] - FE1[1])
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


def passivity_figures(t: np.ndarray, ps: Mapping[str, np.ndarray]) -> dict[str, float | bool]:
    """The scalar figures of (57) with the allowance c², from :func:`storage_and_supply`.

    ``passivity_margin_min_J`` (min of S(t) + c² [J]), its time ``passivity_margin_min_t_s``
    [s], ``passivity_margin_final_J`` (S(T) + c² [J]), ``passivity_holds`` (the minimum is
    ≥ 0), ``c2_J`` (c² = W_total(0) [J]) and ``dissipation_min_J`` (min of S − ΔW_total [J]).
    The one place these are computed: ``hpa-sim`` and ``hpa-report`` both call it.
    """
    margin = ps["margin"]
    k = int(np.argmin(margin))
    return {"passivity_margin_min_J": float(margin[k]),
            "passivity_margin_min_t_s": float(t[k]),
            "passivity_margin_final_J": float(margin[-1]),
            "passivity_holds": bool(margin[k] >= 0.0),
            "c2_J": float(ps["c2"][0]),
            "dissipation_min_J": float(np.min(ps["dissipation"]))}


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


def summary(t: np.ndarray, d: Mapping[str, np.ndarray], cp: ControllerParams, model: RigConfig,
            kind: str = "passive") -> dict[str, float | str]:
    """All scalar figures of a run (NaN where not defined; :func:`json_safe` before JSON).

    Every controller: force tracking, raw force ratio, apparent inertia, passivity without
    allowance (``supply_min_J``: min of (57)'s S(t), c² = 0), energy and pressures. With the
    passive controller (``kind``) also: coordination error, rendered gain, (57) with the
    allowance c² = W_total(0) (``passivity_margin_min_J``), dissipation, F̂_E1 saturation.
    """
    out: dict[str, float | str] = {"duration_s": float(t[-1] - t[0]) if len(t) > 1 else 0.0}
    passive = kind == "passive"
    dt = float(t[1] - t[0]) if len(t) > 1 else 0.0
    if passive:
        out.update(coordination(d))
    out.update(force_tracking(d, cp, model))
    out.update(gains(t, d, cp, model, virtual=passive))
    out.update(apparent_inertia(t, d))
    arm = Arm(model.arm, model.motor)
    th_mean, x_mean = float(np.mean(d["theta"])), float(np.mean(d["x"]))
    m11, _, _, m22 = arm.M_f(th_mean, x_mean)
    Mv = cp.M_v if passive else (0.0, 0.0, 0.0, 0.0)
    out["expected_apparent_inertia_0"] = (m11 + Mv[0]) / (cp.rho + 1.0)
    out["expected_apparent_inertia_1"] = (m22 + Mv[3]) / (cp.rho + 1.0)
    S = supply_without_allowance(d, cp, dt)
    out["supply_min_J"] = float(np.min(S)) if np.all(np.isfinite(S)) else math.nan
    if passive:
        out.update(passivity_figures(t, storage_and_supply(t, d, cp, model)))
        out["max_abs_V_E_end_0"] = float(np.max(np.abs(d["ctrl_V_E_0"][-len(t) // 10:])))
        out["max_abs_V_E_end_1"] = float(np.max(np.abs(d["ctrl_V_E_1"][-len(t) // 10:])))
        # convergence of V_E over the last second: its mean (the noise of the measured q̇
        # averages out) and RMS (at the velocity-sensor noise when converged)
        last = t >= t[-1] - 1.0
        for i in range(2):
            ve = d[f"ctrl_V_E_{i}"][last]
            out[f"V_E_mean_last_s_{i}"] = float(np.mean(ve))
            out[f"V_E_rms_last_s_{i}"] = rms(ve)
        out.update(rating_metrics(d, cp, model))
        if "ctrl_qd_v_clipped_0" in d:
            for i in range(2):
                out[f"virtual_speed_clip_fraction_{i}"] = float(np.mean(d[f"ctrl_qd_v_clipped_{i}"] > 0.5))
        if "ctrl_F_E1_at_bound_0" in d:
            at = np.maximum(d["ctrl_F_E1_at_bound_0"], d["ctrl_F_E1_at_bound_1"])
            out["F_E1_at_bound_fraction"] = float(np.mean(at > 0.5))
    if passive and "ctrl_layer_activity" in d:
        # the passivity layer (hpa_core.passivity_layer): its work, activity and observed energy
        # (off: 0 work, never active, no observed energy: NaN, null in the JSON)
        out["layer_dissipated_J"] = float(d["ctrl_layer_dissipated"][-1])
        out["layer_active_fraction"] = float(np.mean(d["ctrl_layer_activity"] > 0.0))
        out["layer_activity_mean"] = float(np.mean(d["ctrl_layer_activity"]))
        on = np.isfinite(d["ctrl_layer_energy"])
        out["layer_energy_min_J"] = float(np.min(d["ctrl_layer_energy"][on])) if on.any() else math.nan
    human = d["F_human_0"] * d["theta_dot"] + d["F_human_1"] * d["x_dot"]  # the person's power [W]
    out["human_energy_J"] = float(np.sum(human) * dt)
    # the most the machine has handed the person at any time (rectangle rule, as S(t)): with
    # the rig's velocities, not the controller's V_L, so a delayed loop cannot hide it
    out["human_energy_min_J"] = float(min(0.0, np.min(np.cumsum(human[:-1]) * dt))
                                      if len(human) > 1 else 0.0)
    out["pressure_max_Pa"] = float(max(np.max(d["P_theta"]), np.max(d["P_m1"]), np.max(d["P_m2"])))
    out["pressure_min_Pa"] = float(min(np.min(d["P_theta"]), np.min(d["P_m1"]), np.min(d["P_m2"])))
    return out
