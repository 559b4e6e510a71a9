"""hpa_udp must stay ROS-free like the core: no rclpy or message package, even when it runs."""

import pathlib
import subprocess
import sys

import hpa_udp

PKG = pathlib.Path(hpa_udp.__file__).parent
MODULES = sorted(p.stem for p in PKG.glob("*.py") if p.stem != "__init__")


def test_package_has_modules():
    assert {"protocol", "adapter", "rig", "host"} <= set(MODULES)


def test_importing_and_configuring_loads_no_ros():
    code = (
        "import importlib, sys\n"
        f"for m in {MODULES!r}: importlib.import_module('hpa_udp.' + m)\n"
        "from hpa_udp.rig import _parser\n"
        "from hpa_core.loader import read\n"
        "from hpa_core.setup_run import default_files\n"
        "read(default_files('hold'))  # loads the registered node settings too\n"
        "bad = [m for m in sys.modules if m.split('.')[0] in ('rclpy', 'rosidl_runtime_py') "
        "or m.split('.')[0].endswith('_msgs')]\n"
        "print(bad); sys.exit(1 if bad else 0)\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
