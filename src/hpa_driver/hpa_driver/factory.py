"""``driver.adapter`` → an adapter object: ``sim``, ``udp`` or a lab's ``package.module:Class``.

* ``sim``: :class:`hpa_driver.sim_adapter.SimAdapter` (the simulated rig in this process);
* ``udp``: :class:`hpa_udp.adapter.UdpAdapter`, a rig behind the UDP protocol
  (``hpa-udp-rig``; package ``hpa_udp``), imported only when asked for;
* ``package.module:Class``: a lab's adapter.

Every adapter is made the same way: ``Class.from_context(context)`` (the core's
:meth:`hpa_core.hardware.Adapter.from_context`, ``Class(context)`` by default; a class
without it is constructed as ``Class(context)``), with an
:class:`hpa_core.hardware.AdapterContext` whose ``params`` are the values of the adapter's
own parameter section, the one its ``SETTINGS`` names (:func:`settings_section`; the UDP
adapter's ``driver.udp.*``).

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
from hpa_ros.parameters import Section

from hpa_ros import sections

from .adapter import AdapterContext
from .schema import BUILTIN_ADAPTERS

__all__ = ["make_adapter", "resolve", "adapter_class", "settings_section", "PORT_MEMBERS"]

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


def adapter_class(spec: str) -> type:
    """The class ``driver.adapter`` names, imported (not constructed).

    Raises
    ------
    ConfigError
        Naming ``driver.adapter``: a malformed name, an import failure, no such class.

    """
    return _load(spec)


def settings_section(spec: str, cls: type) -> Section | None:
    """The adapter class's parameter section (its ``SETTINGS`` key), read-only, or None.

    Raises
    ------
    ConfigError
        Naming ``driver.adapter`` when the key is not a registered section.

    """
    key = getattr(cls, "SETTINGS", None)
    if not key:
        return None
    sec = sections.registered(key, read_only=True)
    if sec is not None:
        return sec
    raise ConfigError(PARAM, f"{spec}: its parameter section {key!r} is not registered (the "
                      "hpa.parameters entry point of its package; is it installed?)")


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


def make_adapter(spec: str, context: AdapterContext, cls: type | None = None) -> Any:
    """The adapter named by ``driver.adapter``, constructed (not opened).

    Parameters
    ----------
    spec : str
        ``sim``, ``udp`` or ``package.module:Class``.
    context : AdapterContext
        Rig, scenario, settings, limits, logger and the adapter's own ``params``.
    cls : type, optional
        The class, when already imported (:func:`adapter_class`).

    Raises
    ------
    ConfigError
        Naming ``driver.adapter`` (or the class's own constructor error, as one sentence).

    """
    cls = _load(spec) if cls is None else cls
    make = getattr(cls, "from_context", None)
    try:
        adapter = make(context) if callable(make) else cls(context)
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
