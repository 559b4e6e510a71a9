"""``driver.adapter`` → an adapter object: ``sim``, ``udp`` or a lab's ``package.module:Class``.

* ``sim``: :class:`hpa_driver.sim_adapter.SimAdapter` (the simulated rig in this process);
* ``udp``: ``hpa_udp.adapter.UdpAdapter(driver.udp_host, driver.udp_port, limits,
  local_port=driver.udp_local_port, open_timeout=driver.open_timeout)``, a rig behind the
  UDP protocol (``hpa-udp-rig``; package ``hpa_udp``), imported only when asked for;
* ``package.module:Class``: a lab's adapter, constructed as ``Class(context)``
  (:class:`hpa_driver.adapter.AdapterContext`).

Every failure is a :class:`hpa_core.params.ConfigError` naming ``driver.adapter`` with one
sentence (the node prints it as one line and exits 2): a malformed name, a module that does
not import, a missing class, an object that is not a hardware port.
"""

from __future__ import annotations

import importlib
import re
from typing import Any

from hpa_core.hardware import HardwarePort
from hpa_core.params import ConfigError

from .adapter import AdapterContext
from .schema import BUILTIN_ADAPTERS

__all__ = ["make_adapter", "resolve", "PORT_MEMBERS"]

PARAM = "driver.adapter"
#: what an adapter must have (hpa_core.hardware.HardwarePort)
PORT_MEMBERS = ("limits", "enabled", "open", "close", "enable", "disable", "read", "write")
_DOTTED = re.compile(r"^[A-Za-z_]\w*(\.[A-Za-z_]\w*)*$")


def resolve(spec: str) -> tuple[str, str]:
    """``(module, class name)`` of a ``driver.adapter`` value (short names expanded).

    Raises
    ------
    ConfigError
        Not ``sim``, ``udp`` or ``package.module:Class``.

    """
    target = BUILTIN_ADAPTERS.get(spec, spec)
    module, sep, name = target.partition(":")
    if not sep or not _DOTTED.match(module) or not re.match(r"^[A-Za-z_]\w*$", name):
        raise ConfigError(PARAM, f"{spec!r} is not an adapter: use "
                          f"{', '.join(BUILTIN_ADAPTERS)} or package.module:Class")
    return module, name


def _load(spec: str) -> type:
    module, name = resolve(spec)
    try:
        mod = importlib.import_module(module)
    except Exception as exc:  # noqa: BLE001 - any import failure is one clear line
        what = f"the {spec} adapter ({module})" if spec in BUILTIN_ADAPTERS else module
        raise ConfigError(PARAM, f"could not import {what}: {type(exc).__name__}: {exc}"
                          + (" (is the package installed?)"
                             if isinstance(exc, ModuleNotFoundError) else "")) from None
    cls = getattr(mod, name, None)
    if cls is None:
        raise ConfigError(PARAM, f"module {module} has no {name}")
    return cls


def make_adapter(spec: str, context: AdapterContext) -> Any:
    """The adapter named by ``driver.adapter``, constructed (not opened).

    Parameters
    ----------
    spec : str
        ``sim``, ``udp`` or ``package.module:Class``.
    context : AdapterContext
        Rig, scenario, settings, limits, logger.

    Raises
    ------
    ConfigError
        Naming ``driver.adapter`` (or the class's own constructor error, as one sentence).

    """
    cls = _load(spec)
    try:
        if spec == "udp":
            s = context.settings
            adapter = cls(s.udp_host, s.udp_port, context.limits, local_port=s.udp_local_port,
                          open_timeout=s.open_timeout)
        else:
            adapter = cls(context)
    except ConfigError:
        raise
    except Exception as exc:  # noqa: BLE001 - a lab's constructor: one clear line
        raise ConfigError(PARAM, f"{spec}: constructing the adapter failed: "
                          f"{type(exc).__name__}: {exc}") from None
    missing = [m for m in PORT_MEMBERS if not hasattr(adapter, m)]
    if missing or not isinstance(adapter, HardwarePort):
        raise ConfigError(PARAM, f"{spec} is not a hardware port (hpa_core.hardware."
                          f"HardwarePort): it lacks {', '.join(missing)}")
    return adapter
