"""Fixtures for the node tests: real node processes on a private DDS domain, and a probe node.

Every test gets its own ROS_DOMAIN_ID (1..99; the other suites use 100..200) and
localhost-only discovery, passed explicitly to the children and to the in-process probe.
"""

from __future__ import annotations

import itertools
import os
import shutil
import sys
import time
from collections import defaultdict
from pathlib import Path
from typing import Any

import pytest
from hpa_core.setup_run import default_files

from ..domains import pick
from ..processes import Launcher

ROOT = Path(__file__).resolve().parents[2]
BIN = Path(sys.executable).parent
_counter = itertools.count()


def pytest_configure(config):
    config.addinivalue_line("markers", "colcon: builds the workspace with colcon (< 2 min)")


def exe(name: str) -> str:
    """A console script of the venv (hpa-plant, hpa-controller, hpa-guidance)."""
    path = BIN / name
    assert path.exists(), f"{name} is not installed: source scripts/env.sh"
    return str(path)


def ros_args(scenario: str, *extra: str) -> list[str]:
    """``--ros-args`` with the run's parameter files (as run_suite.sh passes them)."""
    args = ["--ros-args"]
    for f in default_files(scenario):
        args += ["--params-file", str(f)]
    for e in extra:
        args += ["-p", e]
    return args


def domain_id() -> int:
    return pick(os.getpid() * 31 + next(_counter) * 7, (1, 99))


@pytest.fixture
def ros_env(monkeypatch, tmp_path) -> dict[str, str]:
    """Environment of this test's processes: a private domain, localhost discovery.

    The configuration is a snapshot of config/ ($HPA_CONFIG), so that the nodes and the
    reference simulation read the same files even while config/ is being edited.
    """
    snap = tmp_path / "config"
    shutil.copytree(ROOT / "config", snap)
    monkeypatch.setenv("HPA_CONFIG", str(snap))
    dom = str(domain_id())
    monkeypatch.setenv("ROS_DOMAIN_ID", dom)
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    monkeypatch.delenv("ROS_LOCALHOST_ONLY", raising=False)
    env = dict(os.environ)
    env["PYTHONUNBUFFERED"] = "1"
    return env


@pytest.fixture
def procs(ros_env, tmp_path):
    """``procs.start(name, cmd)`` starts a child; every child is killed at teardown."""

    launcher = Launcher(ros_env, tmp_path / "logs", cwd=ROOT)
    yield launcher
    launcher.kill_all()


class Probe:
    """An in-process rclpy node on the test's domain: subscribe, publish, read diagnostics."""

    def __init__(self, domain: int):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx, domain_id=domain)
        self.node = rclpy.create_node("probe", namespace="hpa", context=self.ctx)
        self.ex = SingleThreadedExecutor(context=self.ctx)
        self.ex.add_node(self.node)
        self.msgs: defaultdict[str, list] = defaultdict(list)
        self._keep: list[Any] = []

    def subscribe(self, topic: str, msg_type: Any, qos: Any = None) -> None:
        from hpa_ros.topics import DATA_QOS

        def cb(m, topic=topic):
            self.msgs[topic].append(m)

        self._keep.append(self.node.create_subscription(msg_type, topic, cb, qos or DATA_QOS))

    def publisher(self, topic: str, msg_type: Any, qos: Any = None) -> Any:
        from hpa_ros.topics import DATA_QOS

        pub = self.node.create_publisher(msg_type, topic, qos or DATA_QOS)
        self._keep.append(pub)
        return pub

    def spin(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.ex.spin_once(timeout_sec=0.02)

    def spin_until(self, pred, timeout: float = 30.0) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if pred():
                return True
            self.ex.spin_once(timeout_sec=0.02)
        return pred()

    def diagnostics(self, name: str) -> dict[str, str] | None:
        """Key/values of the latest /diagnostics status called ``name``."""
        for arr in reversed(self.msgs["/diagnostics"]):
            for st in arr.status:
                if st.name == name:
                    return {kv.key: kv.value for kv in st.values} | {"_message": st.message}
        return None

    def now_stamp(self):
        return self.node.get_clock().now().to_msg()

    def close(self) -> None:
        self.ex.shutdown()
        self.node.destroy_node()
        self.ctx.try_shutdown()


@pytest.fixture
def probe(ros_env):
    p = Probe(int(ros_env["ROS_DOMAIN_ID"]))
    yield p
    p.close()
