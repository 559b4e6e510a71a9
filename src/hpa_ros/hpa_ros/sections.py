"""The parameter sections the nodes mount: the loader's sections with their runtime rules.

Every node receives the same parameter files (``--params-file config/rig.yaml ...``); each
declares only the sections it uses. Every file and ``-p`` override is still checked whole by
the core's loader (:class:`hpa_ros.parameters.NodeParameters`), so a name no node knows, or
a wrong value in a section this node does not mount, stops it too.
"""

from __future__ import annotations

from collections.abc import Callable

from hpa_core import loader

from .parameters import Section

__all__ = ["rig", "loop", "scenario", "controller", "controller_node", "timing", "plant", "guidance",
           "guidance_node", "safety", "prefix_in"]

ReadOnly = bool | Callable[[str], bool]


def prefix_in(*prefixes: str) -> Callable[[str], bool]:
    """Read-only predicate: true for dotted names under any of ``prefixes``."""
    return lambda name: any(name.startswith(p) for p in prefixes)


def _mount(key: str, read_only: ReadOnly) -> Section:
    s = next(s for s in loader.sections() if s.key == key)
    return Section(s.key, s.cls, s.prefix, s.title, s.node, read_only=read_only)


def rig(read_only: ReadOnly = False) -> Section:
    """The rig (``arm.*``, ``cylinder.*``, ... ``sensors.*``)."""
    return _mount("rig", read_only)


def loop() -> Section:
    """How the loop runs (``loop.*``: rate, duration, controller, guidance; read-only)."""
    return _mount("loop", True)


def scenario(read_only: ReadOnly = True) -> Section:
    """The simulated world (``scenario.*``): only a simulated rig mounts it."""
    return _mount("scenario", read_only)


def controller(read_only: ReadOnly = False) -> Section:
    """The controller gains and kind (``controller.*`` of the core)."""
    return _mount("controller", read_only)


def controller_node() -> Section:
    """``controller.watchdog_timeout`` (read-only)."""
    return _mount("controller_node", True)


def timing() -> Section:
    """``timing.*`` (read-only)."""
    return _mount("timing", True)


def plant() -> Section:
    """``plant.*``: the watchdog timeout and marker rate may change at runtime."""
    return _mount("plant", lambda n: n not in ("plant.command_timeout", "plant.marker_rate"))


def guidance(read_only: ReadOnly = False) -> Section:
    """The guidance parameters (``guidance.*``)."""
    return _mount("guidance", read_only)


def guidance_node() -> Section:
    """``guidance_node.*``."""
    return _mount("guidance_node", True)


def safety() -> Section:
    """``safety.*`` (read-only): the envelope of runtime changes of safety parameters."""
    return _mount("safety", True)


def registered(key: str, read_only: ReadOnly = True) -> Section | None:
    """The registered section ``key`` (any package's ``hpa.parameters`` entry), or None."""
    for s in loader.sections():
        if s.key == key:
            return Section(s.key, s.cls, s.prefix, s.title, s.node, read_only=read_only)
    return None


def registered_under(prefix: str, read_only: ReadOnly = True) -> list[Section]:
    """Every registered section whose key starts with ``prefix`` (``"driver."``: adapters')."""
    return [Section(s.key, s.cls, s.prefix, s.title, s.node, read_only=read_only)
            for s in loader.sections() if s.key.startswith(prefix)]
