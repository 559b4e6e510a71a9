"""Figures laid out like the paper's Figs. 6–10, from a mapping of time-series columns.

Shared by ``hpa-sim --plot`` and the bag report. Each function writes one PNG and returns its
path. Columns are those of :class:`~hpa_core.simulator.SimResult` (``theta``, ``ctrl_F_a_0``,
``guide_*`` ...); figures whose columns are missing are skipped by :func:`all_figures`.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np
from hpa_core.analysis import storage_and_supply
from hpa_core.arm import Arm
from hpa_core.config import ControllerParams, RigConfig


def pyplot():
    """matplotlib.pyplot on the non-interactive Agg backend (no display needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save(fig, path: Path) -> Path:
    """Lay out, write as PNG (110 dpi) and close a figure; returns ``path``."""
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    pyplot().close(fig)
    return path


def coordination_figure(t: np.ndarray, d: Mapping[str, np.ndarray], cp: ControllerParams,
                        model: RigConfig, path: Path) -> Path:
    """Figs. 6–7 analog: per DoF, force tracking (top) and velocity coordination (bottom)."""
    plt = pyplot()
    arm = Arm(model.arm, model.motor)
    G = np.array([arm.G_f(a, b) for a, b in zip(d["theta"], d["x"], strict=True)])
    fig, ax = plt.subplots(2, 2, figsize=(11, 6.5), sharex=True)
    names = (("Pitch θ", "N·m", "rad/s", "theta_dot"), ("Reach x", "N", "m/s", "x_dot"))
    for i, (title, fu, vu, vel) in enumerate(names):
        desired = cp.rho * d[f"ctrl_F_human_{i}"] + (G[:, i] if cp.gravity_compensation else 0.0)
        ax[0, i].plot(t, d[f"ctrl_F_a_{i}"], label="actual F_a", lw=1.2)
        label = "desired ρF_human" + (" + G" if cp.gravity_compensation else "")
        ax[0, i].plot(t, desired, "--", label=label, lw=1.2)
        ax[0, i].set_title(f"{title}: force tracking (ρ = {cp.rho:g})")
        ax[0, i].set_ylabel(f"[{fu}]")
        ax[0, i].legend(loc="best", fontsize=8)
        ax[1, i].plot(t, d[vel], label="actual q̇", lw=1.2)
        ax[1, i].plot(t, d[f"ctrl_qd_v_{i}"], "--", label="virtual q̇_v", lw=1.2)
        ax[1, i].set_title(f"{title}: coordination")
        ax[1, i].set_ylabel(f"[{vu}]")
        ax[1, i].set_xlabel("time [s]")
        ax[1, i].legend(loc="best", fontsize=8)
        for a in ax[:, i]:
            a.grid(alpha=0.3)
    return save(fig, path)


def passivity_figure(t: np.ndarray, d: Mapping[str, np.ndarray], cp: ControllerParams,
                     model: RigConfig, path: Path) -> Path:
    """Passivity (57) over time: supply integral, −c², storage W_total (56)."""
    plt = pyplot()
    ps = storage_and_supply(t, d, cp, model)
    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(t, ps["supply"], label="∫ V_Lᵀ[(ρ+1)F_h + F_env] dt")
    ax.plot(t, ps["W_total"] - ps["c2"], label="W_total(t) − W_total(0)")
    ax.plot(t, -ps["c2"], "k--", label="−c² (must stay below the supply)")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("energy [J]")
    ax.set_title("Energetic passivity (57)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return save(fig, path)


def tip_path_figure(t: np.ndarray, d: Mapping[str, np.ndarray], path: Path,
                    circle: tuple[float, float, float] | None = None,
                    obstacles: list[tuple[float, float, float]] = (),
                    title: str = "Tip path") -> Path:
    """Figs. 8 and 10 analog: the tip path in Cartesian coordinates with the guide and obstacles."""
    plt = pyplot()
    X = d["x"] * np.cos(d["theta"])
    Y = d["x"] * np.sin(d["theta"])
    # figure shaped like the drawn region (tip path, circle, obstacles) at equal axis scales
    xs, ys = [X.min(), X.max()], [Y.min(), Y.max()]
    for cx, cy, R in ([circle] if circle is not None else []) + list(obstacles):
        xs += [cx - R, cx + R]
        ys += [cy - R, cy + R]
    ratio = (max(ys) - min(ys) + 0.02) / (max(xs) - min(xs) + 0.02)
    fig, ax = plt.subplots(figsize=(7, min(max(7 * ratio, 3.2), 9) + 0.6))
    ax.plot(X, Y, lw=1.2, label="HPA tip")
    ax.plot(X[0], Y[0], "go", label="start")
    ax.plot(X[-1], Y[-1], "ks", ms=5, label="end")
    s = np.linspace(0, 2 * np.pi, 200)
    if circle is not None:
        cx, cy, R = circle
        ax.plot(cx + R * np.cos(s), cy + R * np.sin(s), "k--", label="desired circle")
    for k, (ox, oy, r) in enumerate(obstacles):
        ax.fill(ox + r * np.cos(s), oy + r * np.sin(s), color="r", alpha=0.3,
                label="obstacle" if k == 0 else None)
    ax.set_aspect("equal")
    ax.set_xlabel("X [m]")
    ax.set_ylabel("Y [m]")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return save(fig, path)


def pvfc_velocity_figure(t: np.ndarray, d: Mapping[str, np.ndarray], path: Path) -> Path:
    """Fig. 9 analog: actual velocity against the scaled desired velocity β V̄, per coordinate."""
    plt = pyplot()
    fig, ax = plt.subplots(3, 1, figsize=(9, 7), sharex=True)
    beta = d.get("guide_beta_track", np.ones_like(t))
    rows = (("Pitch [rad/s]", "ctrl_V_L_0", "guide_V_0"), ("Reach [m/s]", "ctrl_V_L_1", "guide_V_1"),
            ("Flywheel [rad/s]", "guide_qd_F", "guide_V_F"))
    for a, (label, act, des) in zip(ax, rows, strict=True):
        if act in d:
            a.plot(t, d[act], label="actual", lw=1.2)
        if des in d:
            a.plot(t, beta * d[des], "--", label="β V̄", lw=1.2)
        a.set_ylabel(label)
        a.grid(alpha=0.3)
        a.legend(fontsize=8)
    ax[-1].set_xlabel("time [s]")
    ax[0].set_title("PVFC: actual vs scaled desired velocity")
    return save(fig, path)


def all_figures(t: np.ndarray, d: Mapping[str, np.ndarray], cp: ControllerParams, model: RigConfig,
                outdir: Path, circle: tuple[float, float, float] | None = None,
                obstacles: list[tuple[float, float, float]] = (), prefix: str = "") -> list[Path]:
    """Every figure the columns allow, written to ``outdir`` as ``<prefix><figure>.png``.

    Parameters
    ----------
    t, d
        Sample times [s] and the run's columns.
    cp, model
        Controller gains and the controller's rig model (for W and the rendered dynamics).
    outdir : Path
        Folder, created if missing.
    circle, obstacles
        Guidance geometry to draw on the tip path, if any.
    prefix : str
        Put before every file name (``hpa-sim`` uses ``"<scenario>_"`` so that scenarios
        written to one folder do not overwrite each other).

    Returns
    -------
    list of Path
        The files written.

    """
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    out = []
    if "ctrl_F_a_0" in d and "ctrl_qd_v_0" in d:
        out.append(coordination_figure(t, d, cp, model, outdir / f"{prefix}fig6_7_coordination.png"))
    if "ctrl_W" in d and "F_env_0" in d:
        out.append(passivity_figure(t, d, cp, model, outdir / f"{prefix}passivity.png"))
    if "guide_F_guide_0" in d or circle is not None or obstacles:
        out.append(tip_path_figure(t, d, outdir / f"{prefix}fig8_10_tip_path.png", circle,
                                   obstacles, "Guidance: tip path"))
        out.append(pvfc_velocity_figure(t, d, outdir / f"{prefix}fig9_pvfc_velocity.png"))
    else:
        out.append(tip_path_figure(t, d, outdir / f"{prefix}tip_path.png"))
    return out
