#!/usr/bin/env bash
# Regenerates the golden bags under tests/golden/ (see tests/golden/README.md).
#
#   scripts/make_golden.sh [NAME ...]        # default: every golden bag below
#
# Each golden bag is one lock-step run of scripts/run_suite.sh --record (plant, controller,
# guidance when the scenario has it, hpa-record with the nodes' parameters), checked to be
# complete (every sample's inputs and outputs recorded; recorded again, up to 3 times, if a
# subscription matched too late), then copied with only the topics the replay check and the
# report use. Lock-step runs are deterministic, so a regenerated bag has the same messages
# unless the plant, the sensors or the controller changed -- which is what the golden tests
# are there to notice: regenerate only after an intended change, and say so in the commit.
set -euo pipefail

HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ROOT="$(cd "$HERE/.." && pwd)"
# shellcheck disable=SC1091
. "$HERE/env.sh"
OUT="$ROOT/tests/golden"

# name | scenario | simulated duration [s]
GOLDEN=(
  "amplify_sine_1s|amplify_sine|1.0"
  "hold_300ms|hold|0.3"
  "guide_circle_250ms|guide_circle|0.25"
)

want=("$@")
selected() {
  [ ${#want[@]} -eq 0 ] && return 0
  local w
  for w in "${want[@]}"; do [ "$w" = "$1" ] && return 0; done
  return 1
}

TMP="$(mktemp -d /tmp/hpa-golden.XXXXXX)"  # kept on failure (node logs), removed at the end
mkdir -p "$OUT"
for entry in "${GOLDEN[@]}"; do
  IFS='|' read -r name scenario duration <<<"$entry"
  selected "$name" || continue
  ok=0
  for attempt in 1 2 3; do
    bag="$TMP/$name.$attempt"
    echo "make_golden: $name: $scenario, ${duration} s, lock-step (attempt $attempt)"
    if ! "$HERE/run_suite.sh" "$scenario" --mode lockstep --record "$bag" \
        --logs "$TMP/logs.$name.$attempt" -- -p "loop.duration:=$duration" >/dev/null; then
      echo "make_golden: $name: run_suite.sh failed (logs in $TMP/logs.$name.$attempt)" >&2
      continue
    fi
    if python -m hpa_analysis.golden check "$bag"; then ok=1; break; fi
  done
  if [ "$ok" != 1 ]; then
    echo "make_golden: $name: no complete recording after 3 attempts (see $TMP)" >&2
    exit 1
  fi
  python -m hpa_analysis.golden copy "$bag" "$OUT/$name"
  hpa-replay-check "$OUT/$name" >/dev/null || { echo "make_golden: $name: core replay fails" >&2; exit 1; }
  rm -rf "$TMP/$name".* "$TMP/logs.$name".*
done
rm -rf "$TMP"
du -sh "$OUT"
