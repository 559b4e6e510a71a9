"""Flat, labelled views of the core's frozen output records (for logging and messages)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import fields

import numpy as np

_NAMES: dict[type, tuple[tuple[str, str, str], ...]] = {}


def _names(record: object) -> tuple[tuple[str, str, str], ...]:
    names = _NAMES.get(type(record))
    if names is None:  # once per record type: dataclasses.fields is slow per call
        names = tuple((f.name, f.name + "_0", f.name + "_1")
                      for f in fields(record))  # type: ignore[arg-type]  # a dataclass
        _NAMES[type(record)] = names
    return names


def flat_fields(record: object) -> dict[str, float]:
    """``name -> value`` for every field of a dataclass; pairs become ``name_0``, ``name_1``."""
    names = _names(record)
    out: dict[str, float] = {}
    for name, n0, n1 in names:
        v = getattr(record, name)
        if isinstance(v, tuple):
            out[n0], out[n1] = v
        else:
            out[name] = v
    return out


def flat_columns(records: Sequence[object], prefix: str = "") -> dict[str, np.ndarray]:
    """Columns of the :func:`flat_fields` of equally typed records, keys with ``prefix``.

    The same arrays as ``np.asarray`` of each key's values collected record by record
    (tested), built once at the end of a run instead of a dict per sample.
    """
    out: dict[str, np.ndarray] = {}
    if not records:
        return out
    for name, n0, n1 in _names(records[0]):
        vals = [getattr(r, name) for r in records]
        if isinstance(vals[0], tuple):
            v0, v1 = zip(*vals, strict=True)
            out[prefix + n0], out[prefix + n1] = np.asarray(v0), np.asarray(v1)
        else:
            out[prefix + name] = np.asarray(vals)
    return out
