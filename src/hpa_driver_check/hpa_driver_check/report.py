"""Check results, the PASS/FAIL table and the JSON document (ROS-free).

JSON (``--json FILE``)::

    {"tool": "hpa-driver-check", "node": "/hpa/plant", "exit_code": 0, "passed": true,
     "results": {"types": "PASS", "rate": "PASS", ...},          # id -> status
     "checks": [{"id": "rate", "status": "PASS", "measured": "...", "limit": "...",
                 "detail": "...", "values": {"rate_hz": 1000.0, ...}}, ...],
     "config": {...}, "tolerances": {...}, "duration_s": 14.1}

``results[id]`` is enough for a test ("exactly this check FAILs"); ``checks[*].values`` holds
the measured figures as numbers.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

__all__ = ["PASS", "FAIL", "SKIP", "Result", "table", "document", "exit_code"]

PASS, FAIL, SKIP = "PASS", "FAIL", "SKIP"


@dataclass(frozen=True)
class Result:
    """The verdict of one check.

    Attributes
    ----------
    id : str
        Check id (``rate``, ``watchdog`` ...).
    status : str
        PASS, FAIL or SKIP.
    measured : str
        The measured figure, with units.
    limit : str
        The limit it was held against, with units.
    detail : str
        Why it failed or was skipped, or what else was seen.
    values : dict
        The measured figures as numbers (JSON).

    """

    id: str
    status: str
    measured: str = ""
    limit: str = ""
    detail: str = ""
    values: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def verdict(cls, id: str, ok: bool, measured: str, limit: str, detail: str = "",  # noqa: A002
                **values: Any) -> Result:
        """PASS when ``ok``, else FAIL."""
        return cls(id, PASS if ok else FAIL, measured, limit, detail, values)

    @classmethod
    def skip(cls, id: str, reason: str, limit: str = "") -> Result:  # noqa: A002
        """SKIP with the reason the check could not run."""
        return cls(id, SKIP, "-", limit, reason)


def exit_code(results: Iterable[Result]) -> int:
    """0 when nothing FAILed, else 1."""
    return 1 if any(r.status == FAIL for r in results) else 0


def _clip(text: str, width: int) -> str:
    return text if len(text) <= width else text[:width - 1] + "…"


def table(results: Sequence[Result], detail_width: int = 70) -> str:
    """The results as a plain-text table (id, status, measured, limit), details below it."""
    rows = [("check", "result", "measured", "limit")]
    rows += [(r.id, r.status, r.measured, r.limit) for r in results]
    widths = [max(len(row[i]) for row in rows) for i in range(4)]
    lines = []
    for n, row in enumerate(rows):
        lines.append("  ".join(c.ljust(w) for c, w in zip(row, widths, strict=True)).rstrip())
        if n == 0:
            lines.append("  ".join("-" * w for w in widths))
    notes = [f"  {r.id}: {_clip(r.detail, 400)}" for r in results
             if r.detail and r.status != PASS]
    if notes:
        lines += ["", "notes:", *notes]
    n_fail = sum(r.status == FAIL for r in results)
    n_skip = sum(r.status == SKIP for r in results)
    n_pass = len(results) - n_fail - n_skip
    lines += ["", f"{n_pass} passed, {n_fail} failed, {n_skip} skipped"]
    return "\n".join(lines)


def _json_safe(v: Any) -> Any:
    if isinstance(v, float):
        return v if math.isfinite(v) else None
    if isinstance(v, Mapping):
        return {str(k): _json_safe(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [_json_safe(x) for x in v]
    return v


def document(results: Sequence[Result], *, node: str, config: Mapping[str, Any],
             tolerances: Mapping[str, Any], duration: float) -> str:
    """The JSON document of a run (module docstring)."""
    code = exit_code(results)
    doc = {
        "tool": "hpa-driver-check", "node": node, "exit_code": code, "passed": code == 0,
        "results": {r.id: r.status for r in results},
        "checks": [{"id": r.id, "status": r.status, "measured": r.measured, "limit": r.limit,
                    "detail": r.detail, "values": r.values} for r in results],
        "config": dict(config), "tolerances": dict(tolerances), "duration_s": round(duration, 2),
    }
    return json.dumps(_json_safe(doc), indent=1) + "\n"
