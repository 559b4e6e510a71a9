"""``hpa-report``: turn a bag of the HPA suite into the paper's metrics, figures and a summary.

::

    hpa-report BAG [-o OUTDIR] [--json] [--scenario NAME] [--params-file FILE]... [-p N:=V]...

Reads the bag into columns (:mod:`hpa_analysis.columns`), resolves the run's configuration
(:mod:`hpa_analysis.runconfig`: the parameters recorded in the bag by default), computes the
metrics with :mod:`hpa_core.analysis` (plus the guidance, obstacle and amplification figures
below), draws the figures with :mod:`hpa_tools.plots` and writes ``OUTDIR/report.md``,
``OUTDIR/metrics.json`` and the PNGs. ``--json`` prints the metrics as one JSON object
(keys documented in docs/report.md; NaN and infinities become ``null``).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from hpa_bag.reader import BagReader
from hpa_bag_tools.cli import bad_numbers, one_line
from hpa_core.analysis import json_safe
from hpa_core.wire import (
    CONTROLLER_AGE_KEYS,
    CONTROLLER_LOOP_STATUS,
    PLANT_LOOP_STATUS,
    RIG_AGE_KEYS,
)

from hpa_core import metrics as metric_table

from .columns import BagColumns, bag_columns
from .runconfig import ResolvedRun, add_config_arguments, detect_mode, resolve

__all__ = ["compute_metrics", "make_figures", "write_markdown", "main", "UNITS", "verdict",
           "loop_delay"]

#: unit and meaning of each metric (report.md table): read from the one table,
#: :mod:`hpa_core.metrics` (docs/metrics.md)
UNITS: dict[str, tuple[str, str]] = metric_table.units("report")


def verdict(m: Mapping[str, Any]) -> dict[str, Any]:
    """The report's opening verdict: passive or not, the worst margin and when, the layer.

    ``verdict_passive``: (57) holds with its allowance c² (``passivity_holds``); without a storage
    function (baseline) the supply without allowance must stay ≥ 0. None when neither is known.
    """
    holds = m.get("passivity_holds")
    if holds is None and isinstance(m.get("supply_min_J"), float) and math.isfinite(m["supply_min_J"]):
        holds = bool(m["supply_min_J"] >= 0.0)
    parts = []
    if "passivity_margin_min_J" in m:
        parts.append(f"worst margin S + c² {_fmt(m['passivity_margin_min_J'])} J at "
                     f"t = {_fmt(m.get('passivity_margin_min_t_s'))} s")
    if "supply_min_J" in m:
        parts.append(f"min S without allowance {_fmt(m['supply_min_J'])} J")
    h = m.get("human_energy_min_J")
    if isinstance(h, float) and math.isfinite(h):
        # with the rig's q̇: under delay (57) on the controller's V_L can hold while this does not
        parts.append(f"energy handed to the person {_fmt(abs(h))} J")  # h ≤ 0
    e = m.get("layer_energy_min_J")
    if "layer_active_fraction" in m and isinstance(e, float) and math.isfinite(e):
        parts.append(f"passivity layer active on {100.0 * m['layer_active_fraction']:.1f} % of "
                     f"samples, {_fmt(m.get('layer_dissipated_J'))} J taken out")
    else:
        parts.append("passivity layer off or not recorded")
    head = ("PASSIVE: (57) holds" if holds else "NOT PASSIVE: (57) fails" if holds is not None
            else "passivity unknown (no controller_state)")
    return {"verdict_passive": holds, "verdict": head + "; " + "; ".join(parts)}


def _rms(v: np.ndarray) -> float:
    v = np.asarray(v, dtype=float)
    v = v[np.isfinite(v)]
    return float(np.sqrt(np.mean(v * v))) if v.size else math.nan


def path_points(gp: Any, n: int = 2000) -> np.ndarray | None:
    """Points (n, 2) of the guidance path in tip coordinates (None without PVFC)."""
    if gp is None or not gp.enabled_pvfc:
        return None
    from hpa_core.fields import field_from_params

    return field_from_params(gp).path_points(n)


def path_distance(X: np.ndarray, Y: np.ndarray, gp: Any) -> np.ndarray | None:
    """Distance of each tip point to the guidance path [m] (circle: |r − R| exactly)."""
    if gp is None or not gp.enabled_pvfc:
        return None
    if gp.field == "circle":
        (cx, cy), R = gp.circle.centre, gp.circle.radius
        return np.abs(np.hypot(X - cx, Y - cy) - R)
    pts = path_points(gp)
    out = np.empty(len(X))
    for i0 in range(0, len(X), 256):
        sl = slice(i0, i0 + 256)
        d = np.hypot(X[sl, None] - pts[None, :, 0], Y[sl, None] - pts[None, :, 1])
        out[sl] = d.min(axis=1)
    return out


def _tip(cols: Mapping[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    return cols["x"] * np.cos(cols["theta"]), cols["x"] * np.sin(cols["theta"])


def _analysis_rows(bc: BagColumns) -> np.ndarray:
    need = ["theta", "x", "theta_dot", "x_dot", "P_theta", "P_m1", "P_m2", "F_human_0",
            "F_human_1"]
    if "ctrl_V_L_0" in bc:
        need += ["ctrl_V_L_0", "ctrl_V_L_1", "ctrl_F_a_0", "ctrl_F_a_1", "ctrl_V_E_0",
                 "ctrl_V_E_1", "ctrl_F_human_0", "ctrl_F_human_1"]
    # the flywheel and obstacle storage join W_total (57): a sample without guidance_state
    # (guidance not answering yet, or recorded late) would make c² and every margin NaN
    need += [k for k in ("guide_flywheel_energy", "guide_U_oa") if k in bc]
    return bc.valid_rows(need)


def compute_metrics(bc: BagColumns, rc: ResolvedRun, settle: float | None = None
                    ) -> tuple[dict[str, Any], dict[str, Any]]:
    """The report's metrics.

    Parameters
    ----------
    bc : BagColumns
        The columns, already restricted to the rows to use.
    rc : ResolvedRun
        Configuration.
    settle : float, optional
        Radial path errors count from this time [s] (default min(5 s, half the run)).

    Returns
    -------
    tuple of dict
        ``(metrics, series)``: scalar metrics (JSON keys) and time series for the figures
        (``margin``, ``path_distance``, ``clearance``).

    """
    from hpa_core import analysis

    cp, rig = rc.run.controller, rc.run.rig
    t, d = bc.t, bc.columns
    m: dict[str, Any] = {"samples": len(t), "duration_s": float(t[-1] - t[0]) if len(t) > 1 else 0.0}
    series: dict[str, Any] = {}
    notes: list[str] = []
    have_ctrl = "ctrl_V_E_0" in d and len(t) > 1
    passive = rc.kind == "passive" and have_ctrl and np.all(np.isfinite(d.get("ctrl_W", [np.nan])))
    if passive:
        try:
            m.update(analysis.summary(t, d, cp, rig, "passive"))
        except (ValueError, np.linalg.LinAlgError, IndexError) as exc:
            notes.append(f"analysis.summary failed ({exc}); partial metrics")
            m.update(analysis.coordination(d))
            m.update(analysis.force_tracking(d, cp, rig))
        ps = analysis.storage_and_supply(t, d, cp, rig)
        series["margin"] = ps["margin"]
        m.update(analysis.passivity_figures(t, ps))  # the same figures as hpa-sim's
    elif have_ctrl:
        m.update(analysis.summary(t, d, cp, rig, rc.kind))
        notes.append(f"controller {rc.kind!r}: no storage function, (57) only without allowance "
                     "(supply_min_J)")
    else:
        notes.append("no controller_state in the bag: controller metrics not available")
    m["amplification_target"] = float(cp.rho)
    for i in range(2):
        m[f"human_force_rms_{i}"] = _rms(d[f"F_human_{i}"])
    gp = rc.guidance
    X, Y = _tip(d)
    circle = None
    if gp is not None and gp.enabled_pvfc and gp.field == "circle":
        circle = (gp.circle.centre[0], gp.circle.centre[1], gp.circle.radius)
    if settle is None:
        settle = min(5.0, 0.5 * m["duration_s"])
    sel = t >= min(settle, float(t[-1]))
    if "guide_beta_track" in d and "ctrl_V_L_0" in d:
        # the same figures as hpa-sim (PVFC velocity errors, circle radial error, clearance)
        m.update(analysis.guidance_metrics(t, d, circle, settle))
        if gp is not None and gp.enabled_pvfc:
            m["pvfc_beta_mean"] = float(np.nanmean(d["guide_beta_track"]))
        else:  # no field: β = 0 and the "errors" would just be the velocities
            for k in ("pvfc_velocity_error_0", "pvfc_velocity_error_1", "pvfc_velocity_error_F"):
                m.pop(k, None)
    dist = path_distance(X, Y, gp)
    if dist is not None:
        series["path_distance"] = dist
        if circle is None:  # ellipse / polyline: distance to the sampled path, same keys
            m["radial_error_rms"] = _rms(dist[sel])
            m["radial_error_max"] = float(np.nanmax(dist[sel]))
        m["radial_error_settle_s"] = float(settle)
    if gp is not None and gp.enabled_obstacles and gp.obstacles:
        rows = gp.obstacle_rows()
        clr = np.min([np.hypot(X - o[0], Y - o[1]) - o[2] for o in rows], axis=0)
        series["clearance"] = clr
        k = int(np.nanargmin(clr))
        if "min_obstacle_clearance" not in m:  # guidance_state not recorded: from the tip
            m["min_obstacle_clearance"] = float(clr[k])
        m["min_obstacle_clearance_t_s"] = float(t[k])
        m["obstacle_penetrated"] = bool(m["min_obstacle_clearance"] < 0.0)
    elif "min_obstacle_clearance" in m and not math.isfinite(m["min_obstacle_clearance"]):
        m.pop("min_obstacle_clearance")  # no obstacles configured
    m.update(metric_table.evaluate(t, d, cp, rig, rc.kind, "report"))  # entries with compute
    return m, {"series": series, "notes": notes}


def _margin_figure(t: np.ndarray, margin: np.ndarray, path: Path, env_note: str) -> Path:
    from hpa_tools.plots import pyplot, save

    plt = pyplot()

    fig, ax = plt.subplots(figsize=(8, 3.6))
    ax.plot(t, margin, lw=1.2, label="S(t) + c²")
    ax.axhline(0.0, color="k", ls="--", lw=1, label="0: (57) violated below")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("margin [J]")
    ax.set_title("Passivity margin of (57) over time" + (f" ({env_note})" if env_note else ""))
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return save(fig, path)


def _guidance_errors_figure(t: np.ndarray, series: Mapping[str, np.ndarray], path: Path) -> Path:
    from hpa_tools.plots import pyplot, save

    plt = pyplot()

    rows = [k for k in ("path_distance", "clearance") if k in series]
    fig, ax = plt.subplots(len(rows), 1, figsize=(8, 2.8 * len(rows)), sharex=True, squeeze=False)
    for a, key in zip(ax[:, 0], rows, strict=True):
        a.plot(t, series[key], lw=1.2)
        if key == "clearance":
            a.axhline(0.0, color="r", ls="--", lw=1)
            a.set_ylabel("obstacle clearance [m]")
        else:
            a.set_ylabel("distance to path [m]")
        a.grid(alpha=0.3)
    ax[-1, 0].set_xlabel("time [s]")
    ax[0, 0].set_title("Guidance: tip distance to the path / obstacle clearance")
    return save(fig, path)


def make_figures(bc: BagColumns, rc: ResolvedRun, extra: Mapping[str, Any], outdir: Path
                 ) -> list[Path]:
    """The PNG figures of the report (``hpa_tools.plots`` plus the margin and guidance errors)."""
    from hpa_tools.plots import all_figures

    cols = dict(bc.columns)
    if rc.kind != "passive" or "margin" not in extra["series"]:
        cols.pop("ctrl_W", None)  # no storage function: no passivity figure
    gp = rc.guidance
    circle = None
    obstacles: list[tuple[float, float, float]] = []
    if gp is not None and gp.enabled_pvfc and gp.field == "circle":
        circle = (gp.circle.centre[0], gp.circle.centre[1], gp.circle.radius)
    if gp is not None and gp.enabled_obstacles:
        obstacles = [(o[0], o[1], o[2]) for o in gp.obstacle_rows()]
    if "ctrl_F_a_0" not in cols:
        cols.pop("ctrl_qd_v_0", None)
    figs = list(all_figures(bc.t, cols, rc.run.controller, rc.run.rig, outdir, circle=circle,
                            obstacles=obstacles))
    series = extra["series"]
    if "margin" in series:
        env = "F_env taken as 0" if bc.env_force_source == "assumed_zero" else ""
        figs.append(_margin_figure(bc.t, series["margin"], outdir / "passivity_margin.png", env))
    if "path_distance" in series or "clearance" in series:
        figs.append(_guidance_errors_figure(bc.t, series, outdir / "guidance_errors.png"))
    return figs


FIGURE_TITLES = {
    "fig6_7_coordination.png": "Force tracking (top) and velocity coordination (bottom), "
                               "the paper's Figs. 6–7",
    "passivity.png": "Energetic passivity (57): supply integral against −c² and the storage",
    "passivity_margin.png": "Passivity margin S(t) + c² of (57) over time",
    "fig8_10_tip_path.png": "Tip path with the guidance path and obstacles (Figs. 8 and 10)",
    "fig9_pvfc_velocity.png": "PVFC: actual against scaled desired velocity (Fig. 9)",
    "tip_path.png": "Tip path",
    "guidance_errors.png": "Distance to the guidance path / obstacle clearance over time",
}


def _fmt(v: Any) -> str:
    if v is None:
        return "n/a"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


_FACTS = (("scenario", "scenario"), ("controller_kind", "controller"),
          ("timing_mode", "timing mode"), ("samples", "samples used"),
          ("duration_s", "duration [s]"), ("config_source", "configuration"),
          ("env_force_source", "environment force"), ("loop_delay", "loop delay"))


def _report_content(info: Mapping[str, Any], metrics: Mapping[str, Any],
                    figures: Sequence[Path]) -> tuple[list, list, list]:
    """What both report formats show: facts, metric rows and figures, in order."""
    facts = [(label, _fmt(info[key])) for key, label in _FACTS if key in info]
    order = {k: i for i, k in enumerate(UNITS)}
    rows = []
    for key, value in sorted(metrics.items(), key=lambda kv: order.get(kv[0], len(order))):
        unit, meaning = UNITS.get(key, ("", ""))
        rows.append((key, _fmt(value), unit, meaning))
    figs = [(FIGURE_TITLES.get(fig.name, fig.stem), fig) for fig in figures]
    return facts, rows, figs


def write_markdown(path: Path, info: Mapping[str, Any], metrics: Mapping[str, Any],
                   figures: Sequence[Path], notes: Sequence[str]) -> Path:
    """Write ``report.md``: run facts, notes, metrics table and linked figures."""
    facts, rows, figs = _report_content(info, metrics, figures)
    lines = [f"# HPA run report: `{info['bag']}`", ""]
    if "verdict" in info:
        lines += [f"**{info['verdict']}**", ""]
    lines += [f"- **{label}**: {value}" for label, value in facts]
    lines.append("")
    if notes:
        lines += ["## Notes", ""] + [f"- {n}" for n in notes] + [""]
    lines += ["## Metrics", "", "| key | value | unit | meaning |", "|---|---|---|---|"]
    lines += [f"| `{key}` | {value} | {unit} | {meaning} |" for key, value, unit, meaning in rows]
    lines += ["", "## Figures", ""]
    for title, fig in figs:
        lines += [f"### {title}", "", f"![{title}]({fig.name})", ""]
    path.write_text("\n".join(lines))
    return path


def write_html(path: Path, info: Mapping[str, Any], metrics: Mapping[str, Any],
               figures: Sequence[Path], notes: Sequence[str]) -> Path:
    """Write a self-contained ``report.html``: the content of ``report.md``, figures embedded.

    The PNG figures are inlined as base64 ``data:`` URIs, so the one file can be mailed or
    attached to a lab notebook and opens in any browser without the run folder.
    """
    import base64
    from html import escape

    facts, rows, figs = _report_content(info, metrics, figures)
    title = f"HPA run report: {info['bag']}"
    out = ["<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
           f"<title>{escape(title)}</title>",
           "<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em}"
           "table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:2px 8px;"
           "text-align:left}code{background:#f4f4f4}img{max-width:100%}</style></head><body>",
           f"<h1>{escape(title)}</h1>"]
    if "verdict" in info:
        color = "#060" if info.get("verdict_passive") else "#a00"
        out.append(f'<p style="font-size:1.2em;color:{color}"><b>{escape(info["verdict"])}</b></p>')
    out.append("<ul>")
    out += [f"<li><b>{escape(label)}</b>: {escape(value)}</li>" for label, value in facts]
    out.append("</ul>")
    if notes:
        out += ["<h2>Notes</h2>", "<ul>"] + [f"<li>{escape(n)}</li>" for n in notes] + ["</ul>"]
    out += ["<h2>Metrics</h2>", "<table><tr><th>key</th><th>value</th><th>unit</th>"
            "<th>meaning</th></tr>"]
    out += [f"<tr><td><code>{escape(k)}</code></td><td>{escape(v)}</td><td>{escape(u)}</td>"
            f"<td>{escape(m)}</td></tr>" for k, v, u, m in rows]
    out += ["</table>", "<h2>Figures</h2>"]
    for fig_title, fig in figs:
        data = base64.b64encode(Path(fig).read_bytes()).decode("ascii")
        out += [f"<h3>{escape(fig_title)}</h3>",
                f'<img alt="{escape(fig_title)}" src="data:image/png;base64,{data}">']
    out.append("</body></html>")
    path.write_text("\n".join(out) + "\n")
    return path


def build_parser() -> argparse.ArgumentParser:
    """Return the ``hpa-report`` argument parser."""
    p = argparse.ArgumentParser(
        prog="hpa-report",
        description="Turn a bag of the HPA suite into the paper's metrics, PNG figures and a "
                    "markdown summary OUTDIR/report.md.")
    p.add_argument("bag", help="bag directory or .mcap file")
    p.add_argument("-o", "--output", metavar="OUTDIR",
                   help="output folder (default: <bag>_report next to the bag)")
    p.add_argument("--json", action="store_true",
                   help="print the metrics as one JSON object on stdout")
    add_config_arguments(p)
    p.add_argument("--no-figures", action="store_true", help="metrics and report.md only")
    p.add_argument("--html", action="store_true",
                   help="also write OUTDIR/report.html: one self-contained file, figures embedded")
    p.add_argument("--check", action="store_true",
                   help="exit 1 when (57) fails (the verdict is NOT PASSIVE), so a bag-replay "
                        "test in CI can gate on it")
    p.add_argument("--settle", type=float, metavar="SECONDS",
                   help="radial path errors count from this time (default: 5 s as hpa-sim, or "
                        "half the run when it is shorter)")
    prog = p.add_mutually_exclusive_group()
    prog.add_argument("--progress", dest="progress", action="store_true", default=None,
                      help="always show the reading progress on stderr")
    prog.add_argument("--no-progress", dest="progress", action="store_false",
                      help="never show it (default: only for bags of 50 000 messages or more)")
    return p


def report(bag: str | Path, outdir: str | Path | None = None, *, scenario: str | None = None,
           params_files: Sequence[str] = (), overrides: Sequence[str] = (),
           namespace: str = "/hpa", figures: bool = True, progress: bool | None = None,
           settle: float | None = None, html: bool = False) -> dict[str, Any]:
    """Build the report of one bag; return the JSON object (also written to metrics.json).

    Raises
    ------
    hpa_core.params.ConfigError, FileNotFoundError, ValueError
        Configuration or bag problems.

    """
    reader = BagReader(bag)
    loops = loop_statuses(reader)
    rc = resolve(reader, scenario=scenario, params_files=params_files, overrides=overrides)
    bc = bag_columns(reader, namespace=namespace, progress=progress,
                     progress_label="hpa-report: reading bag")
    out = Path(outdir) if outdir else Path(str(Path(bag)).rstrip("/") + "_report")
    out.mkdir(parents=True, exist_ok=True)
    rows = _analysis_rows(bc)
    notes = list(rc.notes) + list(bc.notes)
    dropped = int(len(rows) - rows.sum())
    if dropped:
        notes.append(f"{dropped} of {len(rows)} samples lack a sensor, controller_state or "
                     "guidance_state value and are left out of the metrics")
        why = controller_coverage(loops[CONTROLLER_LOOP_STATUS], bc, namespace)
        if why:
            notes.append(why)
    used = bc.select(rows)
    if len(used) < 2:
        raise ValueError(f"only {len(used)} complete samples in {bag}: nothing to analyse")
    metrics, extra = compute_metrics(used, rc, settle)
    notes += extra["notes"]
    if "theta_dot" not in bc.ground_truth and "apparent_inertia_0" in metrics:
        notes.append("apparent_inertia_*, rendered_gain_* and raw_force_ratio_* are fitted on measured "
                     "(noisy) velocities and forces: the force noise biases the inertia upwards "
                     "and the achieved amplification downwards; compare them with a simulation "
                     "or a ground-truth bag rather than with the expected values")
    mode = rc.mode or detect_mode([int(s) for s in bc.stamps_ns[:50]], rc.control_rate)
    info: dict[str, Any] = {
        "bag": str(bag), "scenario": (rc.run.scenario.name if "scenario" in rc.tree  # a real rig has none
                                else "(none recorded)"), "controller_kind": rc.kind,
        "timing_mode": mode, "config_source": rc.source, "t0_ns": bc.t0_ns,
        "samples_in_bag": len(bc), "env_force_source": bc.env_force_source,
        "ground_truth": list(bc.ground_truth), "guidance": "guide_V_0" in bc or "guide_F_guide_0" in bc,
        "missing": dict(bc.missing), "topics": dict(bc.counts),
    }
    info.update(verdict(metrics))
    delay = loop_delay(loops[PLANT_LOOP_STATUS], loops[CONTROLLER_LOOP_STATUS])
    if delay is not None:
        info["loop_delay"] = delay["text"]
        info["loop_delay_measured"] = delay
    figs = make_figures(used, rc, extra, out) if figures else []
    info["figures"] = [f.name for f in figs]
    info["report"] = str(out / "report.md")
    info["outdir"] = str(out)
    info["notes"] = notes
    if html:
        info["report_html"] = str(out / "report.html")
    write_markdown(out / "report.md", {**info, **metrics}, metrics, figs, notes)
    if html:
        write_html(out / "report.html", {**info, **metrics}, metrics, figs, notes)
    result = json_safe({**info, **metrics})
    (out / "metrics.json").write_text(json.dumps(result, indent=1, sort_keys=True) + "\n")
    return result


def loop_statuses(reader: BagReader) -> dict[str, list[dict[str, str]]]:
    """The bag's ``/diagnostics`` loop statuses, by name, oldest first, in one pass.

    Key/values of every ``hpa_core.wire.PLANT_LOOP_STATUS`` and ``CONTROLLER_LOOP_STATUS``
    status (the rig's and the controller's loop); empty lists
    when the bag has no ``/diagnostics``.
    """
    out: dict[str, list[dict[str, str]]] = {PLANT_LOOP_STATUS: [], CONTROLLER_LOOP_STATUS: []}
    if "/diagnostics" not in reader.topics:
        return out
    for m in reader.messages(["/diagnostics"]):
        for st in m.msg.status:
            if st.name in out:
                out[st.name].append({kv.key: kv.value for kv in st.values})
    return out


#: the rig node's command-age counters (hpa_ros.loop_report), cumulative since the start
_AGE_KEYS = tuple(zip(("0", "1", ">=2", "none"), RIG_AGE_KEYS, strict=True))


def loop_delay(plant: Sequence[Mapping[str, str]], controller: Sequence[Mapping[str, str]]
               ) -> dict[str, Any] | None:
    """The measured loop delay of a run from its recorded ``/diagnostics`` (None: not there).

    Parameters
    ----------
    plant : sequence of mapping
        The ``hpa_plant: loop`` statuses, oldest first: the last one's cumulative counts of
        the periods the rig ran with a command 0, 1, ≥ 2 periods old or with none.
    controller : sequence of mapping
        The ``hpa_controller: loop`` statuses: per diagnostics window the median, p95 and max
        age of the samples it answered (wall clock at the answer − sample stamp) [ms].

    Returns
    -------
    dict or None
        ``periods`` (counts by age), ``age0_fraction``, ``controller_median_ms`` (median of
        the windows' medians), ``controller_p95_ms`` (largest window p95),
        ``controller_max_ms``, ``delay_margin_ms`` and ``text``, one line for the report.

    """
    out: dict[str, Any] = {}
    parts = []
    if plant:
        last = plant[-1]
        try:
            counts = {k: int(last[key]) for k, key in _AGE_KEYS}
        except (KeyError, ValueError):
            counts = None
        if counts is not None and sum(counts.values()):
            n = sum(counts.values())
            out["periods"] = counts
            out["age0_fraction"] = counts["0"] / n
            parts.append("command age at the rig: " + ", ".join(
                f"{label} {100.0 * counts[k] / n:.1f} %" for k, label in
                (("0", "0 periods"), ("1", "1 period"), (">=2", "≥ 2"), ("none", "none (zero flow)"))))
    windows = []
    for kv in controller:
        try:
            n, *ms = CONTROLLER_AGE_KEYS
            if int(kv.get(n, "0")) > 0:
                windows.append(tuple(float(kv[k]) for k in ms))
        except (KeyError, ValueError):
            continue
    if windows:
        med = sorted(w[0] for w in windows)[len(windows) // 2]
        out.update(controller_median_ms=med, controller_p95_ms=max(w[1] for w in windows),
                   controller_max_ms=max(w[2] for w in windows))
        parts.append(f"sample age at the controller's answer: median {med:.3f} ms, worst-window "
                     f"p95 {out['controller_p95_ms']:.3f} ms, max "
                     f"{out['controller_max_ms']:.3f} ms")
        try:
            out["delay_margin_ms"] = float(controller[-1]["delay margin of the tuning [ms]"])
            parts.append(f"the tuning's delay margin {out['delay_margin_ms']:.3f} ms")
        except (KeyError, ValueError):
            pass
    if not parts:
        return None
    out["text"] = "; ".join(parts)
    return out


def controller_coverage(controller: Sequence[Mapping[str, str]], bc: BagColumns,
                        namespace: str = "/hpa") -> str | None:
    """Why samples of the bag have no ``controller_state``: one line, or None.

    ``controller``: the bag's controller loop statuses (:func:`loop_statuses`).
    From the controller's own counts, as its last ``/diagnostics`` in the bag reports them
    (``samples answered``, ``controller_state published``, ``... not published (no
    subscriber)``), against the plant's samples and the ``controller_state`` messages in the
    bag: what the controller never answered (real time: a controller behind the plant takes
    the newest sample), what it answered without publishing, and what it published that is
    not in the bag (lost between it and the recorder). None without those diagnostics.
    """
    from .columns import topic_names

    tn = topic_names(namespace)
    if not controller:
        return None
    kv = controller[-1]
    try:
        answered = int(kv["samples answered"])
        published = int(kv["controller_state published"])
        unlistened = int(kv.get("controller_state not published (no subscriber)", "0"))
    except (KeyError, ValueError):
        return None
    plant = int(bc.counts.get(tn["joint_states"], 0))
    in_bag = int(bc.counts.get(tn["controller_state"], 0))
    lost = max(published - in_bag, 0)
    line = (f"controller_state: the plant published {plant} samples, the controller answered "
            f"{answered} (its last /diagnostics in the bag), published {published} "
            f"controller_state ({unlistened} answered while nobody subscribed), the bag holds "
            f"{in_bag}")
    if lost:
        line += f": {lost} published but not recorded (lost between controller and recorder)"
    if plant > answered:
        line += (f"; {plant - answered} samples never answered (real time: a controller behind "
                 "the plant takes the newest sample; see its 'incomplete samples dropped')")
    return line


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``hpa-report``.

    Exit 0 on success, 2 on a bag or configuration error, 130 on a signal; with ``--check``
    1 when (57) fails.
    """
    import signal

    from hpa_core.params import ConfigError

    args = build_parser().parse_args(list(sys.argv[1:] if argv is None else argv))
    bad = bad_numbers(args, [("--settle", "settle", 0, False)])
    if bad:
        print(f"hpa-report: {bad}", file=sys.stderr)
        return 2

    def _interrupt(_signum: int, _frame: Any) -> None:
        raise KeyboardInterrupt

    signal.signal(signal.SIGINT, _interrupt)
    signal.signal(signal.SIGTERM, _interrupt)
    try:
        result = report(args.bag, args.output, scenario=args.scenario,
                        params_files=args.params_file, overrides=args.param,
                        namespace=args.namespace, figures=not args.no_figures,
                        progress=False if args.json and args.progress is None else args.progress,
                        settle=args.settle, html=args.html)
    except KeyboardInterrupt:
        print("hpa-report: interrupted", file=sys.stderr)
        return 130
    except (ConfigError, FileNotFoundError, ValueError, OSError, RuntimeError) as exc:
        print(f"hpa-report: {one_line(exc)}", file=sys.stderr)
        return 2
    except Exception as exc:  # noqa: BLE001 - one line, never a traceback
        print(f"hpa-report: unexpected error: {type(exc).__name__}: {one_line(exc)}",
              file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(result, sort_keys=True))
    else:
        print(f"hpa-report: {result['verdict']}")
        print(f"hpa-report: {result['samples']} samples of {args.bag} "
              f"({result['scenario']}, {result['controller_kind']})")
        for key in UNITS:
            if key in result:
                print(f"  {key:32s} {_fmt(result[key])} {UNITS[key][0]}")
        for note in result["notes"]:
            print(f"  note: {note}")
        also = f", {result['report_html']}" if "report_html" in result else ""
        print(f"hpa-report: wrote {result['report']}{also} and {len(result['figures'])} "
              "figure(s)")
    if args.check and result.get("verdict_passive") is not True:
        print(f"hpa-report: check failed: {result['verdict']}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
