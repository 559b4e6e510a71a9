"""The parameters the recorded nodes ran with, stored in the bag by ``hpa-record``.

A bag of the suite holds measured data only; the configuration needed to interpret it (the
rig model, the controller gains, the guidance field, ``timing.mode`` ...) lives in the nodes'
ROS parameters. :class:`ParameterCapture` asks every node whose fully qualified name matches
a pattern (default ``^/hpa/``: ``/hpa/plant``, ``/hpa/controller``, ``/hpa/guidance``) for all
its parameters through the standard ``list_parameters`` / ``get_parameters`` services (rclpy's
:class:`rclpy.parameter_client.AsyncParameterClient`) when the node first appears, and again
when its list of parameter names changes (checked every :data:`RECHECK_PERIOD` s: a managed
node declares its parameters when it is configured, after it appeared). The recorder stores
the result in ``metadata.yaml`` (and in the ``rosbag2`` metadata record of each MCAP file)
as ``custom_data["hpa.parameters"]``: the text of a ROS 2 parameter file with one section
per node, usable as ``--params-file``::

    /hpa/controller:
      ros__parameters:
        controller: {rho: 7.0, ...}
        scenario: {...}

Values are those at the node's start; changes made at runtime (``ros2 param set``) are not
captured. :func:`hpa_analysis.node_params.bag_parameters` reads them back.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from typing import Any

import yaml

CUSTOM_DATA_KEY = "hpa.parameters"
DEFAULT_NODE_PATTERN = r"^/hpa/"
#: how often a captured node's parameter names are listed again [s]
RECHECK_PERIOD = 0.5

__all__ = ["CUSTOM_DATA_KEY", "DEFAULT_NODE_PATTERN", "ParameterCapture", "parameters_yaml"]


def _python_value(value: Any) -> Any:
    """A ``rcl_interfaces/ParameterValue`` as a plain Python value (None when not set).

    :func:`rclpy.parameter.parameter_value_to_python`, with a byte array as a list of ints
    (rclpy gives one-byte ``bytes`` objects, which YAML would store as ``!!binary``).
    """
    from rclpy.parameter import parameter_value_to_python

    try:
        v = parameter_value_to_python(value)
    except RuntimeError:  # a type this rclpy does not know: not stored
        return None
    if isinstance(v, list):
        return [b[0] if isinstance(b, bytes) else b for b in v]
    return v


def _nest(flat: Mapping[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key in sorted(flat):
        node = out
        parts = key.split(".")
        for p in parts[:-1]:
            nxt = node.setdefault(p, {})
            if not isinstance(nxt, dict):  # a leaf and a section of the same name: keep the leaf
                break
            node = nxt
        else:
            node[parts[-1]] = flat[key]
    return out


def parameters_yaml(per_node: Mapping[str, Mapping[str, Any]]) -> str:
    """ROS 2 parameter-file text with one ``ros__parameters`` section per node.

    Parameters
    ----------
    per_node : mapping
        Fully qualified node name to ``{dotted.name: value}``.

    Returns
    -------
    str
        YAML text (floats written with ``repr``, so they read back exactly).

    """
    doc = {name: {"ros__parameters": _nest(flat)} for name, flat in sorted(per_node.items())}
    return yaml.safe_dump(doc, sort_keys=True, default_flow_style=None, width=100)


#: parameters a node has before it is configured (rclpy's own, and the suite's lifecycle
#: ``autostart`` flag, declared at construction); a node with no others is not configured yet
BUILTIN_PARAMETERS = frozenset({"use_sim_time", "start_type_description_service", "autostart"})


class ParameterCapture:
    """Fetch, once per node, all parameters of the nodes matching ``pattern``.

    A node that has only the built-in parameters (a lifecycle node before ``configure``) is
    asked again on later polls until it has declared its own.

    Parameters
    ----------
    node : rclpy.node.Node
        The recorder's node (its executor must be spinning for the answers to arrive).
    pattern : str
        Regular expression (``re.search``) on the fully qualified node name.

    Attributes
    ----------
    parameters : dict
        Node name to ``{dotted.name: value}`` for every node answered so far.

    """

    def __init__(self, node: Any, pattern: str = DEFAULT_NODE_PATTERN) -> None:
        self.node = node
        self.pattern = re.compile(pattern)
        self.parameters: dict[str, dict[str, Any]] = {}
        self._clients: dict[str, Any] = {}
        self._busy: set[str] = set()
        self._announced: dict[str, int] = {}  # node -> version announced
        self._version: dict[str, int] = {}
        self._checked: dict[str, float] = {}
        own_ns = node.get_namespace().rstrip("/")
        self._own = f"{own_ns}/{node.get_name()}"

    def _targets(self) -> list[str]:
        out = []
        try:
            names = self.node.get_node_names_and_namespaces()
        except Exception:  # noqa: BLE001 - graph query failed: next poll
            return out
        for name, ns in names:
            fq = f"{ns.rstrip('/')}/{name}"
            if fq != self._own and self.pattern.search(fq):
                out.append(fq)
        return out

    def poll(self) -> list[str]:
        """Start requests for newly seen nodes; return the nodes completed since the last call."""
        import time

        from rclpy.parameter_client import AsyncParameterClient

        now = time.monotonic()
        for fq in self._targets():
            if fq in self._busy:
                continue
            if fq in self.parameters and now - self._checked.get(fq, 0.0) < RECHECK_PERIOD:
                continue
            client = self._clients.get(fq)
            if client is None:
                client = AsyncParameterClient(self.node, fq)
                self._clients[fq] = client
            if not client.services_are_ready():
                continue
            self._busy.add(fq)
            self._checked[fq] = now
            # depth None: recursive, every parameter; the answer comes on the node's executor
            client.list_parameters(callback=lambda f, _fq=fq: self._listed(_fq, f))
        done = [fq for fq in self.parameters
                if self._announced.get(fq) != self._version.get(fq)]
        for fq in done:
            self._announced[fq] = self._version.get(fq, 0)
        return done

    def _listed(self, fq: str, future: Any) -> None:
        try:
            names = list(future.result().result.names)
        except Exception:  # noqa: BLE001 - node went away: try again on the next poll
            self._busy.discard(fq)
            return
        if fq in self.parameters and set(names) == set(self.parameters[fq]):
            self._busy.discard(fq)  # unchanged since the capture
            return
        self._clients[fq].get_parameters(names, callback=lambda f: self._got(fq, names, f))

    def _got(self, fq: str, names: list[str], future: Any) -> None:
        try:
            values = list(future.result().values)
        except Exception:  # noqa: BLE001
            self._busy.discard(fq)
            return
        flat = {}
        for name, value in zip(names, values, strict=False):
            v = _python_value(value)
            if v is not None:
                flat[name] = v
        self._busy.discard(fq)
        if not set(flat) - BUILTIN_PARAMETERS:
            # a lifecycle node declares its parameters when it is configured: not yet, so
            # ask again on a later poll instead of storing an empty set for good
            return
        self.parameters[fq] = flat
        self._version[fq] = self._version.get(fq, 0) + 1

    def custom_data(self) -> dict[str, str]:
        """``{"hpa.parameters": yaml}`` for the bag's ``custom_data`` (empty if none)."""
        if not self.parameters:
            return {}
        return {CUSTOM_DATA_KEY: parameters_yaml(self.parameters)}

    def close(self) -> None:
        """Forget the parameter clients.

        rclpy 7.1's ``AsyncParameterClient`` has no ``destroy()``: its service clients go
        with :attr:`node` (``destroy_node``), which the recorder calls right after.
        """
        self._clients.clear()
