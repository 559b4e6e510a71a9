"""ROS 2 parameters declared once from the schema and loaded through the core's loader.

A node lists its :class:`Section` s (schema class, dotted prefix). At configure,
:class:`NodeParameters`

1. hands the process's ``--params-file`` files and ``-p`` overrides (:func:`ros_sources`) to
   :func:`hpa_core.loader.read`, the path every tool loads through: an unknown name, a value
   of the wrong type or out of range in any file stops here, with a
   :class:`hpa_core.params.ConfigError` naming the parameter and the file (or ``-p``), which
   :func:`hpa_ros.main.run_node` turns into exit code 2 (rclpy alone ignores undeclared names
   and the sections a node does not mount);
2. declares every leaf of its sections as one ROS parameter, with a
   :class:`ParameterDescriptor` that carries the description with units, the allowed range
   (``FloatingPointRange`` / ``IntegerRange`` where the schema bounds it, the exact text in
   ``additional_constraints``) and ``read_only`` for values that need a restart;
3. validates the declared values section by section with
   :func:`hpa_core.loader.build_section` (required keys, cross-field checks).

Parameters are declared with ``dynamic_typing`` so that a YAML file the offline simulator
accepts (``duration: 2`` for a float) is accepted by the nodes too; the core validates the
type. Runtime changes (``ros2 param set``) are validated the same way and applied only when
the whole section still validates; otherwise they are rejected with the core's reason.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from hpa_core.params import ConfigError, ParamSpec, unflatten
from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
    SetParametersResult,
)
from rclpy.exceptions import (
    InvalidParameterTypeException,
    InvalidParameterValueException,
    ParameterException,
)
from rclpy.node import Node
from rclpy.parameter import Parameter

from hpa_core import loader

__all__ = ["Section", "NodeParameters", "descriptor_for", "section_values", "ros_sources"]

_BIG = sys.float_info.max
_ROS_TYPE = {
    float: ParameterType.PARAMETER_DOUBLE,
    int: ParameterType.PARAMETER_INTEGER,
    bool: ParameterType.PARAMETER_BOOL,
    str: ParameterType.PARAMETER_STRING,
    tuple: ParameterType.PARAMETER_DOUBLE_ARRAY,
}


@dataclass(frozen=True)
class Section(loader.Section):
    """A schema section a node mounts (:class:`hpa_core.loader.Section`), plus its runtime rule.

    Attributes
    ----------
    read_only : bool or callable
        True, or a predicate on the dotted name, for parameters that cannot change at runtime.

    """

    read_only: bool | Callable[[str], bool] = False

    def is_read_only(self, name: str) -> bool:
        """Whether ``name`` (dotted) may only be set at start-up."""
        ro = self.read_only
        return bool(ro(name)) if callable(ro) else bool(ro)

    def build(self, flat: Mapping[str, Any], origins: Mapping[str, str] | None = None) -> Any:
        """Validate this section's values (dotted names) into its schema object."""
        return loader.build_section(self, unflatten(flat), origins)


_SKIP_ONE = {"-r", "--remap", "-e", "--enclave", "--log-level", "--log-config-file",
             "--log-file-name"}


def ros_sources(argv: Sequence[str], node: str | None = None
                ) -> tuple[list[str], list[tuple[str, Any]]]:
    """The parameter files and ``-p`` overrides in the ``--ros-args`` of ``argv``, in order.

    ``node`` (fully qualified) drops ``-p other_node:name:=value`` overrides of other nodes.
    """
    files: list[str] = []
    overrides: list[tuple[str, Any]] = []
    in_ros = False
    it = iter(list(argv)[1:])
    for a in it:
        if a == "--ros-args":
            in_ros = True
        elif a == "--":
            in_ros = False
        elif not in_ros:
            continue
        elif a == "--params-file":
            files.append(next(it, ""))
        elif a in ("-p", "--param"):
            name, value = loader.parse_override(next(it, ""))
            target, sep, name = name.rpartition(":")
            if sep and node is not None and target.strip("/") not in (
                    node.strip("/"), node.rsplit("/", 1)[-1]):
                continue
            overrides.append((name, value))
        elif a in _SKIP_ONE:
            next(it, None)
    return files, overrides


def descriptor_for(spec: ParamSpec, read_only: bool = False) -> ParameterDescriptor:
    """The ROS parameter descriptor of one schema leaf (units, range, choices, default)."""
    constraints = [f"allowed: {spec.range_text()}"]
    if spec.length:
        constraints.append(f"{spec.length} values")
    constraints.append("required" if spec.required else f"default: {spec.default!r}")
    if read_only:
        constraints.append("read-only after start-up")
    d = ParameterDescriptor(
        name=spec.name,
        type=_ROS_TYPE.get(spec.type, ParameterType.PARAMETER_NOT_SET),
        description=f"{spec.description} [{spec.units}]",
        additional_constraints="; ".join(constraints),
        read_only=read_only,
        dynamic_typing=True,
    )
    if spec.type is float and (spec.lo is not None or spec.hi is not None):
        lo = -_BIG if spec.lo is None else float(spec.lo)
        hi = _BIG if spec.hi is None else float(spec.hi)
        d.floating_point_range = [FloatingPointRange(from_value=lo, to_value=hi, step=0.0)]
    elif spec.type is int and spec.lo is not None and spec.hi is not None:
        d.integer_range = [IntegerRange(from_value=int(spec.lo), to_value=int(spec.hi), step=1)]
    return d


