"""Invalid configuration: every node exits with code 2 and one line naming the parameter.

Every ``--params-file`` and ``-p`` goes through the core's loader (hpa_core.loader), so a
name no node knows, or a value of the wrong type in any section, stops every node, and the
line names the file it is in (or ``-p``).
"""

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


def one_error_line(r, node: str) -> str:
    """The one stderr line of a node that stopped on its configuration."""
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert "Traceback" not in r.stderr
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, r.stderr  # printed once, not also by the node's logger
    assert lines[0].startswith(f"{node}: invalid parameter "), lines[0]
    assert "ready" not in r.stdout
    return lines[0]


@pytest.mark.parametrize(("text", "name", "needle"), [
    ("arm:\n      I_0: 0.0\n", "arm.I_0", "outside the allowed range (0, 1000]"),  # open bound
    ("arm:\n      I_0: heavy\n", "arm.I_0", "expected a number"),
    ("arm:\n      I_0_typo: 1.0\n", "arm.I_0_typo", "unknown parameter (did you mean arm.I_0?)"),
    ("controler:\n      rho: 3.0\n", "controler.rho", "unknown parameter"),  # a section typo
    ("controller:\n      rho: seven\n", "controller.rho", "expected a number"),  # not mounted
])
def test_params_file_with_a_wrong_value(text, name, needle, ros_env, tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("/**:\n  ros__parameters:\n    " + text)
    args = ros_args("hold")
    args += ["--params-file", str(bad), "-p", "plant.wait_subscribers:=0",
             "-p", "loop.duration:=0.01"]
    line = one_error_line(run([exe("hpa-plant"), *args], ros_env), "hpa-plant")
    assert f"invalid parameter {name}: " in line and needle in line, line
    assert line.endswith(f"(from {bad})"), line
    assert line.count(f"{name}:") == 1, line  # the name once, not twice


@pytest.mark.parametrize("node", NODES)
@pytest.mark.parametrize(("override", "name", "needle"), [
    ("controller.rho:=seven", "controller.rho", "expected a number, got 'seven'"),
    ("controler.rho:=7.0", "controler.rho", "unknown parameter (did you mean controller.rho?)"),
    ("plant.wait_subscriber:=0", "plant.wait_subscriber",
     "unknown parameter (did you mean plant.wait_subscribers?)"),
])
def test_bad_override_stops_every_node(node, override, name, needle, ros_env):
    line = one_error_line(run([exe(node), *ros_args("guide_circle", override)], ros_env), node)
    assert line == f"{node}: invalid parameter {name}: {needle} (from -p)", line


def test_node_specific_file_sections_apply_to_their_node_only(ros_env, tmp_path):
    f = tmp_path / "other.yaml"  # a bad value for another node: not this node's business
    f.write_text("/hpa/controller:\n  ros__parameters:\n    arm:\n      I_0: heavy\n")
    args = ros_args("hold") + ["--params-file", str(f), "-p", "plant.wait_subscribers:=0",
                               "-p", "loop.duration:=0.01"]
    assert run([exe("hpa-plant"), *args], ros_env).returncode == 0
    line = one_error_line(run([exe("hpa-controller"), *args], ros_env), "hpa-controller")
    assert "arm.I_0: expected a number" in line and line.endswith(f"(from {f})")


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
