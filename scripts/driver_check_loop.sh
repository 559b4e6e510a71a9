#!/usr/bin/env bash
# hpa-driver-check N times against the driver over UDP beside a real-time hpa-udp-rig
# (each run on a fresh rig and driver: the checker's motions move the arm a little each run),
# one summary line per run and a total; exit 0 when every run passed.
#
#   scripts/driver_check_loop.sh [--runs N] [--rate HZ] [--adapter udp|sim] [--domain D]
#                                [-p NAME:=VALUE]...   (more driver parameters)
#
# Source scripts/env.sh first. Logs and the checker's JSON go to runs/driver_check_loop/.
set -u
runs=10 rate=1000 adapter=udp domain=${ROS_DOMAIN_ID:-0}
extra=()
while [ $# -gt 0 ]; do
  case "$1" in
    --runs) runs=$2; shift 2 ;;
    --rate) rate=$2; shift 2 ;;
    --adapter) adapter=$2; shift 2 ;;
    --domain) domain=$2; shift 2 ;;
    -p) extra+=(-p "$2"); shift 2 ;;
    *) echo "driver_check_loop: unknown argument $1" >&2; exit 2 ;;
  esac
done
export ROS_DOMAIN_ID=$domain ROS_AUTOMATIC_DISCOVERY_RANGE=${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}
here=$(cd "$(dirname "$0")/.." && pwd)
out=$here/runs/driver_check_loop
mkdir -p "$out"
cfg=${HPA_CONFIG:-$here/config}
files=(--params-file "$cfg/rig.yaml" --params-file "$cfg/controller.yaml"
       --params-file "$cfg/scenarios/hold.yaml")
rate_p=loop.rate:=$rate
pids=()
stop() { for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null; done
         for p in "${pids[@]}"; do wait "$p" 2>/dev/null; done; pids=(); }
trap 'stop; exit 130' INT TERM
passed=0
for i in $(seq 1 "$runs"); do
  args=(-p driver.adapter:="$adapter" "${extra[@]}")
  if [ "$adapter" = udp ]; then
    hpa-udp-rig --scenario hold -p loop.duration:=600.0 -p "$rate_p" --mode realtime \
      --host 127.0.0.1 --port 0 >"$out/rig_$i.out" 2>"$out/rig_$i.err" &
    pids+=($!)
    for _ in $(seq 1200); do grep -q "listening on" "$out/rig_$i.out" && break; sleep 0.1; done
    port=$(sed -n 's/.*listening on 127\.0\.0\.1:\([0-9]*\) .*/\1/p' "$out/rig_$i.out")
    [ -n "$port" ] || { echo "driver_check_loop: the rig did not start" >&2; stop; exit 2; }
    args+=(-p driver.udp.port:="$port")
  fi
  hpa-driver --ros-args "${files[@]}" -p timing.mode:=realtime -p loop.duration:=600.0 \
    -p "$rate_p" "${args[@]}" >"$out/driver_$i.out" 2>"$out/driver_$i.err" &
  pids+=($!)
  hpa-driver-check -p "$rate_p" --json "$out/check_$i.json" >"$out/check_$i.out" 2>&1
  rc=$?
  stop
  [ $rc -eq 0 ] && passed=$((passed + 1))
  python - "$out/check_$i.json" "$i" "$rc" <<'EOF'
import json, os, sys
try:
    doc = json.load(open(sys.argv[1]))
except (OSError, ValueError):
    print(f"run {sys.argv[2]}: exit {sys.argv[3]}, no JSON"); raise SystemExit
checks = {c["id"]: c for c in doc["checks"]}
bad = [k for k, v in doc["results"].items() if v != "PASS"]
print(f"run {sys.argv[2]}: exit {sys.argv[3]}, {sum(v == 'PASS' for v in doc['results'].values())}"
      f"/{len(doc['results'])} PASS{' (' + ', '.join(bad) + ')' if bad else ''}; rate "
      f"{checks['rate']['measured']}; jitter {checks['jitter']['measured']}; load "
      f"{os.getloadavg()[0]:.1f}")
EOF
done
echo "driver_check_loop: $passed of $runs runs passed ($adapter, $rate Hz)"
[ "$passed" -eq "$runs" ]
