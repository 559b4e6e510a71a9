"""hpa-sim and hpa-bench command lines: JSON output, figures, clear config errors."""

import json
import textwrap

import pytest
from hpa_tools.core_bench import bench_main
from hpa_tools.sim_cli import sim_main


def test_sim_json_has_the_documented_keys(capsys, tmp_path):
    assert sim_main(["amplify_sine", "--duration", "0.5", "--json", "--plot", str(tmp_path)]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("coordination_error_0", "amplification_error_1", "apparent_inertia_0",
                "passivity_margin_min_J", "real_time_factor", "finite", "figures"):
        assert key in out, key
    assert out["finite"] is True
    # file names carry the scenario (interface change: was fig6_7_coordination.png)
    assert (tmp_path / "amplify_sine_fig6_7_coordination.png").stat().st_size > 10_000


def test_sim_plot_default_folder_and_names_per_scenario(capsys, tmp_path, monkeypatch):
    """--plot alone writes under runs/figures; two scenarios in one folder keep their files."""
    monkeypatch.chdir(tmp_path)
    assert sim_main(["guide_circle", "--duration", "0.3", "--json", "--plot"]) == 0
    first = set(json.loads(capsys.readouterr().out)["figures"])
    assert sim_main(["obstacle_push", "--duration", "0.3", "--json", "--plot"]) == 0
    second = set(json.loads(capsys.readouterr().out)["figures"])
    assert first and second and not first & second
    written = {p.name for p in (tmp_path / "runs" / "figures").iterdir()}
    assert {"guide_circle_fig8_10_tip_path.png", "obstacle_push_fig8_10_tip_path.png"} <= written
    assert all(p.startswith("runs/figures/") for p in first | second)


def test_sim_guidance_metrics(capsys):
    assert sim_main(["guide_circle", "--duration", "1.0", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert {"pvfc_velocity_error_0", "pvfc_velocity_error_F", "radial_error_rms"} <= set(out)


def test_sim_bad_config_names_the_parameter(capsys, tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(textwrap.dedent("""
        /**:
          ros__parameters:
            controller:
              sigma: -3.0
    """))
    assert sim_main(["hold", "--params-file", str(bad)]) == 2
    assert "controller.sigma" in capsys.readouterr().err
    assert sim_main(["no_such_scenario"]) == 2


@pytest.mark.parametrize(("body", "line"), [
    ("controler:\n  rho: 3.0", "controler.rho: unknown parameter (did you mean controller.rho?)"),
    ("controller:\n  rho: seven", "controller.rho: expected a number, got 'seven'"),
    ("arm:\n  I_0_typo: 1.0", "arm.I_0_typo: unknown parameter (did you mean arm.I_0?)"),
])
def test_sim_unknown_or_mistyped_parameter_is_one_line_naming_the_file(capsys, tmp_path, body, line):
    bad = tmp_path / "bad.yaml"
    text = "/**:\n  ros__parameters:\n" + textwrap.indent(body, "    ") + "\n"
    bad.write_text(text)
    assert sim_main(["hold", "--params-file", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err == f"hpa-sim: {line} (from {bad})\n", err


def test_sim_accepts_node_settings_in_a_shared_file(capsys, tmp_path):
    f = tmp_path / "suite.yaml"  # one file for the suite and the simulator
    f.write_text("/**:\n  ros__parameters:\n    timing: {mode: realtime}\n"
                 "    plant: {wait_subscribers: 0}\n    loop: {duration: 0.01}\n")
    assert sim_main(["hold", "--params-file", str(f), "--json"]) == 0


def test_bench_json(capsys):
    assert bench_main(["--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["controller_step_us"] > 0 and out["simulator_real_time_factor"] > 0
    assert out["storage_W_us"] > 0 and out["controller_step_python_us"] > 0
    # the step is also timed where the passivity layer acts (three samples of delay), and
    # beside it where the lead keeps the layer mostly idle and where the layer is off
    assert out["controller_step_layer_acting_active"] > 0.9
    assert out["controller_step_layer_acting_led_active"] < 0.2
    assert out["controller_step_delayed_layer_off_active"] == 0.0
    assert out["controller_step_layer_acting_led_lead_ms"] == pytest.approx(3.25)  # 3 + ¼ sample
    assert out["controller_step_layer_acting_us"] > 0


def test_sim_p_overrides_a_parameter_and_names_a_bad_one(capsys):
    """``-p name:=value`` as ros2 run's: applied after the files; a bad one is one line."""
    assert sim_main(["hold", "--json", "-p", "loop.duration:=0.1",
                     "-p", "loop.rate:=500.0"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["samples"] == 50  # 0.1 s at 500 Hz
    for bad, text in ((["-p", "controller.rho:=-3"], "controller.rho: -3"),
                      (["-p", "nonsense"], "expected name:=value"),
                      (["-p", "controler.rho:=3"], "did you mean controller.rho?")):
        assert sim_main(["hold", *bad]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and text in err[0] and err[0].startswith("hpa-sim: "), err

