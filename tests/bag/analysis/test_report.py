"""hpa-report: metrics, figures and report.md from a bag.

* on the golden amplify_sine bag (CLI): the documented JSON keys, the PNG figures (non-blank),
  report.md linking them, metrics.json equal to the printed JSON;
* on the golden guidance bag: the PVFC and path metrics and the guidance figures;
* on a bag written from ``simulate()`` with a ground-truth topic: the report's metrics equal
  ``hpa_core.analysis.summary`` of the simulation (columns aligned, F_human = J_tipᵀ F_handle,
  ground truth and F_env used), and without it F_env is 0 and the report says so;
* progress on stderr; missing configuration is an error; docs/report.md documents every key.
"""

from __future__ import annotations

import io
import json
import math
import subprocess
from pathlib import Path

import numpy as np
import pytest
from hpa_analysis.columns import Progress, bag_columns
from hpa_analysis.report import UNITS, report
from hpa_bag.writer import BagWriter
from hpa_bag_tools.node_params import CUSTOM_DATA_KEY, parameters_yaml

from ..conftest import tool

ROOT = Path(__file__).resolve().parents[3]
GOLDEN = ROOT / "tests" / "golden"
HPA_REPORT = tool("hpa-report", "hpa_analysis.report")

INFO_KEYS = {"bag", "scenario", "controller_kind", "timing_mode", "config_source", "t0_ns",
             "samples_in_bag", "env_force_source", "ground_truth", "guidance", "missing",
             "topics", "figures", "report", "outdir", "notes", "verdict"}
PASSIVE_KEYS = {"samples", "duration_s", "coordination_error_0", "coordination_error_1",
                "force_error_0", "force_error_1", "amplification_error_0",
                "amplification_error_1", "amplification_target", "rendered_gain_0",
                "rendered_gain_1", "raw_force_ratio_0", "raw_force_ratio_1", "supply_min_J",
                "human_force_rms_0", "human_force_rms_1",
                "apparent_inertia_0", "apparent_inertia_1", "passivity_margin_min_J",
                "passivity_margin_final_J", "passivity_margin_min_t_s", "passivity_holds",
                "c2_J", "dissipation_min_J", "pressure_max_Pa", "pressure_min_Pa"}
GUIDANCE_KEYS = {"pvfc_velocity_error_0", "pvfc_velocity_error_1", "pvfc_velocity_error_F",
                 "pvfc_beta_mean", "radial_error_rms", "radial_error_max", "radial_error_settle_s"}


def assert_png_drawn(path: Path) -> None:
    import matplotlib.image as mpimg

    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", path
    img = mpimg.imread(path)
    assert img.shape[0] > 200 and img.shape[1] > 400, (path, img.shape)
    rgb = img[..., :3]
    inked = np.mean(np.any(rgb < 0.9, axis=-1))
    assert inked > 0.02, f"{path.name} looks blank ({inked:.3%} drawn)"


def test_report_cli_on_golden_amplify(tmp_path):
    out = tmp_path / "rep"
    p = subprocess.run([*HPA_REPORT, str(GOLDEN / "amplify_sine_1s"), "-o", str(out), "--json"],
                       capture_output=True, text=True, timeout=180)
    assert p.returncode == 0, p.stderr
    res = json.loads(p.stdout)
    assert INFO_KEYS | PASSIVE_KEYS <= set(res), sorted(INFO_KEYS | PASSIVE_KEYS - set(res))
    assert res["scenario"] == "amplify_sine" and res["controller_kind"] == "passive"
    assert res["timing_mode"] == "lockstep" and res["samples"] == 1000
    # the plant publishes /hpa/sim/ground_truth: true state and F_env are used
    assert res["env_force_source"] == "ground_truth" and res["guidance"] is False
    assert {"F_env_0", "F_env_1", "theta", "F_human_0"} <= set(res["ground_truth"])
    assert res["passivity_holds"] is True and res["passivity_margin_min_J"] >= 0
    assert res["amplification_target"] == 7.0
    # by (11) F_a − G + M_v q̈_v renders ρ F_human (ρ = 7; 1 s of ground truth)
    assert res["rendered_gain_0"] == pytest.approx(7.0, rel=0.05)
    assert res["rendered_gain_1"] == pytest.approx(7.0, rel=0.05)
    assert res["coordination_error_0"] > 0 and res["force_error_1"] > 0
    assert json.loads((out / "metrics.json").read_text()) == res
    figs = set(res["figures"])
    assert {"fig6_7_coordination.png", "passivity.png", "passivity_margin.png",
            "tip_path.png"} <= figs, figs
    md = (out / "report.md").read_text()
    assert any("ground truth from /hpa/sim/ground_truth" in n for n in res["notes"])
    assert "ground truth from /hpa/sim/ground_truth" in md
    for name in figs:
        assert f"]({name})" in md, name
        assert_png_drawn(out / name)
    assert "| `coordination_error_0` |" in md


