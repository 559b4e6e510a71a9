"""One sweep point: build the run from its tree, simulate, summarise. Never raises.

A function of its payload only (no files, no globals), so it gives the same numbers in this
process, in a pool worker and on a Dask worker on another machine.
"""

from __future__ import annotations

import math
import time
import traceback
from typing import Any

import numpy as np
from hpa_core.analysis import json_safe
from hpa_core.loader import load
from hpa_core.run_summary import run_summary
from hpa_core.setup_run import make_controller, make_guidance
from hpa_core.simulator import simulate

STATUSES = ("ok", "diverged", "failed")
"""``ok``: the run finished with finite states; ``diverged``: a state or flow command became
non-finite; ``failed``: building or running the point raised (``reason`` says what)."""


def run_point(payload: dict[str, Any]) -> dict[str, Any]:
    """Run one point.

    Parameters
    ----------
    payload : dict
        ``id``, ``tree`` (the merged parameter tree) and ``controller`` (``passive``,
        ``baseline`` or ``none``), as :meth:`hpa_sweep.spec.Point.payload` gives.

    Returns
    -------
    dict
        ``point``, ``status``, ``reason``, ``wall_time_s`` [s] and every metric of
        :func:`hpa_core.run_summary.run_summary` except ``scenario`` and ``controller``, as
        ``hpa-sim --json`` prints them (:func:`hpa_core.analysis.json_safe`).

    """
    t0 = time.perf_counter()
    row: dict[str, Any] = {"point": payload["id"]}
    try:
        with np.errstate(all="ignore"):  # a diverging run overflows; it becomes a row
            run = load(base=payload["tree"], overrides={"controller.kind": payload["controller"]})
            res = simulate(run.rig, run.scenario, run.loop, make_controller(run), make_guidance(run))
            summ = run_summary(run, res, run.kind)
        for k in ("scenario", "controller"):
            summ.pop(k, None)
        # exactly what hpa-sim --json prints: no NaN/inf, a <key>_reason beside a None
        row.update({k: _plain(v) for k, v in json_safe(summ).items()})
        if summ.get("finite", True):
            row.update(status="ok", reason="")
        else:
            bad = ~np.isfinite(res.data["theta_dot"]) | ~np.isfinite(res.data["x_dot"])
            t_bad = float(res.t[np.argmax(bad)]) if bad.any() else math.nan
            row.update(status="diverged", reason=f"non-finite state at t = {t_bad:.4g} s")
    except Exception as exc:  # noqa: BLE001 - a failed point is a row, never a crashed sweep
        where = traceback.extract_tb(exc.__traceback__)[-1]
        row.update(status="failed",
                   reason=f"{type(exc).__name__}: {exc} ({where.filename.rsplit('/', 1)[-1]}:{where.lineno})")
    row["wall_time_s"] = time.perf_counter() - t0
    return row


def _plain(v: Any) -> Any:
    """Turn numpy scalars into Python ones (JSON and Parquet friendly)."""
    if isinstance(v, np.generic):
        return v.item()
    return v
