"""Results of a sweep on disk: one JSON shard per finished point, and the assembled table.

``OUT/points/<point id>.json`` is written atomically (temporary file, then rename) as each
point finishes, so an interrupted sweep loses at most the points that were running; a rerun
skips every point whose shard exists. The point id hashes the point's whole parameter tree
and controller, so a changed configuration file never reuses a stale result.
``OUT/table.parquet`` (and ``table.csv`` on request) holds one row per point of the sweep,
in the sweep's order.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from .spec import FIXED_COLUMNS, Point, Sweep

TAIL_COLUMNS = ("status", "reason", "wall_time_s")
"""Columns after the axes; the metrics follow in name order."""


class ShardStore:
    """The ``points/`` folder of a sweep's output directory."""

    def __init__(self, out: str | Path):
        self.out = Path(out)
        self.dir = self.out / "points"
        self.dir.mkdir(parents=True, exist_ok=True)

    def path(self, pid: str) -> Path:
        """Shard file of a point."""
        return self.dir / f"{pid}.json"

    def done(self, points: Iterable[Point]) -> set[str]:
        """Ids of the points that already have a (readable) shard."""
        for stale in self.dir.glob("*.tmp*"):  # from a process killed mid-write
            stale.unlink(missing_ok=True)
        out = set()
        for p in points:
            f = self.path(p.id)
            if f.exists():
                try:
                    json.loads(f.read_text())
                    out.add(p.id)
                except (OSError, ValueError):
                    f.unlink(missing_ok=True)  # a torn write from a killed run: redo it
        return out

    def write(self, row: Mapping[str, Any]) -> None:
        """Store one finished point atomically."""
        f = self.path(row["point"])
        tmp = f.with_suffix(f".tmp{os.getpid()}")
        try:
            tmp.write_text(json.dumps(_json_safe(row), sort_keys=True))
            os.replace(tmp, f)
        finally:  # an interrupt between the two leaves no partial file behind
            tmp.unlink(missing_ok=True)

    def read(self, pid: str) -> dict[str, Any]:
        """One stored row."""
        return _from_json(json.loads(self.path(pid).read_text()))


def _json_safe(row: Mapping[str, Any]) -> dict[str, Any]:
    """Write inf and NaN as tagged strings (strict JSON), everything else as is."""
    out = {}
    for k, v in row.items():
        if isinstance(v, float) and not math.isfinite(v):
            out[k] = {"float": repr(v)}
        else:
            out[k] = v
    return out


def _from_json(row: Mapping[str, Any]) -> dict[str, Any]:
    return {k: float(v["float"]) if isinstance(v, dict) and set(v) == {"float"} else v
            for k, v in row.items()}


def assemble(sweep: Sweep, store: ShardStore) -> list[dict[str, Any]]:
    """One row per point (fixed columns, axes, status, metrics) for every finished point."""
    rows = []
    for p in sweep.points:
        if not store.path(p.id).exists():
            continue
        result = store.read(p.id)
        row = {c: None for c in sweep.axis_columns}
        row.update(p.columns())
        row.update(result)
        rows.append(row)
    return rows


def column_order(rows: list[Mapping[str, Any]], axis_columns: list[str]) -> list[str]:
    """Fixed columns, the axes, status/reason/wall time, then every metric by name."""
    head = [*FIXED_COLUMNS, *axis_columns, *TAIL_COLUMNS]
    metrics = sorted({k for r in rows for k in r} - set(head))
    return head + metrics


def write_table(rows: list[dict[str, Any]], sweep: Sweep, out: str | Path, csv: bool = False
                ) -> list[Path]:
    """Write ``table.parquet`` (and ``table.csv``); returns the paths written."""
    import pyarrow as pa
    import pyarrow.csv as pacsv
    import pyarrow.parquet as pq

    out = Path(out)
    cols = column_order(rows, sweep.axis_columns)
    data = {c: [r.get(c) for r in rows] for c in cols}
    arrays = {}
    for c, vals in data.items():
        arrays[c] = _array(pa, vals)
    meta = {"hpa_sweep": json.dumps({"name": sweep.name, "description": sweep.description,
                                     "sweep_file": str(sweep.path), "axes": sweep.axis_columns})}
    table = pa.table(arrays).replace_schema_metadata(meta)
    paths = [out / "table.parquet"]
    pq.write_table(table, paths[0])
    if csv:
        flat = pa.table({c: (pa.array([json.dumps(v) if v is not None else None for v in data[c]])
                             if pa.types.is_list(arrays[c].type) else arrays[c]) for c in cols})
        paths.append(out / "table.csv")
        pacsv.write_csv(flat, paths[1])
    return paths


def _array(pa: Any, vals: list[Any]) -> Any:
    """A column: ints that mix with floats become floats; anything mixed becomes strings."""
    kinds = {type(v) for v in vals if v is not None}
    if kinds <= {int, float} and float in kinds:
        vals = [None if v is None else float(v) for v in vals]
    try:
        return pa.array(vals)
    except (pa.ArrowInvalid, pa.ArrowTypeError):
        return pa.array([None if v is None else str(v) for v in vals])


def read_table(path: str | Path) -> tuple[dict[str, list[Any]], dict[str, Any]]:
    """Columns of a sweep table (Parquet or CSV) and its metadata (axes, name)."""
    path = Path(path)
    if path.suffix == ".csv":
        import pyarrow.csv as pacsv

        table = pacsv.read_csv(path)
        cols = table.column_names
        axes = cols[len(FIXED_COLUMNS):cols.index("status")]
        return table.to_pydict(), {"name": path.parent.name, "axes": axes, "description": ""}
    import pyarrow.parquet as pq

    table = pq.read_table(path)
    raw = (table.schema.metadata or {}).get(b"hpa_sweep")
    meta = json.loads(raw) if raw else {}
    if "axes" not in meta:
        cols = table.column_names
        meta["axes"] = cols[len(FIXED_COLUMNS):cols.index("status")]
    return table.to_pydict(), meta