def _default_value(spec: ParamSpec) -> Any:
    if spec.required:
        return None
    if spec.type is tuple:
        return [float(v) for v in spec.default]
    if spec.type is float:
        return float(spec.default)
    return spec.default


def _plain(value: Any) -> Any:
    """ROS parameter value to the plain Python value the core validates."""
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    try:
        return list(value)
    except TypeError:
        return value


def section_values(node: Node, section: Section) -> dict[str, Any]:
    """Current dotted-name values of one section; unset (required, not given) ones omitted."""
    out: dict[str, Any] = {}
    for spec in section.specs():
        p = node.get_parameter(spec.name)
        if p.type_ != Parameter.Type.NOT_SET:
            out[spec.name] = _plain(p.value)
    return out


class NodeParameters:
    """Declares, validates and reconfigures the parameters of one node.

    Parameters
    ----------
    node : rclpy.node.Node
    sections : iterable of Section
    on_change : callable, optional
        ``on_change(changed: dict[key, object]) -> None`` with the newly validated objects of
        the sections a runtime change touched; it may raise :class:`ConfigError` to reject.
    argv : sequence of str, optional
        The process's command line (default the node's ``ros_argv``, else ``sys.argv``).

    Raises
    ------
    ConfigError
        At construction, naming the first invalid parameter and the file (or ``-p``) it is in.

    """

    def __init__(self, node: Node, sections: Iterable[Section],
                 on_change: Callable[[dict[str, Any]], None] | None = None,
                 argv: Sequence[str] | None = None):
        self.node = node
        self.sections = list(sections)
        self.on_change = on_change
        argv = argv if argv is not None else getattr(node, "ros_argv", None) or sys.argv
        fq = node.get_fully_qualified_name()
        files, overrides = ros_sources(argv, fq)
        #: every file and override checked by the core's loader (unknown names, types, ranges)
        self.loaded = loader.read(files, overrides, node=fq)
        self._owner: dict[str, Section] = {}
        for sec in self.sections:
            for spec in sec.specs():
                if spec.name in self._owner:
                    raise ConfigError(spec.name, "declared by two parameter sections")
                self._owner[spec.name] = sec
                self._declare(spec, sec.is_read_only(spec.name))
        self.values: dict[str, Any] = {}
        for sec in self.sections:
            self.values[sec.key] = sec.build(section_values(node, sec), self.loaded.origins)
        node.add_on_set_parameters_callback(self._on_set)

    def close(self) -> None:
        """Stop validating runtime changes (lifecycle cleanup); the parameters stay declared."""
        self.node.remove_on_set_parameters_callback(self._on_set)

    def __getitem__(self, key: str) -> Any:
        return self.values[key]

    def _declare(self, spec: ParamSpec, read_only: bool) -> None:
        if self.node.has_parameter(spec.name):  # configured before (lifecycle cleanup)
            return
        try:
            self.node.declare_parameter(spec.name, _default_value(spec),
                                        descriptor_for(spec, read_only))
        except (InvalidParameterValueException, InvalidParameterTypeException,
                ParameterException) as exc:
            # rclpy refused the override (descriptor range): let the core word the reason
            given = getattr(self.node, "_parameter_overrides", {}).get(spec.name)
            if given is not None:
                spec.check(_plain(given.value))
            raise ConfigError(spec.name, f"{exc} (allowed: {spec.range_text()} "
                                         f"{spec.units})") from exc

    def _on_set(self, params: list[Parameter]) -> SetParametersResult:
        touched: dict[str, dict[str, Any]] = {}
        for p in params:
            sec = self._owner.get(p.name)
            if sec is None:
                continue  # a parameter of rclpy itself (use_sim_time, ...)
            if p.type_ == Parameter.Type.NOT_SET:
                return SetParametersResult(successful=False,
                                           reason=f"{p.name}: cannot be undeclared")
            flat = touched.setdefault(sec.key, section_values(self.node, sec))
            flat[p.name] = _plain(p.value)
        if not touched:
            return SetParametersResult(successful=True)
        changed: dict[str, Any] = {}
        try:
            for sec in self.sections:
                if sec.key in touched:
                    changed[sec.key] = sec.build(touched[sec.key])
            if self.on_change is not None:
                self.on_change(changed)
        except ConfigError as exc:
            self.node.get_logger().warning(f"parameter change rejected: {exc}")
            return SetParametersResult(successful=False, reason=str(exc))
        self.values.update(changed)
        self.node.get_logger().info(
            "parameters changed: " + ", ".join(p.name for p in params))
        return SetParametersResult(successful=True)


def help_text(sections: Iterable[Section]) -> str:
    """Every parameter of the sections, one line each, for ``--help``."""
    lines = []
    for sec in sections:
        for s in sec.specs():
            dflt = "required" if s.required else f"default {s.default!r}"
            lines.append(f"  {s.name} [{s.units}] {s.range_text()} ({dflt}): {s.description}")
    return "\n".join(lines)

