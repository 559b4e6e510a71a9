#!/usr/bin/env bash
# The main job: set up on first use, run the full node suite in simulation (lock-step, so the
# run is deterministic) while recording a rosbag2-compatible MCAP bag, then turn the bag into
# the analysis report and print it.
# Usage: scripts/main.sh [SCENARIO [DURATION_S]]   (default amplify_sine, its own duration)
# Output: runs/<scenario>-<time>/bag (the bag) and runs/<scenario>-<time>/report (report.md, report.html,
# metrics.json, PNG figures).
set -euo pipefail
. "$(dirname "$0")/env.sh"
cd "$HPA_ROOT"
scenario="${1:-amplify_sine}"
extra=()
[ $# -ge 2 ] && extra=(-- -p "loop.duration:=$2")
run="runs/$scenario-$(date +%Y%m%d-%H%M%S)"
mkdir -p "$run"
echo "== running the suite: $scenario (lock-step), recording $run/bag"
scripts/run_suite.sh "$scenario" --mode lockstep --record "$run/bag" --logs "$run/logs" "${extra[@]}"
echo "== report"
hpa-report "$run/bag" -o "$run/report" --html > "$run/report.log"
cat "$run/report/report.md"
echo
echo "== bag: $run/bag   report: $run/report/report.md   figures: $run/report/*.png"
