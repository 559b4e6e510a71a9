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



CHUNK = 256  # rows converted to arrays at a time


class RowLog:
    """Rows of values, one per sample, as column arrays at the end.

    Every ``CHUNK`` rows are converted to arrays while they are still in the processor's
    cache (a run's rows converted at its end cost ~3 µs per sample more: every value is a
    pointer to chase) and the chunks are joined by :meth:`columns`: the same values as
    ``np.asarray`` of each column's list (tested); float columns stay float64.

    Parameters
    ----------
    keys : tuple of str
        The name of each value of a row, in order.

    """

    def __init__(self, keys: Sequence[str]) -> None:
        self.keys = tuple(keys)
        self.rows: list[tuple] = []
        self._chunks: list[list[np.ndarray]] = []

    def append(self, row: tuple) -> None:
        """Keep one row (``len(keys)`` values)."""
        self.rows.append(row)
        if len(self.rows) >= CHUNK:
            self._flush()

    def _flush(self) -> None:
        if self.rows:
            self._chunks.append(self._convert(self.rows))
            self.rows = []

    def _convert(self, rows: list[tuple]) -> list[np.ndarray]:
        """One array per key of ``rows``."""
        if len(rows[0]) != len(self.keys):
            raise ValueError(f"{len(rows[0])} values in a row for {len(self.keys)} keys")
        return [np.asarray(column(rows, i)) for i in range(len(self.keys))]

    def columns(self, prefix: str = "") -> dict[str, np.ndarray]:
        """``prefix + key -> array`` of every value logged, in key order."""
        self._flush()
        chunks = self._chunks
        if not chunks:
            return {}
        return {prefix + key: (chunks[0][i] if len(chunks) == 1
                               else np.concatenate([c[i] for c in chunks]))
                for i, key in enumerate(self.keys)}


class RecordLog(RowLog):
    """The :func:`flat_fields` of equally typed records, one record per sample, as columns.

    Appending keeps the tuple of the record's field values (floats and pairs, which the
    garbage collector stops tracking), not the record: no dict per sample, no growing set of
    tracked objects for every collection to walk. The first record fixes the type.
    """

    def __init__(self) -> None:
        super().__init__(())
        self._get: attrgetter | None = None
        self._pairs: tuple[bool, ...] = ()

    def append(self, record: object) -> None:  # type: ignore[override]
        """Keep ``record``'s field values."""
        if self._get is None:
            names = _names(record)
            self._pairs = tuple(isinstance(getattr(record, name), tuple) for name, _, _ in names)
            self.keys = tuple(k for (name, n0, n1), pair in zip(names, self._pairs, strict=True)
                              for k in ((n0, n1) if pair else (name,)))
            # one getter of every field (a tuple even for a record of one field)
            get = attrgetter(*(name for name, _, _ in names))
            self._get = get if len(names) > 1 else (lambda r: (get(r),))
        super().append(self._get(record))

    def _convert(self, rows: list[tuple]) -> list[np.ndarray]:
        out = []
        for i, pair in enumerate(self._pairs):
            vals = column(rows, i)
            if pair:
                out += [np.asarray(column(vals, 0)), np.asarray(column(vals, 1))]
            else:
                out.append(np.asarray(vals))
        return out


def column(rows: Sequence[Sequence], i: int) -> list:
    """``[row[i] for row in rows]``.

    Unlike ``zip(*rows)``, which holds one live iterator per row, this allocates one list: a
    transpose of a long run's rows by ``zip`` can trigger a full garbage collection (tens of
    ms in a process that has imported numba).
    """
    return [r[i] for r in rows]


def flat_columns(records: Sequence[object], prefix: str = "") -> dict[str, np.ndarray]:
    """:meth:`RecordLog.columns` of ``records`` (equally typed)."""
    log = RecordLog()
    for r in records:
        log.append(r)
    return log.columns(prefix)
