"""Flat, labelled views of the core's frozen output records (for logging and messages)."""

from __future__ import annotations

from dataclasses import fields
from typing import Any


def flat_fields(record: Any) -> dict[str, float]:
    """``name -> value`` for every field of a dataclass; pairs become ``name_0``, ``name_1``."""
    out: dict[str, float] = {}
    for f in fields(record):
        v = getattr(record, f.name)
        if isinstance(v, tuple):
            out[f.name + "_0"], out[f.name + "_1"] = v
        else:
            out[f.name] = v
    return out
