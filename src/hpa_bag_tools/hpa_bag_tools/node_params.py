"""The parameters the recorded nodes ran with, stored in the bag by ``hpa-record``.

A bag of the suite holds measured data only; the configuration needed to interpret it (the
rig model, the controller gains, the guidance field, ``timing.mode`` ...) lives in the nodes'
ROS parameters. :class:`ParameterCapture` asks every node whose fully qualified name matches
a pattern (default ``^/hpa/``: ``/hpa/plant``, ``/hpa/controller``, ``/hpa/guidance``) for all
its parameters through the standard ``list_parameters`` / ``get_parameters`` services, once,
when the node first appears. The recorder stores the result in ``metadata.yaml`` (and in the
``rosbag2`` metadata record of each MCAP file) as ``custom_data["hpa.parameters"]``: the text
of a ROS 2 parameter file with one section per node, usable as ``--params-file``::

    /hpa/controller:
      ros__parameters:
        controller: {rho: 7.0, ...}
        scenario: {...}

Values are those at the node's start; changes made at runtime (``ros2 param set``) are not
captured. :func:`bag_parameters` reads them back.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

CUSTOM_DATA_KEY = "hpa.parameters"
DEFAULT_NODE_PATTERN = r"^/hpa/"

__all__ = ["CUSTOM_DATA_KEY", "DEFAULT_NODE_PATTERN", "ParameterCapture", "bag_parameters",
           "parameters_yaml"]


def _python_value(value: Any) -> Any:
    """A ``rcl_interfaces/ParameterValue`` as a plain Python value (None when not set)."""
    from rcl_interfaces.msg import ParameterType

    t = value.type
    if t == ParameterType.PARAMETER_BOOL:
        return bool(value.bool_value)
    if t == ParameterType.PARAMETER_INTEGER:
        return int(value.integer_value)
    if t == ParameterType.PARAMETER_DOUBLE:
        return float(value.double_value)
    if t == ParameterType.PARAMETER_STRING:
        return str(value.string_value)
    if t == ParameterType.PARAMETER_BYTE_ARRAY:
        return [int(b) if not isinstance(b, bytes) else b[0] for b in value.byte_array_value]
    if t == ParameterType.PARAMETER_BOOL_ARRAY:
        return [bool(v) for v in value.bool_array_value]
    if t == ParameterType.PARAMETER_INTEGER_ARRAY:
        return [int(v) for v in value.integer_array_value]
    if t == ParameterType.PARAMETER_DOUBLE_ARRAY:
        return [float(v) for v in value.double_array_value]
    if t == ParameterType.PARAMETER_STRING_ARRAY:
        return [str(v) for v in value.string_array_value]
    return None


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


class ParameterCapture:
    """Fetch, once per node, all parameters of the nodes matching ``pattern``.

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
        self._clients: dict[str, tuple[Any, Any]] = {}
        self._busy: set[str] = set()
        self._announced: set[str] = set()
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
        from rcl_interfaces.srv import GetParameters, ListParameters

        for fq in self._targets():
            if fq in self.parameters or fq in self._busy:
                continue
            clients = self._clients.get(fq)
            if clients is None:
                clients = (self.node.create_client(ListParameters, f"{fq}/list_parameters"),
                           self.node.create_client(GetParameters, f"{fq}/get_parameters"))
                self._clients[fq] = clients
            lister, getter = clients
            if not (lister.service_is_ready() and getter.service_is_ready()):
                continue
            self._busy.add(fq)
            request = ListParameters.Request()
            request.depth = 0  # recursive: every parameter
            future = lister.call_async(request)
            future.add_done_callback(lambda f, _fq=fq: self._listed(_fq, f))
        done = [fq for fq in self.parameters if fq not in self._announced]
        self._announced.update(done)
        return done

    def _listed(self, fq: str, future: Any) -> None:
        from rcl_interfaces.srv import GetParameters

        try:
            names = list(future.result().result.names)
        except Exception:  # noqa: BLE001 - node went away: try again on the next poll
            self._busy.discard(fq)
            return
        request = GetParameters.Request()
        request.names = names
        getter = self._clients[fq][1]
        answer = getter.call_async(request)
        answer.add_done_callback(lambda f: self._got(fq, names, f))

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
        self.parameters[fq] = flat
        self._busy.discard(fq)

    def custom_data(self) -> dict[str, str]:
        """``{"hpa.parameters": yaml}`` for the bag's ``custom_data`` (empty if none)."""
        if not self.parameters:
            return {}
        return {CUSTOM_DATA_KEY: parameters_yaml(self.parameters)}

    def close(self) -> None:
        """Destroy the service clients."""
        for lister, getter in self._clients.values():
            for client in (lister, getter):
                try:
                    self.node.destroy_client(client)
                except Exception:  # noqa: BLE001,S110 - shutting down anyway
                    pass
        self._clients.clear()


def bag_parameters(bag: str | Path | Any) -> dict[str, dict[str, Any]]:
    """The node parameters stored in a bag, as ``{node: nested ros__parameters mapping}``.

    Parameters
    ----------
    bag : path-like or BagReader
        Bag directory (its ``metadata.yaml``) or an open :class:`~hpa_bag.reader.BagReader`.
        For a single ``.mcap`` file the ``rosbag2`` metadata record is read.

    Returns
    -------
    dict
        Empty when the bag holds no parameters.

    """
    from hpa_bag.reader import BagReader

    reader = bag if isinstance(bag, BagReader) else BagReader(bag)
    info = reader.metadata
    if info is None and reader.files:
        info = _mcap_metadata(reader.files[-1])
    text = ((info or {}).get("custom_data") or {}).get(CUSTOM_DATA_KEY)
    if not text:
        return {}
    from hpa_core.config import parse_yaml

    doc = parse_yaml(text) or {}
    return {name: dict((sec or {}).get("ros__parameters") or {}) for name, sec in doc.items()}


def _mcap_metadata(path: Path) -> dict[str, Any] | None:
    from mcap.reader import make_reader

    with open(path, "rb") as stream:
        for record in make_reader(stream).iter_metadata():
            if record.name == "rosbag2":
                text = record.metadata.get("serialized_metadata", "")
                doc = yaml.safe_load(text) or {}
                return doc.get("rosbag2_bagfile_information", doc)
    return None
