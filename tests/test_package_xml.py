"""Every package.xml declares what its package imports (<exec_depend>) and what its tests
import (<test_depend> or <exec_depend>), as rosdep keys.

The module -> rosdep key table is small and explicit: a new third-party import fails here
until it is added to MODULE_KEYS and to the package.xml (and pinned in requirements.txt).
ROS packages and the workspace's own are their own key. Keys of PyPI-only packages follow
rosdep's ``-pip`` convention.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from .imports import ROOT, STDLIB, imports_of_source, workspace_packages

PACKAGES = workspace_packages()

MODULE_KEYS = {
    "yaml": "python3-yaml",
    "numpy": "python3-numpy",
    "numba": "python3-numba",
    "matplotlib": "python3-matplotlib",
    "tqdm": "python3-tqdm",
    "mcap": "python3-mcap",
    "zstandard": "python3-zstandard",
    "lz4": "python3-lz4",
    "pyarrow": "python3-pyarrow",
    "dask": "python3-dask",
    "distributed": "python3-distributed",
    "pytest": "python3-pytest",
    "hypothesis": "python3-hypothesis",
    "scipy": "python3-scipy",
    "mcap_ros2": "python3-mcap-ros2-support-pip",
    "rosbags": "python3-rosbags-pip",
    "yourdfpy": "python3-yourdfpy-pip",
}
#: ROS packages imported as Python modules of the same name
ROS_MODULES = {"rclpy", "rcl_interfaces", "rosidl_parser", "builtin_interfaces",
               "ament_index_python", "launch", "launch_ros"}
ROS_SUFFIXES = ("_msgs", "_srvs", "_interfaces")

#: whose tests are where (the most specific path wins)
TEST_OWNERS = {
    "tests": "hpa_core",  # tests/conftest.py, processes.py, imports.py, test_*.py here
    "tests/core": "hpa_core",
    "tests/core/test_urdf.py": "hpa_description",
    "tests/core/test_cli.py": "hpa_tools",  # hpa-sim and the core benchmark
    "tests/core/test_virtual_speed_clip.py": "hpa_tools",
    "tests/core/test_loop_delay.py": "hpa_tools",
    "tests/processes.py": "hpa_procs",  # the supervisor's processes, for the integration tests
    "tests/test_metrics.py": "hpa_analysis",  # the table's readers: hpa-sim, hpa-report, sweeps
    "tests/test_bad_yaml.py": "hpa_analysis",  # every tool on a bad file
    "tests/sweep": "hpa_sweep",
    "tests/udp": "hpa_udp",
    "tests/bag": "hpa_bag",  # the shared fixtures and helper processes
    "tests/bag/storage": "hpa_bag",
    "tests/bag/tools": "hpa_bag_tools",
    "tests/bag/analysis": "hpa_analysis",
    "tests/nodes": "hpa_bringup",  # the suite: nodes, glue, colcon, launch file
    "tests/readme": "hpa_bringup",
    "tests/driver_check": "hpa_driver_check",
    "tests/driver": "hpa_driver",  # the driver template: real processes and the adapters
}


def rosdep_key(module: str) -> str | None:
    """The rosdep key of a top-level module; None for the standard library; KeyError for a
    third-party module not in the table."""
    if module in STDLIB or module == "__future__":
        return None
    if module in PACKAGES or module in ROS_MODULES or module.endswith(ROS_SUFFIXES):
        return module
    return MODULE_KEYS[module]


def declared(package: str) -> dict[str, set[str]]:
    root = ET.parse(PACKAGES[package] / "package.xml").getroot()
    out: dict[str, set[str]] = {"exec": set(), "test": set()}
    for e in root:
        text = (e.text or "").strip()
        if e.tag in ("exec_depend", "depend", "build_export_depend"):
            out["exec"].add(text)
        if e.tag in ("test_depend", "depend"):
            out["test"].add(text)
    return out


def _local_modules() -> set[str]:
    """Modules of tests/ a test imports by file name (tests/bag/helpers/param_node.py)."""
    return {p.stem for p in (ROOT / "tests").rglob("*.py")}


def _keys(files, package: str | None = None) -> dict[str, list[str]]:
    """rosdep key -> where it is imported; unknown modules under the key '?module'."""
    out: dict[str, list[str]] = {}
    local = _local_modules()
    for f in files:
        for i in imports_of_source(f.read_text(), f):
            if i.level or i.top == "tests" or i.top in local:  # relative, or the tests' own
                continue
            try:
                key = rosdep_key(i.top)
            except KeyError:
                key = "?" + i.top
            if key is not None and key != package:
                out.setdefault(key, []).append(str(i))
    return out


@pytest.mark.parametrize("package", sorted(PACKAGES))
def test_package_xml_declares_every_import(package):
    pkg = PACKAGES[package]
    # well-formed XML (a "--" in a comment is not) naming its folder
    assert ET.parse(pkg / "package.xml").getroot().findtext("name") == package
    files = [p for p in pkg.rglob("*.py") if p.name != "setup.py" and "__pycache__" not in p.parts]
    used = _keys(files, package)
    unknown = {k: v for k, v in used.items() if k.startswith("?")}
    assert unknown == {}, "add these modules to MODULE_KEYS"
    missing = {k: v[:2] for k, v in used.items() if k not in declared(package)["exec"]}
    assert missing == {}, f"src/{package}/package.xml lacks <exec_depend> for these"


def owner(path: Path) -> str:
    rel = path.relative_to(ROOT)
    for n in range(len(rel.parts), 0, -1):
        key = "/".join(rel.parts[:n])
        if key in TEST_OWNERS:
            return TEST_OWNERS[key]
    raise AssertionError(f"{rel}: no owner in TEST_OWNERS")


def test_package_xml_declares_every_test_import():
    by_owner: dict[str, list[Path]] = {}
    for f in sorted((ROOT / "tests").rglob("*.py")):
        by_owner.setdefault(owner(f), []).append(f)
    assert set(by_owner) >= {"hpa_core", "hpa_bag", "hpa_bag_tools", "hpa_analysis",
                             "hpa_bringup", "hpa_description"}
    problems = {}
    for package, files in by_owner.items():
        used = _keys(files, package)
        d = declared(package)
        for key, where in used.items():
            if key.startswith("?"):
                problems[key] = where[:2]
            elif key not in d["test"] | d["exec"]:
                problems[f"{package}: {key}"] = where[:2]
    assert problems == {}, "declare these as <test_depend> (or add the module to MODULE_KEYS)"


def test_the_check_catches_an_undeclared_import(tmp_path):
    probe = tmp_path / "probe.py"
    probe.write_text("import yaml\nimport rclpy\nfrom numpy import linalg\nimport os\n"
                     "import not_a_known_module\n")
    used = _keys([probe])
    assert set(used) == {"python3-yaml", "rclpy", "python3-numpy", "?not_a_known_module"}
    assert "python3-numpy" not in declared("hpa_bag")["exec"]
