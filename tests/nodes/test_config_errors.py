"""Invalid configuration: every node exits with code 2 and a message naming the parameter."""

from __future__ import annotations

import subprocess

import pytest

from .conftest import exe, ros_args

pytestmark = pytest.mark.integration

NODES = ("hpa-plant", "hpa-controller", "hpa-guidance")


def run(cmd, env, timeout=60):
    return subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=timeout,
                          stdin=subprocess.DEVNULL)


@pytest.mark.parametrize("node", NODES)
def test_out_of_range_override_names_the_parameter(node, ros_env):
    r = run([exe(node), *ros_args("guide_circle", "arm.I_0:=-1.0")], ros_env)
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert "arm.I_0" in r.stderr
    assert "outside the allowed range" in r.stderr
    assert "Traceback" not in r.stderr
    assert "ready" not in r.stdout


@pytest.mark.parametrize(("text", "needle"), [
    ("arm:\n      I_0: 0.0\n", "outside the allowed range (0, 1000]"),  # open bound: the core
    ("arm:\n      I_0: heavy\n", "expected a number"),
    ("arm:\n      I_0_typo: 1.0\n", None),                           # unknown keys are ignored
])
def test_params_file_with_a_wrong_value(text, needle, ros_env, tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("/**:\n  ros__parameters:\n    " + text)
    args = ros_args("hold")
    args += ["--params-file", str(bad), "-p", "plant.wait_subscribers:=0",
             "-p", "scenario.sim.duration:=0.01"]
    r = run([exe("hpa-plant"), *args], ros_env)
    if needle is None:
        assert r.returncode == 0, r.stderr
        return
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert "invalid parameter arm.I_0" in r.stderr and needle in r.stderr
    assert r.stderr.count("arm.I_0") == 1, r.stderr  # the name once, not twice
    assert "Traceback" not in r.stderr


@pytest.mark.parametrize(("node", "override", "name"), [
    ("hpa-plant", "timing.mode:=fast", "timing.mode"),
    ("hpa-plant", "scenario.sim.substeps:=0", "scenario.sim.substeps"),
    ("hpa-controller", "controller.M_v:=[1.0, 2.0, 3.0, 1.0]", "controller.M_v"),  # not SPD
    ("hpa-controller", "controller.kind:=magic", "controller.kind"),
    ("hpa-guidance", "guidance.E_bar:=1.0e-9", "guidance.E_bar"),  # checked by Guidance()
])
def test_core_validation_names_the_parameter(node, override, name, ros_env):
    r = run([exe(node), *ros_args("guide_circle", override)], ros_env)
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert f"invalid parameter {name}" in r.stderr
    assert r.stderr.count(f"{name}:") == 1, r.stderr
    assert "Traceback" not in r.stderr


def test_missing_required_parameter(ros_env):
    # no rig.yaml: every rig parameter is required
    r = run([exe("hpa-plant"), "--ros-args", "--params-file", "config/scenarios/hold.yaml"],
            ros_env)
    assert r.returncode == 2
    assert "missing required parameter" in r.stderr and "arm." in r.stderr


@pytest.mark.parametrize("node", NODES)
def test_help_lists_the_parameters(node, ros_env):
    r = run([exe(node), "--help"], ros_env)
    assert r.returncode == 0
    assert "timing.mode" in r.stdout and "arm.I_0 [kg*m^2]" in r.stdout
    assert f"ros2 run hpa_{node[4:]}_node {node}" in r.stdout
