"""hpa_sweep is ROS-free and its package.xml declares every package it imports."""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

import hpa_sweep

PKG = Path(hpa_sweep.__file__).parent
# import name -> the package.xml key that provides it
KEYS = {"numpy": "python3-numpy", "yaml": "python3-yaml", "matplotlib": "python3-matplotlib",
        "pyarrow": "python3-pyarrow", "distributed": "python3-distributed",
        "hpa_core": "hpa_core", "hpa_tools": "hpa_tools"}


def imports() -> set[str]:
    names = set()
    for f in PKG.glob("*.py"):
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.Import):
                names |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names.add(node.module.split(".")[0])
    return names - set(sys.stdlib_module_names) - {"hpa_sweep"}


def test_package_xml_declares_every_import():
    xml = (PKG.parent / "package.xml").read_text()
    declared = set(re.findall(r"<exec_depend>([^<]+)</exec_depend>", xml))
    found = imports()
    assert {"numpy", "pyarrow", "distributed", "hpa_core"} <= found  # not vacuous
    missing = {m for m in found if KEYS.get(m) not in declared}
    assert missing == set(), f"imported but not in package.xml: {missing}"


def test_importing_every_module_loads_no_ros():
    mods = sorted(p.stem for p in PKG.glob("*.py") if p.stem != "__init__")
    code = (
        "import importlib, sys\n"
        f"for m in {mods!r}: importlib.import_module('hpa_sweep.' + m)\n"
        "bad = [m for m in sys.modules if m.split('.')[0] in ('rclpy', 'rosidl_runtime_py') "
        "or m.split('.')[0].endswith('_msgs')]\n"
        "print(bad); sys.exit(1 if bad else 0)\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
