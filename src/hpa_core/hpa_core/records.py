"""Flat, labelled views of the core's frozen output records (for logging and messages)."""

from __future__ import annotations

from dataclasses import fields

_NAMES: dict[type, tuple[tuple[str, str, str], ...]] = {}


def flat_fields(record: object) -> dict[str, float]:
    """``name -> value`` for every field of a dataclass; pairs become ``name_0``, ``name_1``."""
    names = _NAMES.get(type(record))
    if names is None:  # once per record type: dataclasses.fields is slow per call
        names = tuple((f.name, f.name + "_0", f.name + "_1")
                      for f in fields(record))  # type: ignore[arg-type]  # a dataclass
        _NAMES[type(record)] = names
    out: dict[str, float] = {}
    for name, n0, n1 in names:
        v = getattr(record, name)
        if isinstance(v, tuple):
            out[n0], out[n1] = v
        else:
            out[name] = v
    return out
