"""Every metric the tools report, declared once: name, units, meaning, inputs, controllers.

``hpa-sim --json`` (and with it every ``hpa-sweep`` table row), ``hpa-report`` (its
``report.md`` table, ``metrics.json`` and console summary), ``hpa-sweep-report`` (its axis
labels) and ``docs/metrics.md`` (``python -m hpa_core.metricdoc > docs/metrics.md``) read
this table, as the parameter tools read the schema.

One entry is one :class:`Metric`::

    Metric("coordination_error_0", "rad/s", "RMS of V_E = q̇ − q̇_v, pitch",
           columns=("ctrl_V_E_0",), controllers=PASSIVE)

- ``name``: the JSON key;
- ``units``: SI units (``-`` for a ratio, a flag or a count);
- ``description``: one line, the paper's symbols and equation numbers;
- ``columns``: the data columns it needs (``SimResult.data`` / bag columns, see
  :mod:`hpa_core.analysis`); a run without one of them does not report it;
- ``controllers``: the controller kinds it is defined for (``passive``, ``baseline``,
  ``none``);
- ``tools``: where it appears: ``"sim"`` (``hpa-sim --json``, the sweep table) and/or
  ``"report"`` (``hpa-report``);
- ``group``: the heading of ``docs/metrics.md``;
- ``label``: an optional short plot label (``hpa-sweep-report``), else the name;
- ``compute``: an optional function of one :class:`MetricInput` returning the value (a float,
  NaN when not defined, a bool or an int). With it the entry is the whole metric:
  :func:`evaluate` computes it in both tools. Without it the value comes from the function
  named in ``group`` (the core's metrics of :mod:`hpa_core.analysis` and
  :func:`hpa_core.robustness.port_metrics`, computed together for speed).

A new metric is one entry with ``compute``: in :data:`METRICS`, or in another package that
registers a function returning its entries under the entry-point group
:data:`ENTRY_POINT_GROUP` (``hpa.metrics``), the way node settings register parameters.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

ENTRY_POINT_GROUP = "hpa.metrics"
"""Entry-point group of metric plugins: each entry point is a callable returning Metrics."""

ALL = ("passive", "baseline", "none")
CLOSED = ("passive", "baseline")
PASSIVE = ("passive",)
SIM = ("sim",)
REPORT = ("report",)
BOTH = ("sim", "report")

_STATE = ("theta", "x", "theta_dot", "x_dot")
_PRESSURES = ("P_theta", "P_m1", "P_m2")
_TRUE_FORCES = ("F_human_0", "F_human_1", "F_env_0", "F_env_1")


@dataclass(frozen=True)
class MetricInput:
    """What a metric's ``compute`` gets: one run's samples and configuration.

    Attributes
    ----------
    t : numpy.ndarray
        Sample times (N,) [s].
    d : Mapping[str, numpy.ndarray]
        Columns (N,) by name (``SimResult.data`` or the bag's columns).
    cp : hpa_core.config.ControllerParams
        The controller's parameters.
    model : hpa_core.config.RigConfig
        The rig as the controller models it.
    kind : str
        The controller kind.

    """

    t: np.ndarray
    d: Mapping[str, np.ndarray]
    cp: Any
    model: Any
    kind: str


@dataclass(frozen=True)
class Metric:
    """One metric: see the module docstring for each field."""

    name: str
    units: str
    description: str
    columns: tuple[str, ...] = ()
    controllers: tuple[str, ...] = CLOSED
    tools: tuple[str, ...] = BOTH
    group: str = "Other"
    label: str = ""
    compute: Callable[[MetricInput], Any] | None = field(default=None, compare=False)

    def plot_label(self) -> str:
        """``label`` (or the name) with the units, as a plot axis shows it (Pa as MPa)."""
        units = "MPa" if self.units == "Pa" else self.units
        text = self.label or self.name
        return text if units in ("", "-") else f"{text} [{units}]"


def _dof(name: str, units: tuple[str, str], description: tuple[str, str], **kw: Any
         ) -> tuple[Metric, Metric]:
    """Two entries ``<name>_0`` (pitch) and ``<name>_1`` (reach); ``{i}`` in ``columns``."""
    cols = kw.pop("columns", ())
    return tuple(Metric(f"{name}_{i}", units[i], description[i],
                        columns=tuple(c.format(i=i) for c in cols), **kw)
                 for i in range(2))  # type: ignore[return-value]


_RUN = "Run"
_SUMMARY = "Closed loop (computed by `hpa_core.analysis.summary`)"
_PASSIVITY = "Passivity (57) with the allowance c² (`hpa_core.analysis.passivity_figures`)"
_PORT = "Stability and port passivity (`hpa_core.robustness.port_metrics`)"
_GUIDANCE = "Guidance (`hpa_core.analysis.guidance_metrics`)"
_REPORT = "Bag report only (`hpa_analysis.report.compute_metrics`)"

#: the core's metrics, in the order the report lists them
METRICS: tuple[Metric, ...] = (
    Metric("scenario", "-", "scenario name", controllers=ALL, tools=SIM, group=_RUN),
    Metric("controller", "-", "controller kind that closed the loop (passive, baseline, none)",
           controllers=ALL, tools=SIM, group=_RUN),
    Metric("duration_s", "s", "time span of the samples used", columns=_STATE, group=_RUN),
    Metric("warnings", "-", "list of the run's warnings (e.g. a payload beyond arm.rated_payload); "
           "absent when there is none", controllers=ALL, tools=SIM, group=_RUN),
    Metric("samples", "-", "samples used for the metrics", controllers=ALL, group=_RUN),
    Metric("finite", "-", "every plant state and flow command stayed finite", controllers=ALL,
           tools=SIM, group=_RUN),
    Metric("wall_time_s", "s", "wall-clock time of the simulation", controllers=ALL, tools=SIM,
           group=_RUN),
    Metric("real_time_factor", "-", "simulated time / wall-clock time", controllers=ALL,
           tools=SIM, group=_RUN),
    Metric("saved", "-", "the .npz file written by --save", controllers=ALL, tools=SIM, group=_RUN),
    Metric("figures", "-", "the PNG files written by --plot", controllers=ALL, tools=SIM,
           group=_RUN),
    *_dof("coordination_error", ("rad/s", "m/s"),
          ("RMS of V_E = q̇ − q̇_v, pitch", "RMS of V_E, reach"),
          columns=("ctrl_V_E_{i}",), controllers=PASSIVE, group=_SUMMARY),
    *_dof("force_error", ("N·m", "N"),
          ("RMS of F_a − F_a,d (pressure-loop tracking), pitch", "RMS of F_a − F_a,d, reach"),
          columns=("ctrl_F_a_{i}", "ctrl_F_a_d_{i}"), group=_SUMMARY),
    *_dof("amplification_error", ("N·m", "N"),
          ("RMS of F_a − (ρ F_human + G_comp): torque tracking",
           "RMS of F_a − (ρ F_human + G_comp): force tracking"),
          columns=("ctrl_F_a_{i}", "ctrl_F_human_{i}"), group=_SUMMARY),
    *_dof("rho_F_human_rms", ("N·m", "N"),
          ("RMS of ρ F_human, pitch (scale of the tracking error)", "RMS of ρ F_human, reach"),
          columns=("ctrl_F_human_{i}",), group=_SUMMARY),
    Metric("verdict_passive", "-", "the verdict hpa-report opens with (and --check gates on): "
           "(57) holds with its allowance c² (passivity_holds), or, without a storage function "
           "(baseline), S(t) ≥ 0 without allowance", tools=REPORT, group=_REPORT),
    Metric("amplification_target", "-", "ρ: by (11) F_a − G_comp + M_v q̈_v should be ρ F_human",
           tools=REPORT, group=_REPORT),
    *_dof("rendered_gain", ("-", "-"),
          ("least-squares gain of F_a − G_comp + M_v q̈_v on F_human (true with ground truth), "
           "pitch: ρ when (11) is rendered (passive only)",
           "least-squares gain of F_a − G_comp + M_v q̈_v on F_human, reach"),
          columns=("ctrl_F_a_{i}", "ctrl_qd_v_{i}", "F_human_{i}"), controllers=PASSIVE,
          group=_SUMMARY),
    *_dof("raw_force_ratio", ("-", "-"),
          ("least-squares gain of F_a − G_comp on F_human, pitch: below ρ by the virtual "
           "inertia's share M_v q̈_v", "least-squares gain of F_a − G_comp on F_human, reach"),
          columns=("ctrl_F_a_{i}", "F_human_{i}"), group=_SUMMARY),
    Metric("supply_min_J", "J", "min over time of S(t) of (57) without allowance (c² = 0)",
           columns=("ctrl_V_L_0", "ctrl_V_L_1", *_TRUE_FORCES), group=_SUMMARY),
    *_dof("virtual_speed_clip_fraction", ("-", "-"),
          ("fraction of samples on which the virtual-speed clip (derived from the flow devices) "
           "acted, pitch", "fraction of samples with the virtual speed clipped, reach"),
          columns=("ctrl_qd_v_clipped_{i}",), controllers=PASSIVE, group=_SUMMARY,
          label="clipped"),
    *_dof("rendered_gain_unclipped", ("-", "-"),
          ("rendered_gain_0 over the samples without the clip",
           "rendered_gain_1 over the samples without the clip"),
          columns=("ctrl_qd_v_clipped_{i}", "ctrl_F_a_{i}", "F_human_{i}"), controllers=PASSIVE,
          group=_SUMMARY),
    Metric("F_E1_beyond_rating_fraction", "-", "fraction of samples with |F̂_E1| beyond the rated "
           "payload's share (a load heavier than arm.rated_payload)",
           columns=("ctrl_F_E1_hat_0",), controllers=PASSIVE, group=_SUMMARY),
    *_dof("V_E_mean_last_s", ("rad/s", "m/s"),
          ("mean of V_E over the last second, pitch (→ 0 when converged)",
           "mean of V_E over the last second, reach"),
          columns=("ctrl_V_E_{i}",), controllers=PASSIVE, group=_SUMMARY),
    *_dof("V_E_rms_last_s", ("rad/s", "m/s"),
          ("RMS of V_E over the last second, pitch (sensor noise floor)",
           "RMS of V_E over the last second, reach"),
          columns=("ctrl_V_E_{i}",), controllers=PASSIVE, group=_SUMMARY),
    Metric("F_E1_at_bound_fraction", "-", "fraction of samples with F̂_E1 on its projection "
           "bound (payload beyond the rating)", columns=("ctrl_F_E1_at_bound_0",),
           controllers=PASSIVE, group=_SUMMARY),
    *_dof("human_force_rms", ("N·m", "N"),
          ("RMS of F_human (J_tipᵀ F_handle), pitch", "RMS of F_human, reach"),
          columns=("F_human_{i}",), tools=REPORT, group=_REPORT),
    *_dof("apparent_inertia", ("kg·m²", "kg"),
          ("inertia felt at the handle (least-squares fit), pitch",
           "inertia felt at the handle, reach"),
          columns=("theta_dot", "x_dot", "F_human_{i}"), group=_SUMMARY),
    *_dof("expected_apparent_inertia", ("kg·m²", "kg"),
          ("(M_p,11 + M_v,11)/(ρ + 1) at the mean pose (M_v = 0 for the baseline)",
           "(M_p,22 + M_v,22)/(ρ + 1)"), columns=("theta", "x"), group=_SUMMARY),
    Metric("passivity_margin_min_J", "J", "min over time of S(t) + c² of (57), with the "
           "allowance c² (≥ 0: passive)", columns=("ctrl_W", "ctrl_V_L_0", *_TRUE_FORCES),
           controllers=PASSIVE, group=_PASSIVITY, label="min S + c²"),
    Metric("passivity_margin_final_J", "J", "S(T) + c² at the last sample", columns=("ctrl_W",),
           controllers=PASSIVE, group=_PASSIVITY),
    Metric("passivity_margin_min_t_s", "s", "time of the minimum margin", columns=("ctrl_W",),
           controllers=PASSIVE, group=_PASSIVITY),
    Metric("passivity_holds", "-", "passivity_margin_min_J ≥ 0", columns=("ctrl_W",),
           controllers=PASSIVE, group=_PASSIVITY),
    Metric("c2_J", "J", "c² = W_total(0), the initial storage (56)", columns=("ctrl_W",),
           controllers=PASSIVE, group=_PASSIVITY),
    Metric("dissipation_min_J", "J", "min of S − ΔW_total (≥ 0 up to discretisation)",
           columns=("ctrl_W",), controllers=PASSIVE, group=_PASSIVITY),
    Metric("human_energy_J", "J", "∫ F_humanᵀ q̇ dt", columns=("F_human_0", "F_human_1"),
           group=_SUMMARY),
    Metric("human_energy_min_J", "J", "min over t of ∫₀ᵗ F_humanᵀ q̇ dτ with the rig's q̇: below "
           "0, the energy the machine has handed the person", columns=("F_human_0", "F_human_1"),
           group=_SUMMARY),
    Metric("layer_dissipated_J", "J", "work the passivity layer took out of the virtual inertia "
           "(controller.passivity_layer)", columns=("ctrl_layer_dissipated",),
           controllers=PASSIVE, group=_SUMMARY),
    Metric("layer_active_fraction", "-", "fraction of samples on which the passivity layer acted",
           columns=("ctrl_layer_activity",), controllers=PASSIVE, group=_SUMMARY,
           label="layer active"),
    Metric("layer_activity_mean", "-", "mean activity κ of the passivity layer (1: amplification "
           "off)", columns=("ctrl_layer_activity",), controllers=PASSIVE, group=_SUMMARY),
    Metric("layer_energy_min_J", "J", "min of the layer's observed port energy E (≥ 0 "
           "wanted)", columns=("ctrl_layer_energy",), controllers=PASSIVE, group=_SUMMARY),
    *_dof("max_abs_V_E_end", ("rad/s", "m/s"),
          ("max |V_E| over the last 10 % of the run, pitch", "max |V_E| over the last 10 %, reach"),
          columns=("ctrl_V_E_{i}",), controllers=PASSIVE, group=_SUMMARY),
    Metric("pressure_max_Pa", "Pa", "largest of P_θ, P_m1, P_m2", columns=_PRESSURES,
           group=_SUMMARY),
    Metric("pressure_min_Pa", "Pa", "smallest of P_θ, P_m1, P_m2", columns=_PRESSURES,
           group=_SUMMARY),
    Metric("stable", "-", "finite, max |q̇| below the speed limit and pressures below 98 % of "
           "the relief setting", columns=(*_STATE, *_PRESSURES), tools=SIM, group=_PORT),
    Metric("passive", "-", "finite and S(t) > −(static_error_bound_J + 0.05 J) throughout, S "
           "from the true q̇", columns=(*_STATE, *_TRUE_FORCES), tools=SIM, group=_PORT),
    Metric("passive_no_allowance", "-", "the same with no static-error allowance (c² = 0)",
           columns=(*_STATE, *_TRUE_FORCES), tools=SIM, group=_PORT),
    Metric("port_supply_min_J", "J", "min over t of S(t) = ∫₀ᵗ q̇ᵀ[(ρ+1)F_h + F_env] dτ, true "
           "velocities and forces", columns=(*_STATE, *_TRUE_FORCES), tools=SIM, group=_PORT,
           label="min supply ∫q̇ᵀ[(ρ+1)F_h+F_env]"),
    Metric("static_error_bound_J", "J", "allowance of a static model error "
           "(hpa_core.robustness.static_error_bound)", tools=SIM, group=_PORT),
    Metric("speed_max", "rad/s or m/s", "max |q̇| over both joints", columns=_STATE, tools=SIM,
           group=_PORT, label="max |q̇|"),
    Metric("pressure_peak_Pa", "Pa", "largest of P_θ, P_m1, P_m2", columns=_PRESSURES,
           tools=SIM, group=_PORT, label="peak pressure"),
    Metric("pvfc_velocity_error_0", "rad/s", "RMS of V_L − β V̄ (PVFC velocity error), pitch",
           columns=("guide_beta_track", "ctrl_V_L_0"), controllers=ALL, group=_GUIDANCE),
    Metric("pvfc_velocity_error_1", "m/s", "RMS of V_L − β V̄, reach",
           columns=("guide_beta_track", "ctrl_V_L_1"), controllers=ALL, group=_GUIDANCE),
    Metric("pvfc_velocity_error_F", "rad/s", "RMS of q̇_F − β V̄_F (flywheel)",
           columns=("guide_beta_track", "guide_qd_F"), controllers=ALL, group=_GUIDANCE),
    Metric("pvfc_beta_mean", "-", "mean of β = sign(γ)√(k/Ē): the speed scale along the field",
           columns=("guide_beta_track",), controllers=ALL, tools=REPORT, group=_REPORT),
    Metric("radial_error_rms", "m", "RMS distance of the tip to the guidance path after the "
           "settle time (5 s, or half a shorter run)", columns=("theta", "x"), controllers=ALL,
           group=_GUIDANCE),
    Metric("radial_error_max", "m", "max distance of the tip to the path after the settle time",
           columns=("theta", "x"), controllers=ALL, group=_GUIDANCE),
    Metric("radial_error_settle_s", "s", "settle time: radial errors count from here",
           controllers=ALL, tools=REPORT, group=_REPORT),
    Metric("min_obstacle_clearance", "m", "min over time and obstacles of |tip − c| − r_o",
           columns=("theta", "x"), controllers=ALL, group=_GUIDANCE),
    Metric("min_obstacle_clearance_t_s", "s", "time of the minimum clearance", columns=("theta", "x"),
           controllers=ALL, tools=REPORT, group=_REPORT),
    Metric("obstacle_penetrated", "-", "the tip entered an obstacle (clearance < 0)",
           columns=("theta", "x"), controllers=ALL, tools=REPORT, group=_REPORT),
)


@functools.cache
def _registered() -> tuple[Metric, ...]:
    from importlib.metadata import entry_points

    out: list[Metric] = []
    for ep in sorted(entry_points(group=ENTRY_POINT_GROUP), key=lambda e: e.name):
        out.extend(ep.load()())
    return tuple(out)


def metrics(tool: str | None = None) -> tuple[Metric, ...]:
    """The core's metrics, then those registered under :data:`ENTRY_POINT_GROUP`.

    Parameters
    ----------
    tool : str, optional
        ``"sim"`` or ``"report"``: only the metrics that tool reports.

    Raises
    ------
    ValueError
        Two entries with one name, or an entry whose fields are not what the table needs.

    """
    table = _checked((*METRICS, *_registered()))
    return table if tool is None else tuple(m for m in table if tool in m.tools)


@functools.cache
def _checked(table: tuple[Metric, ...]) -> tuple[Metric, ...]:
    seen: set[str] = set()
    for m in table:
        if not isinstance(m, Metric) or not m.name.isidentifier():
            raise ValueError(f"metric table: not a Metric with an identifier name: {m!r}")
        if m.name in seen:
            raise ValueError(f"metric {m.name}: declared twice")
        bad = set(m.controllers) - set(ALL) or set(m.tools) - set(BOTH)
        if bad or not m.tools or not m.units or not m.description:
            raise ValueError(f"metric {m.name}: needs units, a description, controllers in "
                             f"{ALL} and tools in {BOTH} (got {sorted(bad) or 'empty'})")
        seen.add(m.name)
    return table


def units(tool: str | None = None) -> dict[str, tuple[str, str]]:
    """``{name: (units, description)}`` in table order (the report's table, docs)."""
    return {m.name: (m.units, m.description) for m in metrics(tool)}


def plot_label(name: str) -> str:
    """A metric's plot label with units; an unknown name is returned as it is."""
    for m in metrics():
        if m.name == name:
            return m.plot_label()
    return name


def evaluate(t: np.ndarray, d: Mapping[str, np.ndarray], cp: Any, model: Any, kind: str,
             tool: str) -> dict[str, Any]:
    """The values of the entries with a ``compute`` that apply to this run and tool.

    An entry applies when ``tool`` is in its ``tools``, ``kind`` in its ``controllers``, every
    one of its ``columns`` is present and the run has two samples or more.

    Parameters
    ----------
    t, d, cp, model, kind
        As :class:`MetricInput`.
    tool : str
        ``"sim"`` or ``"report"``.

    Returns
    -------
    dict
        ``{name: value}``; a value that is not a finite number stays NaN (``json_safe``
        turns it into null with a reason).

    """
    out: dict[str, Any] = {}
    if len(t) < 2:
        return out
    inp = MetricInput(t, d, cp, model, kind)
    for m in metrics(tool):
        if m.compute is None or kind not in m.controllers or not all(c in d for c in m.columns):
            continue
        v = m.compute(inp)
        if isinstance(v, (float, np.floating)) and not math.isfinite(float(v)):
            v = math.nan
        out[m.name] = v
    return out


def groups(table: Iterable[Metric]) -> dict[str, list[Metric]]:
    """The entries by ``group``, groups in order of first appearance."""
    out: dict[str, list[Metric]] = {}
    for m in table:
        out.setdefault(m.group, []).append(m)
    return out


def render() -> str:
    """docs/metrics.md: every metric of :func:`metrics`, by group (``python -m hpa_core.metrics``)."""
    lines = ["# Metric reference", "",
             "Generated from the metric table (`src/hpa_core/hpa_core/metrics.py`, plus the "
             f"entries other packages register under the entry-point group `{ENTRY_POINT_GROUP}`) "
             "by `python -m hpa_core.metrics > docs/metrics.md`; a test keeps it current. "
             "`hpa-sim --json` (and so every `hpa-sweep` table row), `hpa-report` "
             "(`report.md`, `metrics.json`, `--json`) and `hpa-sweep-report` read the same "
             "table. *tools*: `sim` = `hpa-sim --json` and the sweep table, `report` = "
             "`hpa-report`. *needs*: the data columns the metric is computed from (a run or bag "
             "without them does not report it). Index 0 is pitch, 1 is reach. A value that is "
             "not defined (e.g. the apparent inertia in `hold`, where nobody pushes) is `null` "
             "in JSON, with a `<key>_reason` string; the JSON never contains NaN or Infinity.",
             "", "To add a metric: one `Metric(...)` entry with a `compute` function (see the "
             "module docstring for the fields), in `METRICS` or in a package of your own that "
             f"registers a function returning its entries under `{ENTRY_POINT_GROUP}`; then "
             "regenerate this file.", ""]
    for group, entries in groups(metrics()).items():
        lines += [f"## {group}", "",
                  "| metric | units | description | needs | controllers | tools |",
                  "|---|---|---|---|---|---|"]
        for m in entries:
            needs = ", ".join(f"`{c}`" for c in m.columns) or "-"
            lines.append(f"| `{m.name}` | {m.units} | {m.description} | {needs} | "
                         f"{', '.join(m.controllers)} | {', '.join(m.tools)} |")
        lines.append("")
    return "\n".join(lines)


if __name__ == "__main__":  # pragma: no cover
    # the module's own copy under ``__main__`` is not the one plugins import: use that one
    from hpa_core.metrics import render as _render

    print(_render(), end="")