def test_report_text_output_and_default_outdir(tmp_path):
    import shutil

    bag = tmp_path / "hold"
    shutil.copytree(GOLDEN / "hold_300ms", bag)
    p = subprocess.run([*HPA_REPORT, str(bag), "--no-figures"], capture_output=True, text=True,
                       timeout=120)
    assert p.returncode == 0, p.stderr
    assert "passivity_margin_min_J" in p.stdout and "note: ground truth from" in p.stdout
    assert (tmp_path / "hold_report" / "report.md").is_file()
    res = json.loads((tmp_path / "hold_report" / "metrics.json").read_text())
    assert res["figures"] == [] and res["scenario"] == "hold"


def test_report_on_golden_guidance_bag(tmp_path):
    res = report(GOLDEN / "guide_circle_250ms", tmp_path / "g")
    assert GUIDANCE_KEYS <= set(res), sorted(GUIDANCE_KEYS - set(res))
    assert res["guidance"] is True
    # the run starts 0.05 m outside the circle (config/scenarios/guide_circle.yaml)
    assert res["radial_error_settle_s"] == pytest.approx(0.125, abs=1e-3)  # half of 0.25 s
    assert res["radial_error_max"] == pytest.approx(0.05, abs=0.005)
    assert 0.0 < res["radial_error_rms"] <= res["radial_error_max"]
    assert res["pvfc_beta_mean"] > 0
    assert "min_obstacle_clearance" not in res  # obstacles are off in guide_circle
    figs = set(res["figures"])
    assert {"fig8_10_tip_path.png", "fig9_pvfc_velocity.png", "guidance_errors.png"} <= figs
    for name in figs:
        assert_png_drawn(tmp_path / "g" / name)


