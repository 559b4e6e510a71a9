"""Fixtures for the hpa_bag tests: child processes on a private DDS domain."""

from __future__ import annotations

import json
import os
import queue
import random
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

HELPERS = Path(__file__).parent / "helpers"
BIN = Path(sys.executable).parent


def tool(name: str, module: str) -> list[str]:
    """Command for a console script, falling back to ``python -m``."""
    script = BIN / name
    if script.exists():
        return [str(script)]
    return [sys.executable, "-m", module]


HPA_RECORD = tool("hpa-record", "hpa_bag.recorder")
HPA_PLAY = tool("hpa-play", "hpa_bag.player")
HPA_RECOVER = tool("hpa-recover", "hpa_bag.recover")


class Proc:
    """A child process whose stdout lines are collected by a thread."""

    def __init__(self, cmd: list[str], env: dict[str, str], log_dir: Path, name: str) -> None:
        self.name = name
        self.cmd = cmd
        self.stderr_path = log_dir / f"{name}.stderr"
        self._stderr = open(self.stderr_path, "wb")  # noqa: SIM115
        self.popen = subprocess.Popen(
            cmd,
            env=env,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=self._stderr,
            text=True,
            bufsize=1,
        )
        self.lines: list[str] = []
        self._queue: queue.Queue[str | None] = queue.Queue()
        self._thread = threading.Thread(target=self._pump, daemon=True)
        self._thread.start()

    def _pump(self) -> None:
        assert self.popen.stdout is not None
        for line in self.popen.stdout:
            line = line.rstrip("\n")
            self.lines.append(line)
            self._queue.put(line)
        self._queue.put(None)

    def wait_for_line(self, prefix: str, timeout: float = 30.0) -> str:
        """Return the first (new) stdout line starting with ``prefix``."""
        deadline = time.monotonic() + timeout
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                raise AssertionError(
                    f"{self.name}: no line {prefix!r} within {timeout}s; stdout={self.lines}; "
                    f"stderr={self.stderr()[-3000:]}"
                )
            try:
                line = self._queue.get(timeout=min(left, 0.5))
            except queue.Empty:
                continue
            if line is None:
                raise AssertionError(
                    f"{self.name} exited ({self.popen.poll()}) before {prefix!r}; "
                    f"stdout={self.lines}; stderr={self.stderr()[-3000:]}"
                )
            if line.startswith(prefix):
                return line

    def send(self, sig: int) -> None:
        if self.popen.poll() is None:
            self.popen.send_signal(sig)

    def wait(self, timeout: float = 30.0) -> int:
        rc = self.popen.wait(timeout=timeout)
        self._thread.join(timeout=5)
        self._stderr.close()
        return rc

    def stop(self, sig: int = signal.SIGTERM, timeout: float = 30.0) -> int:
        self.send(sig)
        return self.wait(timeout)

    def json_line(self) -> dict:
        """The last stdout line that parses as a JSON object."""
        for line in reversed(self.lines):
            if line.startswith("{"):
                return json.loads(line)
        raise AssertionError(f"{self.name}: no JSON line in {self.lines}")

    def stderr(self) -> str:
        try:
            return self.stderr_path.read_text(errors="replace")
        except OSError:
            return ""

    def kill(self) -> None:
        if self.popen.poll() is None:
            self.popen.kill()
        try:
            self.popen.wait(timeout=10)
        except subprocess.TimeoutExpired:
            pass
        self._stderr.close()


def _domain_id() -> int:
    rng = random.Random(os.getpid() * 1_000_003 + time.monotonic_ns())
    return rng.randint(100, 200)


@pytest.fixture
def ros_env() -> dict[str, str]:
    """Environment for child processes: a private DDS domain, localhost discovery only."""
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(_domain_id())
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["PYTHONUNBUFFERED"] = "1"
    env.pop("ROS_LOCALHOST_ONLY", None)
    return env


@pytest.fixture
def procs(ros_env, tmp_path):
    """Start child processes with ``procs.start(name, cmd)``; all are killed at teardown."""

    class Launcher:
        def __init__(self) -> None:
            self.started: list[Proc] = []
            self.env = ros_env
            self.log_dir = tmp_path / "logs"
            self.log_dir.mkdir(exist_ok=True)

        def start(self, name: str, cmd: list[str]) -> Proc:
            proc = Proc(cmd, self.env, self.log_dir, name)
            self.started.append(proc)
            return proc

        def publisher(self, name: str, *args: str) -> Proc:
            return self.start(name, [sys.executable, str(HELPERS / "pub_seq.py"), *args])

        def subscriber(self, name: str, *specs: str) -> Proc:
            return self.start(name, [sys.executable, str(HELPERS / "sub_collect.py"), *specs])

    launcher = Launcher()
    yield launcher
    for proc in launcher.started:
        proc.kill()
