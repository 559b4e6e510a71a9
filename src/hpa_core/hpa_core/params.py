"""Declarative, validated parameters: one schema serves the core, the nodes and the docs.

Every physical constant and gain is a field of a frozen dataclass declared with :func:`param`,
which records its units, allowed range and description. :func:`build` turns a nested mapping
(as read from a ROS parameter YAML file) into the dataclass tree, and stops with a
:class:`ConfigError` naming the dotted parameter on a missing key, an unknown key, a wrong type
or a value outside its range. :func:`iter_specs` lists every parameter with its metadata, which
the ROS nodes use to declare parameters with descriptors, and the docs use to print a table.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import types
import typing
from collections.abc import Iterator, Mapping
from dataclasses import MISSING, dataclass, field
from typing import Any

__all__ = ["ConfigError", "ParamSpec", "param", "safety_section", "build", "iter_specs",
           "flatten", "unflatten"]


class ConfigError(ValueError):
    """An invalid configuration value; the message starts with the dotted parameter name.

    Attributes
    ----------
    name : str
        The dotted parameter (or the file) at fault.
    reason : str
        What is wrong with it.
    source : str or None
        Where the value came from: a parameter file, or ``-p`` for a command-line override;
        the message ends with ``(from SOURCE)``.

    """

    def __init__(self, name: str, message: str, source: str | None = None):
        text = f"{name}: {message}" + (f" (from {source})" if source else "")
        super().__init__(text)
        self.name = name
        self.reason = message
        self.source = source


@dataclass(frozen=True)
class ParamSpec:
    """Metadata of one scalar or vector parameter.

    Attributes
    ----------
    name : str
        Dotted name, e.g. ``"arm.I_0"``.
    type : type
        ``float``, ``int``, ``bool``, ``str`` or ``tuple`` (a fixed-length float vector).
    units : str
        SI units, ``"-"`` for dimensionless.
    description : str
        What the value means.
    lo, hi : float or None
        Range bounds; ``lo_open``/``hi_open`` make them strict.
    length : int or None
        Length of a vector parameter.
    choices : tuple of str or None
        Allowed values of a string parameter.
    default : Any
        Default value (meaningful when ``required`` is false).
    required : bool
        True when the key must be given.
    safety : bool
        The value bounds what the machine may do (a limit, a watchdog): a hook for tools
        that treat such parameters apart (e.g. read-only while a node is active).

    """

    name: str
    type: type
    units: str
    description: str
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    length: int | None = None
    choices: tuple[str, ...] | None = None
    default: Any = None
    required: bool = True
    safety: bool = False

    def range_text(self) -> str:
        """Human-readable range, e.g. ``(0, inf)`` or ``{a, b}``."""
        if self.choices:
            return "{" + ", ".join(self.choices) + "}"
        if self.type is bool:
            return "{true, false}"
        if self.lo is None and self.hi is None:
            return "any"
        lo = "-inf" if self.lo is None else f"{self.lo:g}"
        hi = "inf" if self.hi is None else f"{self.hi:g}"
        left = "(" if (self.lo_open or self.lo is None) else "["
        right = ")" if (self.hi_open or self.hi is None) else "]"
        return f"{left}{lo}, {hi}{right}"

    def check(self, value: Any) -> Any:
        """Validate and normalise one value; raise :class:`ConfigError` naming the parameter."""
        if self.type is bool:
            if not isinstance(value, bool):
                raise ConfigError(self.name, f"expected true/false, got {value!r}")
            return value
        if self.type is str:
            if not isinstance(value, str):
                raise ConfigError(self.name, f"expected a string, got {value!r}")
            if self.choices and value not in self.choices:
                raise ConfigError(self.name, f"must be one of {self.range_text()}, got {value!r}")
            return value
        if self.type is int:
            if isinstance(value, bool) or not isinstance(value, int):
                raise ConfigError(self.name, f"expected an integer, got {value!r}")
            self._check_range(float(value), value)
            return value
        if self.type is tuple:
            if not isinstance(value, (list, tuple)):
                raise ConfigError(self.name, f"expected a list of {self.length} numbers, got {value!r}")
            if self.length is not None and len(value) != self.length:
                raise ConfigError(
                    self.name, f"expected {self.length} numbers, got {len(value)}: {value!r}"
                )
            out = tuple(self._number(v) for v in value)
            for v in out:
                self._check_range(v, value)
            return out
        v = self._number(value)
        self._check_range(v, value)
        return v

    def _number(self, value: Any) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            unit = "" if self.units == "-" else f" in {self.units}"
            raise ConfigError(self.name, f"expected a number{unit}, got {value!r}")
        v = float(value)
        if not math.isfinite(v):
            raise ConfigError(self.name, f"must be finite, got {value!r}")
        return v

    def _check_range(self, v: float, shown: Any) -> None:
        bad = (
            (self.lo is not None and (v < self.lo or (self.lo_open and v == self.lo)))
            or (self.hi is not None and (v > self.hi or (self.hi_open and v == self.hi)))
        )
        if bad:
            raise ConfigError(
                self.name, f"{shown!r} {self.units} is outside the allowed range {self.range_text()}"
            )


def param(
    units: str,
    description: str,
    lo: float | None = None,
    hi: float | None = None,
    *,
    lo_open: bool = False,
    hi_open: bool = False,
    length: int | None = None,
    choices: tuple[str, ...] | None = None,
    default: Any = MISSING,
    safety: bool = False,
) -> Any:
    """Declare a dataclass field as a parameter with units, range and description.

    ``safety`` marks a parameter that bounds what the machine may do (:class:`ParamSpec`).
    """
    meta = dict(
        safety=safety,
        units=units,
        description=description,
        lo=lo,
        hi=hi,
        lo_open=lo_open,
        hi_open=hi_open,
        length=length,
        choices=choices,
    )
    if default is MISSING:
        return field(metadata={"param": meta})
    return field(default=default, metadata={"param": meta})


@functools.cache
def _type_hints(cls: type) -> dict[str, Any]:
    # resolving the string annotations costs ~0.1 ms per field; a sweep validates thousands
    return typing.get_type_hints(cls)


def _field_type(cls: type, f: dataclasses.Field) -> Any:
    return _type_hints(cls)[f.name]


def _scalar_type(tp: Any) -> type:
    origin = typing.get_origin(tp)
    if origin is tuple or tp is tuple:
        return tuple
    if origin in (typing.Union, types.UnionType):
        raise TypeError("optional parameters are not supported")
    return tp


def _spec(cls: type, f: dataclasses.Field, prefix: str) -> ParamSpec:
    meta = f.metadata["param"]
    required = f.default is MISSING
    return ParamSpec(
        name=prefix + f.name,
        type=_scalar_type(_field_type(cls, f)),
        default=None if required else f.default,
        required=required,
        **meta,
    )


def safety_section(cls: type) -> type:
    """Mark every parameter of a schema class (and of its nested sections) as safety.

    As if each were declared ``safety=True`` (:attr:`ParamSpec.safety`).
    """
    cls.__hpa_safety__ = True
    return cls


def iter_specs(cls: type, prefix: str = "", safety: bool = False) -> Iterator[ParamSpec]:
    """Yield the :class:`ParamSpec` of every leaf parameter of a schema class, depth first.

    ``safety`` (or a class marked with :func:`safety_section`) marks every leaf below as a
    safety parameter.
    """
    safety = safety or bool(cls.__dict__.get("__hpa_safety__", False))
    for f in dataclasses.fields(cls):
        tp = _field_type(cls, f)
        if dataclasses.is_dataclass(tp):
            yield from iter_specs(tp, prefix + f.name + ".", safety)
        else:
            spec = _spec(cls, f, prefix)
            yield dataclasses.replace(spec, safety=True) if safety and not spec.safety else spec


def build(cls: type, data: Mapping[str, Any] | None, prefix: str = "") -> Any:
    """Build and validate a schema dataclass from a nested mapping.

    Parameters
    ----------
    cls : type
        A dataclass whose fields are declared with :func:`param` or are dataclasses.
    data : Mapping
        Nested mapping of values; sections missing entirely use their defaults when every
        field has one.
    prefix : str
        Dotted prefix of ``cls`` in the whole configuration, used in error messages.

    Returns
    -------
    object
        The frozen dataclass instance. Its ``validate()`` method, when defined, is called for
        cross-field checks and may raise :class:`ConfigError`.

    """
    data = {} if data is None else data
    if not isinstance(data, Mapping):
        raise ConfigError(prefix.rstrip(".") or "<root>", f"expected a mapping, got {data!r}")
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - names)
    if unknown:
        raise ConfigError(prefix + unknown[0], f"unknown parameter (known: {', '.join(sorted(names))})")
    values: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        tp = _field_type(cls, f)
        if dataclasses.is_dataclass(tp):
            values[f.name] = build(tp, data.get(f.name), prefix + f.name + ".")
            continue
        spec = _spec(cls, f, prefix)
        if f.name in data:
            values[f.name] = spec.check(data[f.name])
        elif not spec.required:
            values[f.name] = spec.default
        else:
            raise ConfigError(spec.name, f"missing required parameter ({spec.units}, {spec.description})")
    obj = cls(**values)
    check = getattr(obj, "validate", None)
    if check is not None:
        check(prefix)
    return obj


def flatten(data: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Flatten a nested mapping into dotted keys (the ROS 2 parameter naming)."""
    out: dict[str, Any] = {}
    for k, v in data.items():
        if isinstance(v, Mapping):
            out.update(flatten(v, prefix + str(k) + "."))
        else:
            out[prefix + str(k)] = v
    return out


def unflatten(flat: Mapping[str, Any]) -> dict[str, Any]:
    """Inverse of :func:`flatten`."""
    out: dict[str, Any] = {}
    for key, v in flat.items():
        node = out
        parts = key.split(".")
        for p in parts[:-1]:
            node = node.setdefault(p, {})
        node[parts[-1]] = v
    return out


def as_dict(obj: Any) -> dict[str, Any]:
    """Nested plain mapping of a schema instance (tuples become lists), e.g. for YAML dumps."""
    out: dict[str, Any] = {}
    for f in dataclasses.fields(obj):
        v = getattr(obj, f.name)
        if dataclasses.is_dataclass(v):
            out[f.name] = as_dict(v)
        elif isinstance(v, tuple):
            out[f.name] = list(v)
        else:
            out[f.name] = v
    return out