def _bag_from_simulation(path: Path, ground_truth: bool, duration: float = 1.0,
                         scenario: str = "amplify_sine", payload: float = 1.5,
                         overrides: dict | None = None):
    """Write the messages the nodes would exchange in a lock-step run of ``simulate()``."""
    from hpa_core.params import flatten
    from hpa_core.sensors import Measurement
    from hpa_core.setup_run import load_run, make_controller, make_guidance
    from hpa_core.simulator import simulate
    from hpa_ros.convert import (
        controller_state,
        flow_command,
        labelled,
        measurement_to_msgs,
        ns_to_time,
        sample_stamp_ns,
    )

    extra = path.parent / "payload.yaml"
    extra.write_text("/**:\n  ros__parameters:\n    scenario:\n      environment:\n"
                     f"        payload_mass: {payload}\n")
    run = load_run(scenario, [extra], overrides)
    res = simulate(run.rig, run.scenario, run.loop, make_controller(run), make_guidance(run),
                   duration=duration)
    d = res.data
    assert np.max(np.abs(d["F_env_0"])) + np.max(np.abs(d["F_env_1"])) > 1.0  # payload weight
    flat = flatten(run.tree)
    flat.update({"controller.kind": "scenario", "timing.mode": "lockstep"})
    custom = {CUSTOM_DATA_KEY: parameters_yaml({"/hpa/controller": flat})}
    ctrl_names = [k[5:] for k in d if k.startswith("ctrl_")]
    guide_names = [k[6:] for k in d if k.startswith("guide_")]
    gt_names = ["theta", "x", "theta_dot", "x_dot", "P_theta", "P_m1", "P_m2", "F_handle_X",
                "F_handle_Y", "F_human_0", "F_human_1", "F_env_0", "F_env_1"]
    rate = run.loop.rate
    with BagWriter(path, custom_data=custom) as bag:
        for k in range(len(res.t)):
            ns = sample_stamp_ns(k, rate)
            stamp = ns_to_time(ns)
            m = Measurement(res.t[k], (d["meas_theta"][k], d["meas_x"][k]),
                            (d["meas_theta_dot"][k], d["meas_x_dot"][k]),
                            (d["meas_P_theta"][k], d["meas_P_rod"][k], d["meas_P_m1"][k],
                             d["meas_P_m2"][k]), (d["meas_F_X"][k], d["meas_F_Y"][k]))
            js, pr, wr = measurement_to_msgs(m, stamp, (d["ctrl_F_a_0"][k], d["ctrl_F_a_1"][k]))
            for topic, msg in (("/hpa/joint_states", js), ("/hpa/pressures", pr),
                               ("/hpa/handle_wrench", wr)):
                bag.write_message(topic, msg, ns)
            bag.write_message("/hpa/controller_state", controller_state(
                stamp, {n: float(d["ctrl_" + n][k]) for n in ctrl_names}), ns)
            bag.write_message("/hpa/flow_command", flow_command(
                stamp, d["Q_theta_cmd"][k], d["Q_x_cmd"][k]), ns)
            if guide_names:
                bag.write_message("/hpa/guidance_state", labelled(
                    stamp, guide_names, [float(d["guide_" + n][k]) for n in guide_names]), ns)
            if ground_truth:
                bag.write_message("/hpa/sim/ground_truth", labelled(
                    stamp, gt_names, [float(d[n][k]) for n in gt_names]), ns)
    return run, res


def test_verdict_opens_the_report_and_check_gates_on_it(tmp_path):
    """NOT PASSIVE and --check 1 for a run that returns energy; PASSIVE and 0 for one that does not.

    Returns energy: the contact case of docs/robustness.md (the person moves the tip into a
    wall, two samples of delay, the layer off), which starts at rest (c² ≈ 0: the allowance
    hides nothing). Does not: guide_circle with one sample of delay and the layer on (0 J).
    """
    from hpa_core.delay_margin import CONTACT

    cases = (("off", "amplify_sine", {**CONTACT, "scenario.operator.stiffness": 1000.0,
                                      "controller.passivity_layer.enabled": False,
                                      "scenario.sim.sensor_delay": 2}, 1, 2.5),
             ("on", "guide_circle", {"controller.passivity_layer.enabled": True,
                                     "scenario.sim.sensor_delay": 1}, 0, 2.0))
    for name, scen, ov, code, dur in cases:
        bag = tmp_path / f"layer_{name}"
        _bag_from_simulation(bag, ground_truth=True, duration=dur, scenario=scen, payload=1.5,
                             overrides=ov)
        p = subprocess.run([*HPA_REPORT, str(bag), "--no-figures", "--check", "--html",
                            "-o", str(tmp_path / f"rep_{name}")],
                           capture_output=True, text=True, timeout=180)
        assert p.returncode == code, (p.stdout, p.stderr)
        first = p.stdout.splitlines()[0]
        md = (tmp_path / f"rep_{name}" / "report.md").read_text().splitlines()
        html = (tmp_path / f"rep_{name}" / "report.html").read_text()
        want = "PASSIVE: (57) holds" if code == 0 else "NOT PASSIVE: (57) fails"
        assert want in first and want in md[2] and want in html
        assert "worst margin" in first and "energy handed to the person" in first
        assert ("passivity layer active on" in first) == (name == "on")
        if code:
            assert "check failed" in p.stderr


