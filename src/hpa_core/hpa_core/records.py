"""Flat, labelled views of the core's frozen output records (for logging and messages)."""

from __future__ import annotations

from dataclasses import fields


def flat_fields(record: object) -> dict[str, float]:
    """``name -> value`` for every field of a dataclass; pairs become ``name_0``, ``name_1``."""
    out: dict[str, float] = {}
    for f in fields(record):  # type: ignore[arg-type]  # a dataclass instance
        v = getattr(record, f.name)
        if isinstance(v, tuple):
            out[f.name + "_0"], out[f.name + "_1"] = v
        else:
            out[f.name] = v
    return out
