"""Shared fixtures: the shipped configuration, quiet and frictionless rig variants."""

from __future__ import annotations

import dataclasses as dc
import os
import random

import pytest
from hpa_core.config import ScenarioConfig, config_dir
from hpa_core.loader import read
from hpa_core.setup_run import load_run

from .domains import pick


@pytest.fixture(autouse=True)
def _own_ros_domain(monkeypatch):
    """Every test gets its own DDS domain and localhost-only discovery."""
    monkeypatch.setenv("ROS_DOMAIN_ID", str(pick(random.Random(os.getpid()).randrange(1 << 30), (100, 200))))
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")


@pytest.fixture(scope="session")
def rig():
    return read(base=read([config_dir() / "rig.yaml"]).tree).section("rig")


def quiet(rig):
    """The rig with every sensor exact."""
    return dc.replace(rig, sensors=rig.sensors.exact())


def frictionless(rig):
    return dc.replace(rig, friction=dc.replace(rig.friction, enabled=False))


@pytest.fixture(scope="session")
def quiet_rig(rig):
    return quiet(rig)


@pytest.fixture()
def scenario():
    return ScenarioConfig()


@pytest.fixture(scope="session")
def amplify_run():
    return load_run("amplify_sine")
