"""``hpa-sweep SWEEP.yaml``: run every point of a sweep and write one results table.

Points run on a local process pool (all cores) by default, serially with ``--serial``, or on
a Dask cluster with ``--scheduler tcp://HOST:8786``. Finished points are kept under
``OUT/points/``; running the same command again after an interruption skips them.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from hpa_core.params import ConfigError

from . import engines
from .spec import SweepError, load_sweep, resolve_sweep
from .store import ShardStore, assemble, write_table


class _TerminatedError(Exception):
    """SIGTERM, turned into an exception so the workers are stopped and shards kept."""


def _on_sigterm(signum: int, frame: Any) -> None:
    raise _TerminatedError()


def _progress(total: int, initial: int, quiet: bool) -> Any:
    """Points done of the whole sweep, failures, rate and time left; on a terminal only."""
    from hpa_tools.progress import progress_bar

    return progress_bar(total, "hpa-sweep", unit="pt", enabled=False if quiet else None,
                        initial=initial, smoothing=0.1)


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``hpa-sweep``."""
    ap = argparse.ArgumentParser(prog="hpa-sweep", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("sweep", help="sweep file (YAML), or a name under config/sweeps/")
    ap.add_argument("-o", "--out", help="output folder (default: runs/sweep-<name>)")
    eng = ap.add_mutually_exclusive_group()
    eng.add_argument("--serial", action="store_true", help="run in this process, one point at a time")
    eng.add_argument("--scheduler", metavar="ADDRESS",
                     help="run on the Dask cluster at this scheduler address (tcp://host:8786)")
    ap.add_argument("-j", "--jobs", type=int, help="pool workers (default: every core)")
    ap.add_argument("--csv", action="store_true", help="also write table.csv")
    ap.add_argument("--fresh", action="store_true", help="discard the finished points of an earlier run")
    ap.add_argument("--limit", type=int, metavar="N",
                    help="run at most N new points, then stop (resume later)")
    ap.add_argument("--dry-run", action="store_true", help="validate and count the points, run nothing")
    ap.add_argument("--report", metavar="DIR", help="then write the hpa-sweep-report figures and "
                    "summary.md of the table to DIR")
    ap.add_argument("--json", action="store_true", help="no progress bar; print a JSON summary")
    a = ap.parse_args(argv)
    if a.jobs is not None and a.jobs < 1:
        ap.error("--jobs must be at least 1")
    try:
        sweep = load_sweep(resolve_sweep(a.sweep))
    except (SweepError, ConfigError, FileNotFoundError) as exc:
        print(f"hpa-sweep: {exc}", file=sys.stderr)
        return 2
    out = Path(a.out or Path("runs") / f"sweep-{sweep.name}")
    if a.dry_run:
        info = {"sweep": sweep.name, "points": len(sweep.points), "axes": sweep.axis_columns}
        over = ", ".join(sweep.axis_columns) or "no axes"
        print(json.dumps(info) if a.json else
              f"hpa-sweep: {sweep.name}: {len(sweep.points)} valid points over {over}")
        return 0
    store = ShardStore(out)
    if a.fresh:
        for f in store.dir.glob("*.json"):
            f.unlink()
    done = store.done(sweep.points)
    todo = list({p.id: p for p in sweep.points if p.id not in done}.values())  # each run once
    if a.limit is not None:
        todo = todo[:a.limit]
    if a.serial:
        engine, rows = "serial", engines.serial([p.payload() for p in todo])
    elif a.scheduler:
        engine, rows = "dask", engines.dask([p.payload() for p in todo], a.scheduler)
    else:
        engine, rows = "pool", engines.pool([p.payload() for p in todo], a.jobs)
    runs = {p.id for p in sweep.points}  # a run shared by two blocks is two rows
    bar = _progress(len(runs), len(done), quiet=a.json)
    old = signal.signal(signal.SIGTERM, _on_sigterm)
    t0 = time.perf_counter()
    ran = 0
    try:
        ran = _drain(rows, store, bar)
    except (KeyboardInterrupt, _TerminatedError):
        bar.close()
        print(f"hpa-sweep: interrupted: {len(store.done(sweep.points))} of {len(runs)} "
              f"runs done in {out}; run the same command again to resume", file=sys.stderr)
        return 130
    except engines.EngineError as exc:
        bar.close()
        print(f"hpa-sweep: {exc}", file=sys.stderr)
        return 3
    finally:
        signal.signal(signal.SIGTERM, old)
    bar.close()
    wall = time.perf_counter() - t0
    table_rows = assemble(sweep, store)
    paths = write_table(table_rows, sweep, out, csv=a.csv)
    n_bad = sum(r["status"] != "ok" for r in table_rows)
    complete = len(table_rows) == len(sweep.points)
    info = {"sweep": sweep.name, "engine": engine, "points": len(sweep.points), "runs": len(runs),
            "finished": len(table_rows),
            "ran_now": ran, "skipped": len(done), "not_ok": n_bad, "complete": complete,
            "wall_s": round(wall, 3), "points_per_s": round(ran / wall, 4) if ran and wall > 0 else None,
            "table": [str(p) for p in paths]}
    if a.report:
        from .report import ReportError, make_report

        try:
            info["report"] = [str(p) for p in make_report(paths[0], a.report)]
        except ReportError as exc:
            print(f"hpa-sweep: report: {exc}", file=sys.stderr)
            return 2
    if a.json:
        print(json.dumps(info))
    else:
        rate = f", {info['points_per_s']:.3g} points/s" if info["points_per_s"] else ""
        print(f"hpa-sweep: {sweep.name}: {len(table_rows)}/{len(sweep.points)} points "
              f"({ran} run now on {engine}, {len(done)} from an earlier run{rate}); "
              f"{n_bad} not ok; table {paths[0]}" + (f"; report {a.report}" if a.report else ""))
    return 0 if complete else 1


def _drain(rows: Iterator[dict[str, Any]], store: ShardStore, bar: Any) -> int:
    """Store each row as it arrives and advance the bar; the number of rows stored."""
    failures = ran = 0
    try:
        for row in rows:
            store.write(row)
            ran += 1
            failures += row["status"] != "ok"
            bar.set_postfix(not_ok=failures, refresh=False)
            bar.update(1)
    finally:
        close = getattr(rows, "close", None)
        if close is not None:
            close()
    return ran


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
