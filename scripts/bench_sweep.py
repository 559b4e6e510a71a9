#!/usr/bin/env python3
"""Sweep throughput: config/sweeps/bench.yaml (200 points) serially and on the pool, same run.

    python scripts/bench_sweep.py [--repeat 1] [--jobs N]

Runs ``hpa-sweep --fresh`` alternately serial and pool (``--repeat`` times each) into a
temporary folder, and prints one JSON object: points/s of each, their ratio, the per-point
cost (serial wall time / points), the load average before and after, and what a cluster of
N workers would give at the measured per-point cost and pool efficiency. Timing only: the
machine is shared, so figures vary from run to run and nothing here is asserted.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SWEEP = ROOT / "config" / "sweeps" / "bench.yaml"


def run(out: Path, *extra: str) -> dict:
    """One fresh hpa-sweep run of the bench sweep; its --json summary."""
    exe = Path(sys.executable).parent / "hpa-sweep"
    r = subprocess.run([str(exe), str(SWEEP), "-o", str(out), "--fresh", "--json", *extra],
                       capture_output=True, text=True, check=True)
    return json.loads(r.stdout)


def main() -> int:
    """Measure and print the JSON figures."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--jobs", type=int, default=os.cpu_count())
    a = ap.parse_args()
    load0 = os.getloadavg()
    serial, pool = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(a.repeat):
            serial.append(run(Path(tmp) / "serial", "--serial"))
            pool.append(run(Path(tmp) / "pool", "--jobs", str(a.jobs)))
    load1 = os.getloadavg()
    n = serial[0]["ran_now"]
    s_wall = min(r["wall_s"] for r in serial)
    p_wall = min(r["wall_s"] for r in pool)
    per_point = s_wall / n
    speedup = s_wall / p_wall
    eff = speedup / a.jobs
    out = {
        "points": n, "jobs": a.jobs, "cpus": os.cpu_count(), "python": platform.python_version(),
        "serial_wall_s": [r["wall_s"] for r in serial], "pool_wall_s": [r["wall_s"] for r in pool],
        "serial_points_per_s": round(n / s_wall, 3), "pool_points_per_s": round(n / p_wall, 3),
        "pool_over_serial": round(speedup, 3), "pool_efficiency": round(eff, 3),
        "per_point_s": round(per_point, 4),
        "loadavg_before": [round(x, 2) for x in load0], "loadavg_after": [round(x, 2) for x in load1],
        "cluster_points_per_s": {str(k): round(k * eff / per_point, 1) for k in (8, 32, 128)},
    }
    print(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
