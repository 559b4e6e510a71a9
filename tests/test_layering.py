"""The layers of issue 9, enforced on the source (ast, every import at any depth):

core (hpa_core)  <-  ROS glue (hpa_ros)  <-  nodes (hpa_*_node)
bag storage (hpa_bag)  <-  bag tools (hpa_bag_tools)  <-  bag analysis (hpa_analysis)

- the core imports no ROS (rclpy, rcl_interfaces, rosidl_*, launch*, any *_msgs/*_srvs/
  *_interfaces) and no other package of the workspace; ament_index_python (a file lookup in
  share/, no middleware) is allowed, for config_dir(); the UDP test rig (hpa_udp) is
  ROS-free in the same way and imports only the core (ROS_FREE);
- the storage imports no package of the workspace and names nothing of the HPA (no /hpa
  topics, no hpa.* keys, no hpa_core/hpa_ros) in its code;
- the tools import only the storage from the workspace; the analysis no node package;
- nodes contain no physics or control math: no numpy/scipy/numba, from ``math`` only
  isfinite/isnan/isinf/inf/nan, and from the core only its public factories, records and
  names (NODE_CORE_API); everything else (plant, sensors, controller, guidance classes, the
  fluid/arm models ...) is reached through those factories.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

from .imports import Import, imports_of_package, imports_of_source, package_modules, workspace_packages

PACKAGES = workspace_packages()
OURS = set(PACKAGES)
#: node packages: the *_node ones and the driver template (a node a lab copies)
NODES = sorted(p for p in OURS if p.endswith("_node") or p == "hpa_driver")

ROS_TOPS = {"rclpy", "rcl_interfaces", "rosidl_parser", "rosidl_runtime_py", "rosidl_pycommon",
            "builtin_interfaces", "launch", "launch_ros", "rosbag2_py", "ros2cli", "tf2_ros",
            "message_filters", "rmw", "rpyutils"}
ROS_SUFFIXES = ("_msgs", "_srvs", "_interfaces")
#: what the workspace packages may import from each other (a package always from itself)
ALLOWED_WORKSPACE = {
    "hpa_core": set(),
    "hpa_ros": {"hpa_core"},
    "hpa_bag": set(),
    "hpa_bag_tools": {"hpa_bag"},
    "hpa_analysis": {"hpa_core", "hpa_ros", "hpa_bag", "hpa_bag_tools", "hpa_tools", "hpa_procs"},
    # the process tools (supervisor, hpa-suite, hpa-lifecycle, the bench floor)
    "hpa_procs": {"hpa_core", "hpa_ros"},
    # the offline tools around the core (hpa-sim, figures, progress, the core benchmark)
    "hpa_tools": {"hpa_core"},
    "hpa_description": {"hpa_core"},
    "hpa_bringup": {"hpa_core"},
    "hpa_sweep": {"hpa_core", "hpa_tools"},
    "hpa_udp": {"hpa_core"},  # the UDP test rig: ROS-free like the core
    # a tool like the analysis (it may compute with the core's models); it drives a node
    # through ROS only, so it imports no node package
    "hpa_driver_check": {"hpa_core", "hpa_ros", "hpa_procs"},
    **{n: {"hpa_core", "hpa_ros"} for n in NODES},
    # hpa-plant is the one rig node (hpa_driver) with the simulated adapter: an alias
    "hpa_plant_node": {"hpa_core", "hpa_ros", "hpa_driver"},
}
#: the core's public API for nodes: factories, records, names; None = every name
NODE_CORE_API: dict[str, set[str] | None] = {
    "hpa_core.setup_run": {"RunConfig", "load_run", "make_controller", "make_guidance",
                           "build_guidance"},
    # the architecture's objects: the loop of one sample and the simulated rig behind the port
    "hpa_core.control_loop": {"ControlLoop", "ControllerLike", "GuidanceLike"},
    "hpa_core.sim_rig": {"SimulatedRig"},
    # the port's contract: what a driver reads, writes, checks and clamps (hpa_driver)
    "hpa_core.hardware": {"HardwarePort", "DeviceLimits", "InputLimits", "ActuatorForce",
                          "PressureWatch", "Adapter", "AdapterContext", "AdapterError",
                          "TruthRow", "can_rebuild", "has_own"},
    "hpa_core.config": {"RigConfig", "ScenarioConfig"},  # the validated records an adapter gets
    "hpa_core.port_loop": {"PortLoop", "TickStats"},  # the in-process loop on a port
    "hpa_core.guidance_config": {"GuidanceParams"},
    "hpa_core.records": None,
    "hpa_core.params": {"ConfigError", "param"},  # param: a node's own settings schema
    "hpa_core.loader": {"Section"},                # ... registered with the loader
    "hpa_core.sensors": {"Measurement", "PRESSURE_NAMES"},
    "hpa_core.plant": {"STATE_NAMES"},
    "hpa_core.fields": {"field_from_params"},  # the path geometry for the markers
    "hpa_core.wire": None,  # the names on the wire: topics, labels, diagnostics keys
}
NUMERIC_TOPS = {"numpy", "scipy", "numba", "sympy", "jax", "torch"}
MATH_ALLOWED = {"isfinite", "isnan", "isinf", "inf", "nan"}
HPA_LITERAL = re.compile(r"/hpa\b|\bhpa\.|hpa_(core|ros|analysis|bag_tools)|_node\b")


def is_ros(top: str) -> bool:
    return top in ROS_TOPS or top.endswith(ROS_SUFFIXES)


def test_every_package_has_a_rule():
    assert {"hpa_core", "hpa_ros", "hpa_bag", "hpa_bag_tools", "hpa_analysis"} <= OURS
    assert len(NODES) == 4, NODES
    assert OURS == set(ALLOWED_WORKSPACE), OURS ^ set(ALLOWED_WORKSPACE)


@pytest.mark.parametrize("package", sorted(ALLOWED_WORKSPACE))
def test_workspace_imports_follow_the_layers(package):
    allowed = ALLOWED_WORKSPACE[package] | {package}
    bad = [str(i) for i in imports_of_package(PACKAGES[package])
           if i.top in OURS and i.top not in allowed]
    assert bad == [], f"{package} may import only {sorted(allowed)} of the workspace"


def core_violations(imports: list[Import]) -> list[str]:
    return [str(i) for i in imports if is_ros(i.top)]


#: packages that must run without ROS (no rclpy, no message packages), with the least
#: number of imports the scan must see in each (guards against a vacuous pass)
ROS_FREE = {"hpa_core": 50, "hpa_udp": 20, "hpa_tools": 10}


@pytest.mark.parametrize("package", sorted(ROS_FREE))
def test_ros_free_packages_import_no_ros(package):
    imports = imports_of_package(PACKAGES[package])
    assert len(imports) > ROS_FREE[package]  # the scan sees the package
    assert core_violations(imports) == []


#: what the core may not depend on: it is a library of math (package.xml: numpy, PyYAML)
CORE_BANNED_TOPS = {"matplotlib", "tqdm"}
#: the tools that reach matplotlib or tqdm live in hpa_tools (hpa-sim, plots, progress)


def core_modules_reaching(banned: set[str]) -> set[str]:
    """The hpa_core modules whose imports, followed through the core, reach ``banned``."""
    pkg = PACKAGES["hpa_core"]
    edges: dict[str, set[str]] = {}
    for f in package_modules(pkg):
        rel = f.relative_to(pkg).with_suffix("")
        if rel.parts[0] != "hpa_core":
            continue
        mod = ".".join(p for p in rel.parts if p != "__init__")
        edges[mod] = {i.module if i.name is None or i.module != "hpa_core" else f"hpa_core.{i.name}"
                      for i in imports_of_source(f.read_text(), f, ".".join(rel.parts[:-1]))}
    reach = {m for m, deps in edges.items() if any(d.split(".")[0] in banned for d in deps)}
    while True:
        more = {m for m, deps in edges.items() if m not in reach and deps & reach}
        if not more:
            return reach
        reach |= more


def test_the_core_math_imports_neither_matplotlib_nor_tqdm():
    reach = core_modules_reaching(CORE_BANNED_TOPS)
    assert reach == set(), f"{sorted(reach)} reach matplotlib/tqdm: keep them in hpa_tools"
    # the scan sees such imports: the tools package has them
    tools = {i.module.split(".")[0] for i in imports_of_package(PACKAGES["hpa_tools"])}
    assert CORE_BANNED_TOPS <= tools, tools


def test_the_core_package_needs_no_plotting_or_progress():
    xml = (PACKAGES["hpa_core"] / "package.xml").read_text()
    assert "matplotlib" not in xml and "tqdm" not in xml


def storage_literals(path: Path) -> list[str]:
    """String constants (not docstrings) of a storage module that name something of the HPA."""
    tree = ast.parse(path.read_text())
    docs = {id(n.body[0].value) for n in ast.walk(tree)
            if isinstance(n, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef))
            and n.body and isinstance(n.body[0], ast.Expr)
            and isinstance(n.body[0].value, ast.Constant)}
    return [f"{path.name}:{n.lineno}: {n.value!r}" for n in ast.walk(tree)
            if isinstance(n, ast.Constant) and isinstance(n.value, str) and id(n) not in docs
            and HPA_LITERAL.search(n.value)]


def test_storage_knows_nothing_of_the_hpa():
    pkg = PACKAGES["hpa_bag"]
    files = package_modules(pkg)
    assert {"writer", "reader", "recover", "schema", "cdr", "qos", "metadata"} <= \
        {f.stem for f in files}
    assert [str(i) for i in imports_of_package(pkg) if i.top in OURS - {"hpa_bag"}] == []
    assert [s for f in files for s in storage_literals(f)] == []
    # and at run time: importing every storage module loads no other workspace package
    import subprocess
    import sys

    mods = [f"hpa_bag.{f.stem}" for f in files if f.stem != "__init__"]
    code = ("import importlib, sys\n"
            f"for m in {mods!r}: importlib.import_module(m)\n"
            f"bad = sorted(m for m in sys.modules if m.split('.')[0] in {sorted(OURS - {'hpa_bag'})!r})\n"
            "print(bad); sys.exit(1 if bad else 0)\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


def node_violations(imports: list[Import], tree_texts: list[str]) -> list[str]:
    """Physics or control math in a node package: numeric libraries, math beyond the
    finiteness checks, core internals beyond NODE_CORE_API."""
    bad = []
    for i in imports:
        if i.top in NUMERIC_TOPS:
            bad.append(f"{i} (numeric library)")
        elif i.top == "math" and i.name is not None and i.name not in MATH_ALLOWED:
            bad.append(f"{i} (math)")
        elif i.top == "hpa_core":
            if i.module == "hpa_core" and i.name is not None:  # from hpa_core import x
                module, name = f"hpa_core.{i.name}", None
            else:
                module, name = i.module, i.name
            api = NODE_CORE_API.get(module, set())
            if module not in NODE_CORE_API or (api is not None and name not in api):
                bad.append(f"{i} (core internal; use the factories of hpa_core.setup_run)")
    for text in tree_texts:
        for n in ast.walk(ast.parse(text)):
            if isinstance(n, ast.Attribute) and isinstance(n.value, ast.Name) \
                    and n.value.id == "math" and n.attr not in MATH_ALLOWED:
                bad.append(f"line {n.lineno}: math.{n.attr} (math)")
    return bad


@pytest.mark.parametrize("node", NODES)
def test_nodes_contain_no_physics_or_control_math(node):
    pkg = PACKAGES[node]
    imports = imports_of_package(pkg)
    # the scan sees the node (hpa-plant's package is an alias of the rig node, hpa_driver)
    assert any(i.top in ("hpa_ros", "hpa_driver") for i in imports)
    texts = [f.read_text() for f in package_modules(pkg)]
    assert node_violations(imports, texts) == []


def test_the_rules_catch_violations(tmp_path):
    """The checks above fail on what they forbid (they cannot pass vacuously)."""
    f = Path(__file__)
    node_src = ("import numpy as np\nimport math\nfrom math import cos\n"
                "from hpa_core.plant import Plant\nfrom hpa_core import fluid\n"
                "from hpa_core.setup_run import make_controller\n"
                "from hpa_core.sensors import Measurement\n"
                "def f(x):\n    return math.sqrt(x) if math.isfinite(x) else np.linalg.norm(x)\n")
    bad = node_violations(imports_of_source(node_src, f), [node_src])
    joined = "\n".join(bad)
    for word in ("numpy", "math.cos", "Plant", "hpa_core.fluid", "math.sqrt"):
        assert word in joined, (word, bad)
    assert "make_controller" not in joined and "Measurement" not in joined
    assert "isfinite" not in joined
    core_src = "def f():\n    import rclpy\n    from sensor_msgs.msg import JointState\n"
    assert len(core_violations(imports_of_source(core_src, f))) == 2
    assert core_violations(imports_of_source("import ament_index_python\n", f)) == []
    lit = tmp_path / "probe.py"
    lit.write_text('"""docstring about /hpa is fine"""\nTOPIC = "/hpa/joint_states"\n')
    assert len(storage_literals(lit)) == 1