def test_verdict_names_the_energy_handed_to_the_person():
    from hpa_analysis.report import verdict

    v = verdict({"supply_min_J": 0.0, "human_energy_min_J": 0.0})["verdict"]
    assert "energy handed to the person 0 J" in v  # not "-0"
    v = verdict({"supply_min_J": 0.0, "human_energy_min_J": -0.25})["verdict"]
    assert "energy handed to the person 0.25 J" in v
    assert "handed" not in verdict({"supply_min_J": 0.0})["verdict"]  # not known: not said


def test_report_equals_simulation_summary_with_ground_truth(tmp_path):
    from hpa_core.analysis import summary

    run, res = _bag_from_simulation(tmp_path / "sim", ground_truth=True)
    expected = summary(res.t, res.data, run.controller, run.rig)
    got = report(tmp_path / "sim", tmp_path / "rep", figures=False)
    assert got["env_force_source"] == "ground_truth"
    assert set(got["ground_truth"]) >= {"F_env_0", "F_env_1", "theta", "F_human_0"}
    for key, value in expected.items():
        if isinstance(value, float) and math.isnan(value):  # not defined: null in the report
            assert got[key] is None and got[f"{key}_reason"], key
            continue
        assert got[key] == pytest.approx(value, rel=1e-9, abs=1e-12), key
    assert not any("taken as 0" in n for n in got["notes"])


def test_obstacle_report_equals_simulation(tmp_path):
    from hpa_core.analysis import guidance_metrics

    run, res = _bag_from_simulation(tmp_path / "sim", ground_truth=True, duration=0.6,
                                    scenario="obstacle_push")
    got = report(tmp_path / "sim", tmp_path / "rep")
    expected = guidance_metrics(res.t, res.data, None)
    assert got["min_obstacle_clearance"] == pytest.approx(expected["min_obstacle_clearance"])
    assert got["min_obstacle_clearance"] > 0 and got["obstacle_penetrated"] is False
    assert "pvfc_velocity_error_0" not in got  # PVFC is off in obstacle_push
    assert 0.0 <= got["min_obstacle_clearance_t_s"] <= 0.6
    assert "guidance_errors.png" in got["figures"] and "fig8_10_tip_path.png" in got["figures"]
    assert_png_drawn(tmp_path / "rep" / "guidance_errors.png")


def test_columns_without_ground_truth_are_the_measurements(tmp_path):
    from hpa_core.arm import Arm, mtv2

    _, res = _bag_from_simulation(tmp_path / "sim", ground_truth=False, duration=0.2)
    bc = bag_columns(tmp_path / "sim")
    d = res.data
    assert len(bc) == len(res.t) and bc.t0_ns == 0
    np.testing.assert_array_equal(bc["theta"], d["meas_theta"])
    np.testing.assert_array_equal(bc["P_m2"], d["meas_P_m2"])
    np.testing.assert_array_equal(bc["F_handle_Y"], d["meas_F_Y"])
    np.testing.assert_array_equal(bc["Q_x_cmd"], d["Q_x_cmd"])
    np.testing.assert_array_equal(bc["ctrl_W"], d["ctrl_W"])
    # F_human = J_tip(q_measured)^T F_handle, bit for bit what the controller computed
    np.testing.assert_array_equal(bc["F_human_0"], d["ctrl_F_human_0"])
    k = 57
    fh = mtv2(Arm.J_tip_f(d["meas_theta"][k], d["meas_x"][k]), (d["meas_F_X"][k], d["meas_F_Y"][k]))
    assert (bc["F_human_0"][k], bc["F_human_1"][k]) == fh
    assert bc.env_force_source == "assumed_zero"
    assert not np.any(bc["F_env_0"]) and not np.any(bc["F_env_1"])
    assert any("taken as 0" in n for n in bc.notes)
    np.testing.assert_allclose(bc.t, res.t, rtol=0, atol=1e-15)


