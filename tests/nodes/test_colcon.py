"""CI check: colcon builds the ament_python packages as a ROS 2 install would, and an
installed executable runs from the install tree (lib/<pkg>/) with a clear config error."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from .conftest import ROOT

pytestmark = [pytest.mark.colcon, pytest.mark.integration]

PACKAGES = ("hpa_core", "hpa_ros", "hpa_plant_node", "hpa_controller_node", "hpa_guidance_node",
            "hpa_sweep")


def test_colcon_build_and_installed_executable(tmp_path, ros_env):
    colcon = Path(sys.executable).parent / "colcon"
    build, install = tmp_path / "build", tmp_path / "install"
    r = subprocess.run(
        [str(colcon), "build", "--base-paths", str(ROOT / "src"), "--build-base", str(build),
         "--install-base", str(install)],
        cwd=tmp_path, env=ros_env, capture_output=True, text=True, timeout=110)
    assert r.returncode == 0, r.stdout[-4000:] + r.stderr[-4000:]
    for pkg in PACKAGES:
        assert (install / pkg / "share" / pkg / "package.xml").exists(), pkg
    for pkg, exe in (("hpa_plant_node", "hpa-plant"), ("hpa_controller_node", "hpa-controller"),
                     ("hpa_guidance_node", "hpa-guidance"), ("hpa_sweep", "hpa-sweep"),
                     ("hpa_sweep", "hpa-sweep-report")):
        assert (install / pkg / "lib" / pkg / exe).exists(), f"ros2 run {pkg} {exe}"
    # colcon writes setup.bash only with the colcon-bash extension; setup.sh always
    setup = install / "setup.bash"
    if not setup.exists():
        setup = install / "setup.sh"
    plant = install / "hpa_plant_node" / "lib" / "hpa_plant_node" / "hpa-plant"
    script = (f". '{setup}' && "
              f"python -c 'import hpa_plant_node; print(hpa_plant_node.__file__)' && "
              f"'{plant}' --help >/dev/null && "
              f"'{plant}' --ros-args -p arm.I_0:=-1.0")
    r = subprocess.run(["bash", "-c", script], cwd=tmp_path, env=ros_env, capture_output=True,
                       text=True, timeout=60)
    assert r.returncode == 2, r.stdout + r.stderr
    assert r.stdout.startswith(str(install)), "the install tree comes first on the path"
    assert "hpa-plant: invalid parameter arm.I_0" in r.stderr
    assert "Traceback" not in r.stderr
