"""Fixtures for the node tests: real node processes on a private DDS domain, and a probe node.

Every test gets its own ROS_DOMAIN_ID (1..99; the other suites use 100..200) and
localhost-only discovery, passed explicitly to the children and to the in-process probe.
"""

from __future__ import annotations

import itertools
import os
import queue
import shutil
import signal
import subprocess
import sys
import threading
import time
from collections import defaultdict
from pathlib import Path
from typing import Any

import pytest
from hpa_core.setup_run import default_files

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
    return 1 + (os.getpid() * 31 + next(_counter) * 7) % 99


class Proc:
    """A child process; stdout lines are collected by a thread, stderr goes to a file."""

    def __init__(self, name: str, cmd: list[str], env: dict[str, str], log_dir: Path,
                 ignore_sigint: bool = False):
        self.name = name
        self.cmd = cmd
        self.stderr_path = log_dir / f"{name}.err"
        self._err = open(self.stderr_path, "wb")  # noqa: SIM115

        def _pre():  # what '&' in a non-interactive shell does to the child
            signal.signal(signal.SIGINT, signal.SIG_IGN)

        self.popen = subprocess.Popen(cmd, env=env, stdin=subprocess.DEVNULL,
                                      stdout=subprocess.PIPE, stderr=self._err, text=True,
                                      bufsize=1, preexec_fn=_pre if ignore_sigint else None,
                                      cwd=ROOT)
        self.lines: list[str] = []
        self._q: queue.Queue[str | None] = queue.Queue()
        self._t = threading.Thread(target=self._pump, daemon=True)
        self._t.start()

    def _pump(self) -> None:
        assert self.popen.stdout is not None
        for line in self.popen.stdout:
            self.lines.append(line.rstrip("\n"))
            self._q.put(self.lines[-1])
        self._q.put(None)

    def wait_line(self, prefix: str, timeout: float = 60.0) -> str:
        deadline = time.monotonic() + timeout
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                raise AssertionError(f"{self.name}: no {prefix!r} in {timeout} s; "
                                     f"stdout={self.lines}; stderr={self.stderr()[-3000:]}")
            try:
                line = self._q.get(timeout=min(left, 0.5))
            except queue.Empty:
                continue
            if line is None:
                raise AssertionError(f"{self.name} exited ({self.popen.poll()}) before "
                                     f"{prefix!r}; stdout={self.lines}; "
                                     f"stderr={self.stderr()[-3000:]}")
            if line.startswith(prefix):
                return line

    def wait(self, timeout: float = 120.0) -> int:
        rc = self.popen.wait(timeout=timeout)
        self._t.join(timeout=5)
        return rc

    def stop(self, sig: int = signal.SIGTERM, timeout: float = 30.0) -> int:
        if self.popen.poll() is None:
            self.popen.send_signal(sig)
        return self.wait(timeout)

    def stderr(self) -> str:
        self._err.flush()
        return self.stderr_path.read_text(errors="replace")

    def kill(self) -> None:
        if self.popen.poll() is None:
            self.popen.kill()
            try:
                self.popen.wait(timeout=10)
            except subprocess.TimeoutExpired:
                pass
        self._err.close()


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

    class Launcher:
        def __init__(self) -> None:
            self.env = ros_env
            self.log_dir = tmp_path / "logs"
            self.log_dir.mkdir(exist_ok=True)
            self.started: list[Proc] = []

        def start(self, name: str, cmd: list[str], **kw: Any) -> Proc:
            p = Proc(name, cmd, self.env, self.log_dir, **kw)
            self.started.append(p)
            return p

    launcher = Launcher()
    yield launcher
    for p in launcher.started:
        p.kill()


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