def test_progress_on_stderr(tmp_path):
    # a tqdm bar since the newcomer issue (was: a line per 10 %)
    buf = io.StringIO()
    prog = Progress(200, "reading", enabled=True, stream=buf)
    for i in range(1, 201):
        prog.update(i)
    prog.finish()
    out = buf.getvalue()
    assert "reading" in out and "100%" in out and "200/200" in out
    quiet = io.StringIO()
    Progress(200, stream=quiet).update(200)  # short bag: silent by default
    assert quiet.getvalue() == ""
    quiet = io.StringIO()
    Progress(10**6, stream=quiet).update(10)  # long bag, but not a terminal: silent
    assert quiet.getvalue() == ""


def test_progress_printed_for_a_bag(tmp_path, capfd):
    bag_columns(GOLDEN / "hold_300ms", progress=True, progress_label="hpa-report: reading bag")
    err = capfd.readouterr().err
    assert "hpa-report: reading bag: 100%" in err and "1800/1800" in err


def test_missing_configuration_is_an_error(tmp_path):
    _bag_from_simulation(tmp_path / "sim", ground_truth=False, duration=0.05)
    meta = tmp_path / "sim" / "metadata.yaml"
    import yaml

    doc = yaml.safe_load(meta.read_text())
    doc["rosbag2_bagfile_information"]["custom_data"] = None
    meta.write_text(yaml.safe_dump(doc))
    p = subprocess.run([*HPA_REPORT, str(tmp_path / "sim"), "-o", str(tmp_path / "r")],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and "--scenario" in p.stderr


@pytest.mark.parametrize("tool_cmd", [HPA_REPORT, tool("hpa-replay-check", "hpa_analysis.replay")],
                         ids=["hpa-report", "hpa-replay-check"])
def test_bad_override_or_params_file_is_one_line(tool_cmd, tmp_path):
    name = "hpa-report" if tool_cmd is HPA_REPORT else "hpa-replay-check"
    bag = str(GOLDEN / "hold_300ms")
    bad = tmp_path / "bad.yaml"
    bad.write_text("/**:\n  ros__parameters:\n    controler: {rho: 3.0}\n")
    cases = [(["-p", "controller.rho:=seven"], "controller.rho: expected a number, got 'seven' (from -p)"),
             (["--params-file", str(bad)],
              f"controler.rho: unknown parameter (did you mean controller.rho?) (from {bad})")]
    for extra, line in cases:
        p = subprocess.run([*tool_cmd, bag, "-o", str(tmp_path / "r"), *extra]
                           if name == "hpa-report" else [*tool_cmd, bag, *extra],
                           capture_output=True, text=True, timeout=120)
        out = (p.stderr if name == "hpa-report" else p.stdout).strip()  # replay: the human stream
        assert p.returncode == 2, (p.stdout, p.stderr)
        assert "Traceback" not in p.stderr + p.stdout and len(out.splitlines()) == 1, out
        assert out.startswith(f"{name}: ") and out.endswith(line), out


def test_docs_describe_every_key():
    doc = (ROOT / "docs" / "report.md").read_text()
    for key in [*UNITS, *INFO_KEYS]:
        assert f"`{key}`" in doc, key


def test_html_report_is_self_contained(tmp_path):
    """--html: one file whose images are the report's PNGs, inlined; no link leaves the file."""
    import base64
    from html.parser import HTMLParser

    out = tmp_path / "rep"
    r = subprocess.run([*HPA_REPORT, str(GOLDEN / "hold_300ms"), "-o", str(out),
                        "--html"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "report.html" in r.stdout

    class Collect(HTMLParser):
        def __init__(self):
            super().__init__()
            self.srcs, self.hrefs, self.cells = [], [], []

        def handle_starttag(self, tag, attrs):
            a = dict(attrs)
            if tag == "img":
                self.srcs.append(a["src"])
            if "href" in a:
                self.hrefs.append(a["href"])

        def handle_data(self, data):
            self.cells.append(data)

    page = Collect()
    page.feed((out / "report.html").read_text())
    pngs = sorted(p.read_bytes() for p in out.glob("*.png"))
    assert pngs and not page.hrefs
    assert all(s.startswith("data:image/png;base64,") for s in page.srcs)
    assert sorted(base64.b64decode(s.split(",", 1)[1]) for s in page.srcs) == pngs
    metrics = json.loads((out / "metrics.json").read_text())
    assert "passivity_margin_min_J" in page.cells and metrics["scenario"] in " ".join(page.cells)


def _coverage(values: dict[str, str], counts: dict[str, int]):
    from types import SimpleNamespace

    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    from hpa_analysis.report import controller_coverage, loop_statuses
    from hpa_core.wire import CONTROLLER_LOOP_STATUS

    arr = DiagnosticArray(status=[DiagnosticStatus(name="hpa_controller: loop", values=[
        KeyValue(key=k, value=v) for k, v in values.items()])])
    reader = SimpleNamespace(topics={"/diagnostics": None},
                messages=lambda topics: [SimpleNamespace(topic="/diagnostics", log_time_ns=0, msg=arr)])
    return controller_coverage(loop_statuses(reader)[CONTROLLER_LOOP_STATUS], SimpleNamespace(counts=counts))


def test_missing_controller_states_are_explained_from_the_controllers_own_counts():
    """A real-time bag with fewer controller_state than plant samples says why: never
    answered, answered without a subscriber, or published and lost before the recorder."""
    counts = {"/hpa/joint_states": 5000, "/hpa/controller_state": 4600}
    line = _coverage({"samples answered": "4694", "controller_state published": "4690",
                      "controller_state not published (no subscriber)": "4"}, counts)
    assert "the plant published 5000 samples, the controller answered 4694" in line
    assert "published 4690 controller_state (4 answered while nobody subscribed)" in line
    assert "90 published but not recorded" in line and "306 samples never answered" in line
    complete = _coverage({"samples answered": "4600", "controller_state published": "4600"},
                         counts)
    assert "not recorded" not in complete and "400 samples never answered" in complete
    assert _coverage({"rate achieved [Hz]": "1000"}, counts) is None  # no counts: no claim


def test_loop_delay_from_the_recorded_diagnostics():
    """hpa-report shows the measured loop delay: the rig's command ages (its cumulative
    counts, the last status) and the controller's sample ages (median of the windows'
    medians, the largest p95 and max), beside the tuning's delay margin."""
    from hpa_analysis.report import loop_delay

    plant = [{"command age 0 periods (answer to the previous sample)": "10",
              "command age 1 period": "0", "command age >= 2 periods": "0",
              "command none (zero flow)": "0"},
             {"command age 0 periods (answer to the previous sample)": "900",
              "command age 1 period": "60", "command age >= 2 periods": "30",
              "command none (zero flow)": "10"}]
    ctrl = [{"command age samples": "0", "command age median [ms]": "0.000",
             "command age p95 [ms]": "0.000", "command age max [ms]": "0.000"},
            *({"command age samples": "1000", "command age median [ms]": f"{m:.3f}",
               "command age p95 [ms]": f"{p:.3f}", "command age max [ms]": f"{x:.3f}",
               "delay margin of the tuning [ms]": "1.250"}
              for m, p, x in ((0.2, 0.6, 3.0), (0.3, 0.9, 12.0), (0.25, 0.7, 4.0)))]
    d = loop_delay(plant, ctrl)
    assert d["periods"] == {"0": 900, "1": 60, ">=2": 30, "none": 10}
    assert d["age0_fraction"] == pytest.approx(0.9)
    assert d["controller_median_ms"] == pytest.approx(0.25)  # the window with no sample: out
    assert d["controller_p95_ms"] == pytest.approx(0.9) and d["controller_max_ms"] == 12.0
    assert d["delay_margin_ms"] == 1.25
    assert "0 periods 90.0 %, 1 period 6.0 %, ≥ 2 3.0 %, none (zero flow) 1.0 %" in d["text"]
    assert "median 0.250 ms, worst-window p95 0.900 ms, max 12.000 ms" in d["text"]
    assert loop_delay([], []) is None
    # lock-step: the rig counts no ages (every command answers its own sample)
    zero = [{k: "0" for k in plant[0]}]
    assert loop_delay(zero, []) is None
