#!/usr/bin/env bash
# Benchmark of the node suite (never a test): runs amplify_sine for DURATION seconds in real
# time and in lock-step with recording, then prints the achieved rate, command latency and
# controller compute time that the nodes reported on /diagnostics (read back from the bags).
# Usage: scripts/bench_suite.sh [DURATION]   (default 10)
set -euo pipefail
. "$(dirname "$0")/env.sh"
cd "$HPA_ROOT"
dur="${1:-10}"
out="$(mktemp -d /tmp/hpa-bench.XXXXXX)"
start=$(python3 -c "import time; print(time.time())")
scripts/run_suite.sh amplify_sine --mode lockstep --record "$out/lockstep" -- \
  -p loop.duration:="$dur" -p timing.diagnostics_period:=1.0 > "$out/lockstep.log" 2>&1
lock_wall=$(python3 -c "import time; print(time.time() - $start)")
scripts/run_suite.sh amplify_sine --mode realtime --record "$out/realtime" -- \
  -p loop.duration:="$dur" -p timing.diagnostics_period:=1.0 > "$out/realtime.log" 2>&1
python3 - "$out" "$dur" "$lock_wall" <<'PY'
import json, statistics, sys
from hpa_bag.reader import read_messages
out, dur, lock_wall = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
res = {"duration_s": dur, "lockstep_wall_s_incl_startup": round(lock_wall, 1)}
for mode in ("lockstep", "realtime"):
    stats = {}
    for m in read_messages(f"{out}/{mode}", topics=["/diagnostics"]):
        for st in m.msg.status:
            stats.setdefault(st.name, []).append({kv.key: kv.value for kv in st.values})
    def series(node, key):
        vals = []
        for s in stats.get(node, []):
            try:
                vals.append(float(s[key]))
            except (KeyError, ValueError):
                pass
        return vals
    rate = series("hpa_plant: loop", "rate achieved [Hz]")[1:-1] or series("hpa_plant: loop", "rate achieved [Hz]")
    lat = series("hpa_plant: loop", "latency mean [ms]")
    latmax = series("hpa_plant: loop", "latency max [ms]")
    comp = series("hpa_controller: loop", "compute mean [ms]")
    res[mode] = {
        "plant_rate_hz_median": round(statistics.median(rate), 1) if rate else None,
        "plant_rate_hz_min": round(min(rate), 1) if rate else None,
        "latency_mean_ms_median": round(statistics.median(lat), 2) if lat else None,
        "latency_max_ms": round(max(latmax), 1) if latmax else None,
        "controller_compute_mean_ms": round(statistics.median(comp), 3) if comp else None,
    }
print(json.dumps(res, indent=1))
PY
