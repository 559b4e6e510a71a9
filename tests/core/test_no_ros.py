"""hpa_core must stay ROS-free: it never imports rclpy or a message package."""

import pathlib
import re
import subprocess
import sys

import hpa_core

CORE = pathlib.Path(hpa_core.__file__).parent
MODULES = sorted(p.stem for p in CORE.glob("*.py") if p.stem != "__init__")


def test_core_has_modules():
    # guards against a vacuous pass when the package moves
    assert {"plant", "controller", "fluid", "arm", "simulator"} <= set(MODULES)


def test_importing_every_core_module_loads_no_ros():
    code = (
        "import importlib, sys\n"
        f"for m in {MODULES!r}: importlib.import_module('hpa_core.' + m)\n"
        "bad = [m for m in sys.modules if m.split('.')[0] in ('rclpy', 'rosidl_runtime_py') "
        "or m.split('.')[0].endswith('_msgs')]\n"
        "print(bad); sys.exit(1 if bad else 0)\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


def test_no_ros_import_statements_in_source():
    pat = re.compile(r"^\s*(from|import)\s+(rclpy|\w+_msgs)\b", re.M)
    offenders = [p.name for p in CORE.glob("*.py") if pat.search(p.read_text())]
    assert offenders == []
