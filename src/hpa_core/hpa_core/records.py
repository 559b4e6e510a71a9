"""Flat, labelled views of the core's frozen output records (for logging and messages)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import MISSING, fields
from operator import attrgetter

import numpy as np

_NAMES: dict[type, tuple[tuple[str, str, str], ...]] = {}


def fast_init(cls: type) -> type:
    """Give a frozen dataclass an ``__init__`` that fills the instance dict directly.

    The generated ``__init__`` of a frozen dataclass sets every field through
    ``object.__setattr__`` (≈ 0.1 µs a field); the records made once or twice per sample
    (measurement, loop step, controller output) cost 0.7–2.4 µs each that way. This one takes
    the same arguments (defaults included) and builds the same object: fields in order in
    ``__dict__``, equality, hash, repr, ``dataclasses.replace`` and the frozen guard unchanged
    (tested). Apply it above ``@dataclass(frozen=True)``; fields must be plain (no
    ``default_factory``, ``init=False`` or ``kw_only``) and there must be no ``__post_init__``.
    """
    flds = fields(cls)
    if hasattr(cls, "__post_init__") or any(
            f.default_factory is not MISSING or not f.init or f.kw_only for f in flds):
        raise TypeError(f"fast_init: {cls.__name__} has fields or hooks it does not support")
    ns: dict[str, object] = {}
    params = []
    for f in flds:
        if f.default is MISSING:
            params.append(f.name)
        else:
            ns["_default_" + f.name] = f.default
            params.append(f"{f.name}=_default_{f.name}")
    body = "".join(f"    d[{f.name!r}] = {f.name}\n" for f in flds)
    exec(f"def __init__(self, {', '.join(params)}):\n    d = self.__dict__\n{body}", ns)
    init = ns["__init__"]
    init.__qualname__ = f"{cls.__qualname__}.__init__"  # type: ignore[attr-defined]
    init.__doc__ = cls.__init__.__doc__
    cls.__init__ = init  # type: ignore[misc]
    return cls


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



class RecordLog:
    """The values of equally typed records, one tuple per record; flat columns at the end.

    For a run's per-sample log: appending keeps a tuple of the record's field values (floats
    and pairs, which the garbage collector stops tracking), not the record, so neither a dict
    per sample nor a growing set of tracked objects for every collection to walk.
    """

    def __init__(self) -> None:
        self._names: tuple[tuple[str, str, str], ...] = ()
        self._get: attrgetter | None = None
        self.rows: list[tuple] = []

    def append(self, record: object) -> None:
        """Keep ``record``'s field values (the first record fixes the type)."""
        if self._get is None:
            self._names = _names(record)
            self._get = attrgetter(*(name for name, _, _ in self._names))
        self.rows.append(self._get(record))

    def columns(self, prefix: str = "") -> dict[str, np.ndarray]:
        """``prefix + key -> array`` for every :func:`flat_fields` key, in field order.

        The same arrays as ``np.asarray`` of each key's values collected record by record
        (tested).
        """
        out: dict[str, np.ndarray] = {}
        rows = self.rows
        if not rows:
            return out
        if len(self._names) == 1:  # attrgetter of one name returns the value, not a tuple
            rows = [(r,) for r in rows]
        for i, (name, n0, n1) in enumerate(self._names):
            vals = column(rows, i)
            if isinstance(vals[0], tuple):
                out[prefix + n0] = np.asarray(column(vals, 0))
                out[prefix + n1] = np.asarray(column(vals, 1))
            else:
                out[prefix + name] = np.asarray(vals)
        return out


def column(rows: Sequence[Sequence], i: int) -> list:
    """``[row[i] for row in rows]``.

    Unlike ``zip(*rows)``, which holds one live iterator per row, this allocates one list: a
    transpose of a long run's rows by ``zip`` triggers a full garbage collection (tens of ms
    in a process that has imported numba).
    """
    return [r[i] for r in rows]

def flat_columns(records: Sequence[object], prefix: str = "") -> dict[str, np.ndarray]:
    """:meth:`RecordLog.columns` of ``records`` (equally typed)."""
    log = RecordLog()
    for r in records:
        log.append(r)
    return log.columns(prefix)
