"""CI check: colcon builds the ament_python packages as a ROS 2 install would (once per test
run, a module fixture), an installed executable runs from the install tree (lib/<pkg>/) with a
clear config error, a copy of ``install/`` alone runs with no source tree and no $HPA_CONFIG
(the configuration from share/hpa_core/config through the ament index), and the launch file
names only packages, executables and parameter files that the install tree has."""

from __future__ import annotations

import ast
import os
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from .conftest import ROOT

pytestmark = [pytest.mark.colcon, pytest.mark.integration]

PACKAGES = ("hpa_core", "hpa_ros", "hpa_plant_node", "hpa_controller_node", "hpa_guidance_node",
            "hpa_description", "hpa_bag", "hpa_bag_tools", "hpa_analysis", "hpa_bringup",
            "hpa_sweep", "hpa_udp", "hpa_driver_check", "hpa_driver", "hpa_tools", "hpa_procs")
EXECUTABLES = (("hpa_tools", "hpa-sim"), ("hpa_plant_node", "hpa-plant"),
               ("hpa_controller_node", "hpa-controller"), ("hpa_guidance_node", "hpa-guidance"),
               ("hpa_bag_tools", "hpa-record"), ("hpa_bag_tools", "hpa-play"),
               ("hpa_bag_tools", "hpa-recover"), ("hpa_analysis", "hpa-report"),
               ("hpa_analysis", "hpa-replay-check"), ("hpa_sweep", "hpa-sweep"),
               ("hpa_sweep", "hpa-sweep-report"), ("hpa_udp", "hpa-udp-rig"),
               ("hpa_udp", "hpa-udp-host"), ("hpa_driver_check", "hpa-driver-check"),
               ("hpa_driver", "hpa-driver"))
LAUNCH = ROOT / "src" / "hpa_bringup" / "launch" / "suite.launch.py"


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env.pop("HPA_CONFIG", None)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env.pop("ROS_LOCALHOST_ONLY", None)
    return env


@pytest.fixture(scope="module")
def install(tmp_path_factory) -> Path:
    """``colcon build`` of src/ into a temporary install tree (once for this module)."""
    base = tmp_path_factory.mktemp("colcon")
    colcon = Path(sys.executable).parent / "colcon"
    build, install = base / "build", base / "install"
    r = subprocess.run(
        [str(colcon), "build", "--base-paths", str(ROOT / "src"), "--build-base", str(build),
         "--install-base", str(install)],
        cwd=base, env=_env(), capture_output=True, text=True, timeout=170)
    assert r.returncode == 0, r.stdout[-4000:] + r.stderr[-4000:]
    return install


def _setup_script(install: Path) -> str:
    """Shell text that sources the install tree (setup.bash finds its own folder; setup.sh
    needs COLCON_CURRENT_PREFIX)."""
    # colcon writes setup.bash only with the colcon-bash extension; setup.sh always
    if (install / "setup.bash").exists():
        return f". '{install / 'setup.bash'}'"
    return f"COLCON_CURRENT_PREFIX='{install}' . '{install / 'setup.sh'}'"


