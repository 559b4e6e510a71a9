"""The metric table (hpa_core.metrics) is the one declaration of every metric.

A metric added as one entry in one file (a plugin module registered under the entry-point
group ``hpa.metrics``, found through ``PYTHONPATH`` like an installed package) appears in
``hpa-sim --json``, in ``hpa-report`` (JSON, report.md) and in the generated docs/metrics.md;
every key the tools print is declared in the table; docs/metrics.md is current.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from hpa_core.run_summary import run_summary
from hpa_core.setup_run import load_run, make_controller, make_guidance
from hpa_core.simulator import simulate

from hpa_core import metrics

ROOT = Path(__file__).resolve().parents[1]
GOLDEN = ROOT / "tests" / "golden"
PLUGIN = "hpa_test_metric_plugin"
NAME = "theta_span_rad"


def _plugin(tmp_path: Path) -> dict[str, str]:
    """Write the one-file metric plugin and its distribution metadata; the env to find it."""
    (tmp_path / f"{PLUGIN}.py").write_text(textwrap.dedent(f'''
        import numpy as np
        from hpa_core.metrics import ALL, BOTH, Metric


        def entries():
            return [Metric("{NAME}", "rad", "range max - min of the pitch angle (test plugin)",
                           columns=("theta",), controllers=ALL, tools=BOTH,
                           compute=lambda r: float(np.ptp(r.d["theta"])))]
    '''))
    dist = tmp_path / f"{PLUGIN}-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {PLUGIN}\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text(f"[hpa.metrics]\nspan = {PLUGIN}:entries\n")
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(tmp_path), *filter(None, [env.get("PYTHONPATH")])])
    return env


def test_a_metric_added_in_one_file_reaches_every_tool(tmp_path):
    env = _plugin(tmp_path)
    npz = tmp_path / "run.npz"
    sim = subprocess.run(["hpa-sim", "amplify_sine", "--duration", "0.3", "--json", "--save",
                          str(npz)], env=env, capture_output=True, text=True, timeout=300)
    assert sim.returncode == 0, sim.stderr
    out = json.loads(sim.stdout)
    theta = np.load(npz)["theta"]
    assert out[NAME] == pytest.approx(float(np.ptp(theta)), rel=1e-12) and out[NAME] > 0.0

    rep = subprocess.run(["hpa-report", str(GOLDEN / "amplify_sine_1s"), "-o", str(tmp_path / "r"),
                          "--json", "--no-figures"], env=env, capture_output=True, text=True,
                         timeout=300)
    assert rep.returncode == 0, rep.stderr
    value = json.loads(rep.stdout)[NAME]
    assert math.isfinite(value) and value > 0.0
    table = (tmp_path / "r" / "report.md").read_text()
    assert f"| `{NAME}` | {value:.6g} | rad | range max - min of the pitch angle" in table

    doc = subprocess.run([sys.executable, "-m", "hpa_core.metrics"], env=env, capture_output=True,
                         text=True, timeout=120)
    assert doc.returncode == 0, doc.stderr
    assert f"| `{NAME}` | rad | range max - min of the pitch angle (test plugin) | `theta` |" in doc.stdout
    # without the plugin the name is nowhere
    assert NAME not in metrics.units() and NAME not in (ROOT / "docs" / "metrics.md").read_text()


def test_a_plugin_name_clash_is_one_clear_error(tmp_path):
    env = _plugin(tmp_path)
    (tmp_path / f"{PLUGIN}.py").write_text(
        "from hpa_core.metrics import Metric\n"
        "def entries():\n    return [Metric('force_error_0', 'N', 'again')]\n")
    r = subprocess.run([sys.executable, "-m", "hpa_core.metrics"], env=env, capture_output=True,
                       text=True, timeout=120)
    assert r.returncode != 0 and "metric force_error_0: declared twice" in r.stderr


def test_the_docs_are_generated_from_the_table():
    assert (ROOT / "docs" / "metrics.md").read_text() == metrics.render(), \
        "regenerate: python -m hpa_core.metrics > docs/metrics.md"


def _declared(keys, tool):
    names = {m.name for m in metrics.metrics(tool)}
    return sorted(k for k in keys if k not in names and not (k.endswith("_reason")
                                                             and k[:-7] in names))


@pytest.mark.parametrize("scenario,kind", [("amplify_sine", "passive"), ("amplify_sine", "baseline"),
                                           ("hold", "none"), ("obstacle_push", "passive"),
                                           ("guide_circle", "passive")])
def test_every_sim_key_is_declared(scenario, kind):
    run = load_run(scenario, overrides={"controller.kind": kind})
    res = simulate(run.rig, run.scenario, run.loop, make_controller(run), make_guidance(run), duration=0.3)
    out = run_summary(run, res, run.kind)
    assert run.kind == kind
    assert _declared(out, "sim") == [], "declare it in hpa_core.metrics.METRICS"
    # every entry of this kind whose columns the run has, and that hpa-sim computes, is there
    # (the guidance figures need guidance; the report-only ones are not in hpa-sim)
    for m in metrics.metrics("sim"):
        if kind in m.controllers and m.columns and all(c in res.data for c in m.columns) \
                and "Guidance" not in m.group:
            assert m.name in out, m.name


@pytest.mark.parametrize("bag", ["amplify_sine_1s", "guide_circle_250ms", "hold_300ms"])
def test_every_report_key_is_declared(bag, tmp_path):
    from hpa_analysis.report import UNITS, report

    res = report(GOLDEN / bag, tmp_path / "r", figures=False)
    info = {"bag", "scenario", "controller_kind", "timing_mode", "config_source", "t0_ns",
            "samples_in_bag", "env_force_source", "ground_truth", "guidance", "missing", "topics",
            "figures", "report", "outdir", "notes", "report_html", "verdict"}
    assert _declared(set(res) - info, "report") == [], "declare it in hpa_core.metrics.METRICS"
    assert UNITS == metrics.units("report")


def test_sweep_labels_come_from_the_table():
    assert metrics.plot_label("port_supply_min_J") == "min supply ∫q̇ᵀ[(ρ+1)F_h+F_env] [J]"
    assert metrics.plot_label("pressure_peak_Pa") == "peak pressure [MPa]"
    assert metrics.plot_label("coordination_error_1") == "coordination_error_1 [m/s]"
    assert metrics.plot_label("not_a_metric") == "not_a_metric"


def test_passivity_figures_are_one_function():
    """hpa-sim's and hpa-report's passivity margins come from analysis.passivity_figures."""
    from hpa_core import analysis

    run = load_run("amplify_sine")
    res = simulate(run.rig, run.scenario, run.loop, make_controller(run), None, duration=0.3)
    out = run_summary(run, res, "passive")
    from hpa_core.setup_run import controller_model

    ps = analysis.storage_and_supply(res.t, res.data, run.controller,
                                     controller_model(run.rig, run.controller.model_error))
    figs = analysis.passivity_figures(res.t, ps)
    assert {k: out[k] for k in figs} == figs
    assert figs["passivity_margin_min_J"] == pytest.approx(float(np.min(ps["margin"])))
    assert figs["passivity_holds"] is (figs["passivity_margin_min_J"] >= 0.0)
