"""Safety parameters: read-only (or bounded) while a node is active, every change logged.

A participant of the ROS graph can call any node's ``set_parameters`` service. The parameters
that govern safety (timeouts, flow and range limits, ρ, the gains) must not change under a
moving machine beyond a configured envelope. :class:`ParamGuard` is registered as an
on-set-parameters callback of a node (after :class:`hpa_ros.parameters.NodeParameters`, so
rclpy calls it first: a refused change never reaches the core's validation or the node):

* while the node is **active**, a safety parameter (:func:`is_safety`) may change by at most
  ``safety.change_envelope`` × |its value at activation| (0, the default: read-only while
  active); a timeout (a name ending in ``_timeout``) may always be shortened; booleans,
  strings and arrays of a safety parameter are read-only while active;
* while the node is inactive (configured, unconfigured), changes are validated by the core as
  before: deactivate, change, activate;
* every applied change of a safety parameter is logged (INFO, old → new, from a
  post-set-parameters callback, i.e. after the core validated it) and every refusal (WARN,
  with the reason).

Which parameters govern safety is declared once, in the schema: ``safety=True`` on a
parameter or ``@safety_section`` on a whole section (:attr:`hpa_core.params.ParamSpec.safety`,
marked "(safety)" in ``docs/parameters.md``); :func:`safety_names` reads that flag.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Iterable
from typing import Any

from hpa_core.loader import known_specs
from rcl_interfaces.msg import SetParametersResult
from rclpy.parameter import Parameter

__all__ = ["safety_names", "ParamGuard", "is_safety", "change_problem"]

@functools.cache
def safety_names() -> frozenset[str]:
    """Dotted names of every known parameter flagged ``safety`` in the schema."""
    return frozenset(name for name, spec in known_specs().items() if spec.safety)


def is_safety(name: str, safety: Iterable[str] | None = None) -> bool:
    """Whether the dotted parameter ``name`` is a safety parameter.

    Of ``safety`` when given, else of :func:`safety_names` (the schema flag).
    """
    return name in (safety_names() if safety is None else frozenset(safety))


def _number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def change_problem(name: str, ref: Any, new: Any, envelope: float) -> str | None:
    """Why changing the safety parameter ``name`` from ``ref`` to ``new`` while active is refused.

    Parameters
    ----------
    name : str
        Dotted name.
    ref : object
        Its value at activation.
    new : object
        The requested value.
    envelope : float
        Largest relative change (0: none).

    Returns
    -------
    str or None
        The reason, or None when allowed.

    """
    if _number(ref) and _number(new):
        if name.endswith("_timeout") and 0 < new <= ref:
            return None  # a shorter timeout is always safer
        if envelope > 0 and math.isfinite(new) and abs(new - ref) <= envelope * abs(ref):
            return None
        if envelope > 0:
            return (f"{name}: {new!r} is outside the envelope {ref!r} ± {envelope:g} × |value| "
                    "of a safety parameter while active (safety.change_envelope)")
    elif new == ref:
        return None
    return (f"{name}: safety parameter, read-only while the node is active "
            "(deactivate it to change it, or set safety.change_envelope)")


def _plain(p: Parameter) -> Any:
    v = p.value
    if v is None or isinstance(v, (bool, int, float, str)):
        return v
    return list(v)


class ParamGuard:
    """The on-set-parameters guard of one node (see the module docstring).

    Parameters
    ----------
    node : rclpy.node.Node
        The node; its parameters are read for the reference values.
    is_active : callable
        ``is_active() -> bool``.
    envelope : float
        ``safety.change_envelope``.
    safety : iterable of str, optional
        Dotted names of the safety parameters (default :func:`safety_names`, the schema flag).

    """

    def __init__(self, node: Any, is_active: Callable[[], bool], envelope: float = 0.0,
                 safety: Iterable[str] | None = None):
        self.node = node
        self.is_active = is_active
        self.envelope = float(envelope)
        self.safety = safety_names() if safety is None else frozenset(safety)
        self.reference: dict[str, Any] = {}
        self.accepted = 0
        self.refused = 0
        self._pending: dict[str, Any] = {}
        self.snapshot()
        node.add_on_set_parameters_callback(self._on_set)
        node.add_post_set_parameters_callback(self._on_applied)

    def close(self) -> None:
        """Stop guarding (lifecycle cleanup)."""
        self.node.remove_on_set_parameters_callback(self._on_set)
        self.node.remove_post_set_parameters_callback(self._on_applied)

    def snapshot(self) -> None:
        """Take the current values as the reference of the envelope (at activation)."""
        self.reference = {}
        for name, p in self.node._parameters.items():  # noqa: SLF001 - all declared ones
            if is_safety(name, self.safety):
                self.reference[name] = _plain(p)

    def _on_set(self, params: list[Parameter]) -> SetParametersResult:
        active = bool(self.is_active())
        self._pending = {}
        for p in params:
            if not is_safety(p.name, self.safety):
                continue
            new = _plain(p)
            if active and p.name in self.reference:
                why = change_problem(p.name, self.reference[p.name], new, self.envelope)
                if why is not None:
                    self.refused += 1
                    self.node.get_logger().warning(f"parameter change refused: {why}")
                    return SetParametersResult(successful=False, reason=why)
            if self.node.has_parameter(p.name):
                self._pending[p.name] = _plain(self.node.get_parameter(p.name))
        return SetParametersResult(successful=True)

    def _on_applied(self, params: list[Parameter]) -> None:
        lines = [f"{p.name}: {self._pending.get(p.name)!r} -> {_plain(p)!r}" for p in params
                 if is_safety(p.name, self.safety)]
        self._pending = {}
        if lines:
            self.accepted += len(lines)
            state = "active" if self.is_active() else "inactive"
            self.node.get_logger().info(f"safety parameter changed ({state}): "
                                        + "; ".join(lines))
