#!/usr/bin/env bash
# Regenerates every figure the manual (docs/usage.md) shows
# (docs/figures/<scenario>_<figure>.png) from the offline simulator, with the shipped configuration. Usage: scripts/make_figures.sh
set -euo pipefail
. "$(dirname "$0")/env.sh"
cd "$HPA_ROOT"
for scenario in amplify_sine guide_circle obstacle_push; do
  echo "== $scenario"
  hpa-sim "$scenario" --plot docs/figures --json > /dev/null
done
ls docs/figures
