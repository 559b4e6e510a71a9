"""The parameter sections the nodes mount: core schema classes with the core's builders.

Every node receives the same parameter files (``--params-file config/rig.yaml ...``); each
declares only the sections it uses and rclpy ignores the rest of the file.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from hpa_core.config import (
    ControllerParams,
    RigConfig,
    ScenarioConfig,
    controller_from_tree,
    rig_from_tree,
    scenario_from_tree,
)

from .parameters import Section
from .schema import GuidanceNodeParams, PlantNodeParams, SafetyParams, TimingParams

__all__ = ["rig", "scenario", "controller", "timing", "plant", "guidance",
           "guidance_node", "safety", "prefix_in", "effective_controller_kind"]


def prefix_in(*prefixes: str) -> Callable[[str], bool]:
    """Read-only predicate: true for dotted names under any of ``prefixes``."""
    return lambda name: any(name.startswith(p) for p in prefixes)


def rig(read_only: bool | Callable[[str], bool] = False) -> Section:
    """The rig (``arm.*``, ``cylinder.*``, ... ``sensors.*``)."""
    return Section("rig", RigConfig, "", rig_from_tree, read_only)


def scenario(read_only: bool | Callable[[str], bool] = True) -> Section:
    """The scenario (``scenario.*``)."""
    return Section("scenario", ScenarioConfig, "scenario.", scenario_from_tree, read_only)


def controller(read_only: bool | Callable[[str], bool] = False) -> Section:
    """The controller gains (``controller.*``)."""
    return Section("controller", ControllerParams, "controller.", controller_from_tree,
                   read_only)


def timing() -> Section:
    """``timing.*`` (read-only)."""
    return Section("timing", TimingParams, "timing.", read_only=True)


def plant() -> Section:
    """``plant.*``: the watchdog timeout and marker rate may change at runtime."""
    return Section("plant", PlantNodeParams, "plant.",
                   read_only=lambda n: n not in ("plant.command_timeout", "plant.marker_rate"))


def guidance(read_only: bool | Callable[[str], bool] = False) -> Section:
    """The guidance parameters (``guidance.*``) of :mod:`hpa_core.guidance_config`."""
    from hpa_core import guidance_config

    cls = getattr(guidance_config, "GuidanceParams", None)
    if cls is None:  # the class may live in hpa_core.guidance
        from hpa_core.guidance import GuidanceParams as cls  # noqa: N813
    return Section("guidance", cls, "guidance.", guidance_config.guidance_from_tree, read_only)


def effective_controller_kind(params: Any) -> str:
    """The effective controller kind: ``controller.kind``, or ``scenario.sim.controller``.

    ``params`` is a :class:`hpa_ros.parameters.NodeParameters` with the ``controller`` and
    ``scenario`` sections.
    """
    from hpa_core.setup_run import controller_kind

    return controller_kind(params["controller"], params["scenario"])


def guidance_node() -> Section:
    """``guidance_node.*``."""
    return Section("guidance_node", GuidanceNodeParams, "guidance_node.", read_only=True)


def safety() -> Section:
    """``safety.*`` (read-only): the envelope of runtime changes of safety parameters."""
    return Section("safety", SafetyParams, "safety.", read_only=True)
