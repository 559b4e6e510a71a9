"""The scalar summary of one closed-loop run: what ``hpa-sim --json`` prints.

One function builds it, so every tool that reports a run (``hpa-sim``, the ``hpa-sweep``
table) carries the same metrics. Every key is declared in :mod:`hpa_core.metrics` (units,
meaning, inputs); an entry there with a ``compute`` function appears here by itself.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .analysis import guidance_metrics, summary
from .metrics import evaluate
from .plant import STATE_NAMES
from .robustness import port_metrics
from .setup_run import RunConfig, controller_model
from .simulator import SimResult


def guidance_geometry(run: RunConfig) -> tuple[tuple[float, float, float] | None,
                                               list[tuple[float, float, float]]]:
    """(circle centre X, Y and R, or None; obstacles as X, Y, radius) of a run with guidance."""
    g = run.guidance
    if not run.loop.guidance or g is None:
        return None, []
    circle = (*g.circle.centre, g.circle.radius) if g.enabled_pvfc and g.field == "circle" else None
    obstacles = [tuple(o[:3]) for o in g.obstacle_rows()] if g.enabled_obstacles else []
    return circle, obstacles


def is_finite(res: SimResult) -> bool:
    """True when every plant state and flow command stayed finite."""
    return all(bool(np.all(np.isfinite(res.data[k]))) for k in (*STATE_NAMES, "Q_theta_cmd", "Q_x_cmd"))


def run_summary(run: RunConfig, res: SimResult, kind: str) -> dict[str, object]:
    """Every scalar figure of a finished run (NaN where not defined; ``json_safe`` for JSON).

    Parameters
    ----------
    run : RunConfig
        The validated configuration the run was built from.
    res : SimResult
        The run.
    kind : str
        The controller that closed the loop (``passive``, ``baseline`` or ``none``).

    Returns
    -------
    dict
        ``scenario``, ``controller``, ``samples``, ``finite``; for a closed loop the figures
        of :func:`hpa_core.analysis.summary` (computed with the controller's model of the rig)
        and the stability and port-passivity figures of :func:`hpa_core.robustness.port_metrics`;
        the guidance figures when guidance ran; the table entries of :mod:`hpa_core.metrics`
        that carry their own ``compute``. Figures that need a finite run are left out of a
        run that diverged.

    """
    out: dict[str, Any] = {"scenario": run.scenario.name, "controller": kind, "samples": len(res.t)}
    finite = is_finite(res)
    model = controller_model(run.rig, run.controller.model_error)
    if kind in ("passive", "baseline") and len(res.t) > 1:
        if finite:
            out.update(summary(res.t, res.data, run.controller, model, kind))
        out.update(port_metrics(res.t, res.data, run.rig, model, run.controller))
    if finite and len(res.t) > 1:
        circle, _ = guidance_geometry(run)
        out.update(guidance_metrics(res.t, res.data, circle))
        out.update(evaluate(res.t, res.data, run.controller, model, kind, "sim"))
    out["finite"] = bool(finite)
    warnings = run_warnings(out, run)
    if warnings:
        out["warnings"] = warnings
    return out


def run_warnings(out: dict[str, Any], run: RunConfig) -> list[str]:
    """WARN lines of a run summary: a load beyond the rating.

    The controller node's /diagnostics raises the projection-bound WARN likewise.
    """
    w: list[str] = []
    rated = run.rig.arm.rated_payload
    f = out.get("F_E1_beyond_rating_fraction")
    if isinstance(f, float) and f > 0.0:
        w.append(f"WARN: F_E1_hat beyond the rated payload's share ({rated:g} kg, "
                 f"arm.rated_payload) on {100.0 * f:.1f} % of samples: the load exceeds the rating")
    f = out.get("F_E1_at_bound_fraction")
    if isinstance(f, float) and f > 0.0:
        w.append(f"WARN: F_E1_hat at its projection bound on {100.0 * f:.1f} % of samples: "
                 "V_E cannot converge (the virtual coordinate drifts)")
    return w
