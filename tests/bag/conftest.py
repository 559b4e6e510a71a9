"""Fixtures for the hpa_bag tests: child processes on a private DDS domain."""

from __future__ import annotations

import os
import random
import sys
import time
from pathlib import Path

import pytest

from ..domains import pick
from ..processes import Launcher, Proc

HELPERS = Path(__file__).parent / "helpers"
BIN = Path(sys.executable).parent


def tool(name: str, module: str) -> list[str]:
    """Command for a console script, falling back to ``python -m``."""
    script = BIN / name
    if script.exists():
        return [str(script)]
    return [sys.executable, "-m", module]


HPA_RECORD = tool("hpa-record", "hpa_bag_tools.recorder")
HPA_PLAY = tool("hpa-play", "hpa_bag_tools.player")
HPA_RECOVER = tool("hpa-recover", "hpa_bag_tools.recover")


def _domain_id() -> int:
    rng = random.Random(os.getpid() * 1_000_003 + time.monotonic_ns())
    return pick(rng.randrange(1 << 30), (100, 200))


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

    class BagLauncher(Launcher):
        def publisher(self, name: str, *args: str) -> Proc:
            return self.start(name, [sys.executable, str(HELPERS / "pub_seq.py"), *args])

        def subscriber(self, name: str, *specs: str) -> Proc:
            return self.start(name, [sys.executable, str(HELPERS / "sub_collect.py"), *specs])

    launcher = BagLauncher(ros_env, tmp_path / "logs")
    yield launcher
    launcher.kill_all()
