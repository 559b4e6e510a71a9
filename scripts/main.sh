#!/usr/bin/env bash
# The main job: set up on first use, then run the reference scenario in simulation and print
# its report. Usage: scripts/main.sh [SCENARIO]   (default amplify_sine)
set -euo pipefail
. "$(dirname "$0")/env.sh"
cd "$HPA_ROOT"
scenario="${1:-amplify_sine}"
hpa-sim "$scenario"
