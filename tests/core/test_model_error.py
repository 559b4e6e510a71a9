"""controller.model_error: the controller's model of the rig, and the summary of every run."""

import dataclasses as dc

import pytest
from hpa_core.config import ModelErrorParams
from hpa_core.params import ConfigError
from hpa_core.robustness import perturbed_model
from hpa_core.run_summary import run_summary
from hpa_core.setup_run import controller_model, load_run, make_controller
from hpa_core.simulator import simulate


def test_exact_model_is_the_rig(amplify_run):
    assert amplify_run.controller.model_error.is_exact()
    assert make_controller(amplify_run, "passive").model is amplify_run.rig


def test_factors_scale_the_named_values(rig):
    m = controller_model(rig, ModelErrorParams(inertia=1.2, bulk_modulus=0.5, volumes=2.0, flow_gain=0.9))
    assert m.arm.I_0 == pytest.approx(1.2 * rig.arm.I_0) and m.arm.m_x == pytest.approx(1.2 * rig.arm.m_x)
    assert m.fluid.E_l == pytest.approx(0.5 * rig.fluid.E_l)
    assert m.cylinder.V_10 == pytest.approx(2 * rig.cylinder.V_10)
    assert m.motor.V_m == pytest.approx(2 * rig.motor.V_m)
    assert m.cylinder.A_1 == pytest.approx(0.9 * rig.cylinder.A_1)
    assert m.motor.D_m == pytest.approx(0.9 * rig.motor.D_m)
    assert m.cylinder.A_2 == rig.cylinder.A_2 and m.arm.J_m == rig.arm.J_m  # the rest untouched
    assert m.transformer == rig.transformer and m.valve == rig.valve
    lag = controller_model(rig, ModelErrorParams(transformer_lag=0.5, valve_bandwidth=2.0))
    assert lag.transformer.tau == pytest.approx(0.5 * rig.transformer.tau)
    assert lag.valve.omega_n == pytest.approx(2.0 * rig.valve.omega_n) and lag.arm == rig.arm
    assert perturbed_model(rig, 0.2, -0.1) == controller_model(
        rig, ModelErrorParams(inertia=1.2, bulk_modulus=0.8, volumes=1.2, flow_gain=0.9))


def test_model_error_from_config_reaches_the_controller(tmp_path):
    f = tmp_path / "err.yaml"
    f.write_text("/**:\n  ros__parameters:\n    controller:\n      model_error: {flow_gain: 1.2}\n")
    run = load_run("amplify_sine", [f])
    ctrl = make_controller(run, "baseline")
    assert ctrl.model.motor.D_m == pytest.approx(1.2 * run.rig.motor.D_m)
    with pytest.raises(ConfigError, match="controller.model_error"):
        controller_model(run.rig, ModelErrorParams(flow_gain=0.5))  # A_1 below A_2
    with pytest.raises(ConfigError, match=r"^controller.model_error.inertia"):
        load_run("amplify_sine", overrides={"controller.model_error.inertia": 0.0})


def test_summary_of_a_baseline_run_has_stability_and_passivity(amplify_run):
    run = dc.replace(amplify_run, loop=dc.replace(amplify_run.loop, duration=0.3))
    res = simulate(run.rig, run.scenario, run.loop, make_controller(run, "baseline"))
    out = run_summary(run, res, "baseline")
    assert out["stable"] is True and out["passive"] is True and out["finite"] is True
    assert out["speed_max"] < 1.0 and out["static_error_bound_J"] < 1e-6
    assert "passivity_margin_min_J" not in out  # the storage function is the passive controller's