def test_colcon_build_and_installed_executable(install, ros_env):
    for pkg in PACKAGES:
        assert (install / pkg / "share" / pkg / "package.xml").exists(), pkg
    for pkg, exe in EXECUTABLES:
        assert (install / pkg / "lib" / pkg / exe).exists(), f"ros2 run {pkg} {exe}"
    plant = install / "hpa_plant_node" / "lib" / "hpa_plant_node" / "hpa-plant"
    script = (f"{_setup_script(install)} && "
              f"python -c 'import hpa_plant_node; print(hpa_plant_node.__file__)' && "
              f"'{plant}' --help >/dev/null && "
              f"'{plant}' --ros-args -p arm.I_0:=-1.0")
    r = subprocess.run(["bash", "-c", script], cwd=install.parent, env=ros_env,
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2, r.stdout + r.stderr
    assert r.stdout.startswith(str(install)), "the install tree comes first on the path"
    assert "hpa-plant: invalid parameter arm.I_0" in r.stderr
    assert "Traceback" not in r.stderr


def test_config_is_installed_in_share(install):
    share = install / "hpa_core" / "share" / "hpa_core" / "config"
    source = sorted(p.relative_to(ROOT / "config") for p in (ROOT / "config").rglob("*")
                    if p.is_file())
    installed = sorted(p.relative_to(share) for p in share.rglob("*") if p.is_file())
    assert source and installed == source
    for rel in source:
        assert (share / rel).read_bytes() == (ROOT / "config" / rel).read_bytes(), rel


def test_a_copy_of_install_alone_runs(install, tmp_path):
    """Only install/ copied elsewhere: no source tree around it, no $HPA_CONFIG, no build/."""
    moved = tmp_path / "elsewhere" / "install"
    shutil.copytree(install, moved, symlinks=True)
    away = install.with_name("install.away")  # the original may not serve by accident
    install.rename(away)
    try:
        sim = moved / "hpa_tools" / "lib" / "hpa_tools" / "hpa-sim"
        plant = moved / "hpa_plant_node" / "lib" / "hpa_plant_node" / "hpa-plant"
        script = (f"{_setup_script(moved)} && "
                  "python -c 'import hpa_core.config as c; print(c.__file__); "
                  "print(c.config_dir())' && "
                  f"'{sim}' hold --duration 0.1 --json && "
                  f"'{plant}' --help")
        env = _env()
        env["ROS_DOMAIN_ID"] = "97"
        r = subprocess.run(["bash", "-c", script], cwd=tmp_path, env=env, capture_output=True,
                           text=True, timeout=120)
    finally:
        away.rename(install)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    lines = r.stdout.splitlines()
    assert lines[0].startswith(str(moved)), "hpa_core comes from the copied install"
    assert lines[1] == str(moved / "hpa_core" / "share" / "hpa_core" / "config")
    import json

    result = json.loads(next(line for line in lines if line.startswith("{")))
    assert result, "hpa-sim printed its JSON summary"
    assert "usage" in r.stdout.lower() and "Traceback" not in r.stderr


# ------------------------------------------------------------------ the launch file ----
def _launch_names() -> dict:
    """What suite.launch.py names, read with ast (launch/launch_ros are not installed here)."""
    tree = ast.parse(LAUNCH.read_text())
    consts = {}
    for node in tree.body:
        if isinstance(node, ast.Assign) and len(node.targets) == 1 \
                and isinstance(node.targets[0], ast.Name):
            try:
                consts[node.targets[0].id] = ast.literal_eval(node.value)
            except ValueError:
                pass
    nodes, shares, arguments = [], [], {}
    for call in ast.walk(tree):
        if not isinstance(call, ast.Call):
            continue
        name = call.func.id if isinstance(call.func, ast.Name) else getattr(call.func, "attr", "")
        kw = {k.arg: k.value for k in call.keywords}
        if name == "Node":
            assert all(isinstance(kw.get(k), ast.Constant) for k in ("package", "executable")), \
                f"line {call.lineno}: package and executable must be literals (checked here)"
            nodes.append((kw["package"].value, kw["executable"].value))
        elif name == "get_package_share_directory":
            assert isinstance(call.args[0], ast.Constant), f"line {call.lineno}: literal package"
            shares.append(call.args[0].value)
        elif name == "DeclareLaunchArgument":
            value = kw["default_value"]
            arguments[call.args[0].value] = (consts[value.id] if isinstance(value, ast.Name)
                                             else ast.literal_eval(value))
    return {"consts": consts, "nodes": nodes, "shares": shares, "arguments": arguments}


def _declared(pkg_xml: Path) -> set[str]:
    root = ET.parse(pkg_xml).getroot()
    return {e.text.strip() for e in root if e.tag.endswith("depend") and e.text}


def test_launch_file_names_only_what_the_install_has(install):
    names = _launch_names()
    assert set(names["arguments"]) >= {"scenario", "mode", "record"}
    packages = {p for p, _ in names["nodes"]} | set(names["shares"])
    assert {"hpa_plant_node", "hpa_controller_node", "hpa_guidance_node", "hpa_bag_tools",
            "robot_state_publisher", "hpa_core", "hpa_description"} <= packages
    # it is installed, and it declares every package it starts or reads from
    assert (install / "hpa_bringup" / "share" / "hpa_bringup" / "launch" / LAUNCH.name).exists()
    declared = _declared(ROOT / "src" / "hpa_bringup" / "package.xml")
    assert packages <= declared, packages - declared
    ours = {p.parent.name for p in (ROOT / "src").glob("*/package.xml")}
    for pkg, exe in names["nodes"]:
        if pkg in ours:  # robot_state_publisher comes from the ROS install (not buildable here)
            assert (install / pkg / "lib" / pkg / exe).exists(), f"ros2 run {pkg} {exe}"
    for pkg in names["shares"]:
        assert (install / pkg / "share" / pkg / "package.xml").exists(), pkg
    consts = names["consts"]
    config = install / "hpa_core" / "share" / "hpa_core" / "config"
    for f in consts["CONFIG_FILES"]:
        assert (config / f).exists(), f
    assert (install / "hpa_description" / "share" / "hpa_description" / consts["URDF_FILE"]).exists()
    scenario = names["arguments"]["scenario"]
    assert (config / consts["SCENARIO_DIR"] / f"{scenario}.yaml").exists()
    assert names["arguments"]["mode"] in consts["MODES"] and set(consts["MODES"]) == {
        "lockstep", "realtime"}
    # the same files, in the same order, as run_suite.sh (hpa_core.setup_run.default_files)
    from hpa_core.setup_run import default_files

    assert tuple(f.name for f in default_files(scenario)[:-1]) == tuple(consts["CONFIG_FILES"])
