#!/usr/bin/env bash
# Runs the HPA node suite on one scenario: plant + controller (+ guidance when the scenario
# sets scenario.sim.guidance) (+ the hpa-record bag recorder with --record).
#
#   scripts/run_suite.sh SCENARIO [--mode lockstep|realtime] [--record DIR] [--domain N]
#                        [--logs DIR] [--no-plant] [-- EXTRA ROS ARGS...]
#
# SCENARIO is a name under config/scenarios/ (hold, amplify_sine, ...) or a YAML path.
# Every node gets the same parameter files, in this order (later files win):
#   config/rig.yaml config/controller.yaml [config/guidance.yaml] SCENARIO
# then -p timing.mode:=MODE and the EXTRA ROS ARGS, e.g.
#   scripts/run_suite.sh amplify_sine -- -p scenario.sim.duration:=2.0
#
# lockstep (default): the plant is the /clock; the run is deterministic, ends after
#   scenario.sim.duration simulated seconds (as fast as the machine allows), then every
#   node is stopped. realtime: wall-clock 1 kHz loop; ends after the duration or Ctrl-C.
# Node output goes to --logs DIR (kept); without --logs to a temporary folder that is removed
#   when the run succeeds and kept (its path printed) when it fails.
# DDS domain: --domain N, else an exported ROS_DOMAIN_ID, else one derived from the process id
#   (printed): a recorder or a tool in another terminal must use the same ROS_DOMAIN_ID.
# --no-plant (real time only): start everything but the simulated plant, for a hardware
#   driver that publishes the sensor topics and applies /hpa/flow_command (docs/driver.md);
#   runs until Ctrl-C.
#
# With a full ROS 2 install (colcon build; . install/setup.bash) each line below maps to
#   ros2 run hpa_plant_node hpa-plant --ros-args --params-file config/rig.yaml ...
#   ros2 run hpa_controller_node hpa-controller --ros-args ...
#   ros2 run hpa_guidance_node hpa-guidance --ros-args ...
#   ros2 run hpa_bag_tools hpa-record -o DIR
# with exactly the same --ros-args; set HPA_NO_VENV=1 to use the sourced ROS environment
# instead of the workspace's .venv (the executables are then found on PATH or under
# install/<pkg>/lib/<pkg>/).
set -uo pipefail

usage() { sed -n '2,29p' "$0" | sed 's/^# \{0,1\}//'; }

SCENARIO=""
MODE=lockstep
RECORD=""
DOMAIN=""
LOGDIR=""
NO_PLANT=0
EXTRA=()
while [ $# -gt 0 ]; do
  case "$1" in
    --mode) MODE="${2:-}"; shift 2 ;;
    --mode=*) MODE="${1#*=}"; shift ;;
    --record) RECORD="${2:-}"; shift 2 ;;
    --record=*) RECORD="${1#*=}"; shift ;;
    --domain) DOMAIN="${2:-}"; shift 2 ;;
    --domain=*) DOMAIN="${1#*=}"; shift ;;
    --logs) LOGDIR="${2:-}"; shift 2 ;;
    --logs=*) LOGDIR="${1#*=}"; shift ;;
    --no-plant) NO_PLANT=1; MODE=realtime; shift ;;
    -h|--help) usage; exit 0 ;;
    --) shift; EXTRA=("$@"); break ;;
    -*) echo "run_suite: unknown option $1" >&2; usage >&2; exit 2 ;;
    *) if [ -z "$SCENARIO" ]; then SCENARIO="$1"; shift
       else echo "run_suite: one scenario only (got '$SCENARIO' and '$1')" >&2; exit 2; fi ;;
  esac
done
[ -n "$SCENARIO" ] || { usage >&2; exit 2; }
case "$MODE" in lockstep|realtime) ;; *) echo "run_suite: --mode must be lockstep or realtime" >&2; exit 2 ;; esac

HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
if [ "${HPA_NO_VENV:-0}" != 1 ]; then
  # shellcheck disable=SC1091
  . "$HERE/env.sh" || exit 1
fi
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export ROS_DOMAIN_ID="${DOMAIN:-${ROS_DOMAIN_ID:-$(( ($$ % 230) + 1 ))}}"
export PYTHONUNBUFFERED=1

# Parameter files and whether the scenario wants guidance, from the core's run assembly.
INFO="$(python3 - "$SCENARIO" <<'EOF'
import sys
from hpa_core.config import load_tree, scenario_from_tree
from hpa_core.setup_run import default_files
try:
    files = default_files(sys.argv[1])
    sc = scenario_from_tree(load_tree(files))
except Exception as exc:  # noqa: BLE001
    print(f"ERROR {exc}")
    raise SystemExit(0)
print("guidance" if sc.sim.guidance else "noguidance", sc.sim.duration)
for f in files:
    print(f)
EOF
)"
case "$INFO" in ERROR*) echo "run_suite: ${INFO#ERROR }" >&2; exit 2 ;; esac
GUIDANCE="$(echo "$INFO" | sed -n 1p | cut -d' ' -f1)"
PARAMS=()
while IFS= read -r f; do PARAMS+=(--params-file "$f"); done < <(echo "$INFO" | sed -n '2,$p')
ROS_ARGS=(--ros-args "${PARAMS[@]}" -p "timing.mode:=$MODE" "${EXTRA[@]}")

TMPLOGS=0
if [ -z "$LOGDIR" ]; then LOGDIR="$(mktemp -d /tmp/hpa-suite.XXXXXX)"; TMPLOGS=1; fi
mkdir -p "$LOGDIR"
if [ "$TMPLOGS" = 1 ]; then
  echo "run_suite: scenario $SCENARIO, mode $MODE, ROS_DOMAIN_ID=$ROS_DOMAIN_ID, logs in $LOGDIR (temporary: removed after a clean run; --logs DIR keeps them)"
else
  echo "run_suite: scenario $SCENARIO, mode $MODE, ROS_DOMAIN_ID=$ROS_DOMAIN_ID, logs in $LOGDIR"
fi
finish() {  # $1 = exit code: a temporary log folder goes after a clean run, stays after a failure
  if [ "$TMPLOGS" = 1 ]; then
    if [ "$1" = 0 ]; then rm -rf "$LOGDIR"; else echo "run_suite: logs kept in $LOGDIR" >&2; fi
  fi
  exit "$1"
}

find_exe() {  # $1 = executable, $2 = package: PATH first, then a colcon install tree
  if command -v "$1" >/dev/null 2>&1; then command -v "$1"; return 0; fi
  local p
  for p in "$HERE/../install/$2/lib/$2/$1" "${COLCON_PREFIX_PATH:-/nonexistent}/$2/lib/$2/$1"; do
    [ -x "$p" ] && { echo "$p"; return 0; }
  done
  return 1
}

PIDS=()
NAMES=()
cleanup() {
  local pid i deadline
  trap '' INT TERM
  for i in "${!PIDS[@]}"; do
    pid="${PIDS[$i]}"
    kill -0 "$pid" 2>/dev/null && kill -TERM "$pid" 2>/dev/null
  done
  deadline=$(( $(date +%s) + 15 ))
  for i in "${!PIDS[@]}"; do
    pid="${PIDS[$i]}"
    while kill -0 "$pid" 2>/dev/null && [ "$(date +%s)" -lt "$deadline" ]; do sleep 0.1; done
    if kill -0 "$pid" 2>/dev/null; then
      echo "run_suite: ${NAMES[$i]} did not stop, killing it" >&2
      kill -KILL "$pid" 2>/dev/null
    fi
    wait "$pid" 2>/dev/null
  done
}
on_signal() {
  echo "run_suite: interrupted, stopping the nodes"
  cleanup
  finish 0
}
trap on_signal INT TERM

start() {  # $1 = name, $2 = executable, rest = arguments
  local name="$1" exe="$2"
  shift 2
  "$exe" "$@" >"$LOGDIR/$name.out" 2>"$LOGDIR/$name.err" &
  PIDS+=("$!")
  NAMES+=("$name")
  echo "run_suite: started $name (pid $!)"
}

wait_ready() {  # $1 = name, $2 = ready line; waits for every started node's ready line
  local i="$(( ${#PIDS[@]} - 1 ))" t=0
  while ! grep -q "^$2" "$LOGDIR/$1.out" 2>/dev/null; do
    if ! kill -0 "${PIDS[$i]}" 2>/dev/null; then
      echo "run_suite: $1 exited before it was ready:" >&2
      cat "$LOGDIR/$1.err" >&2
      cleanup
      finish 1
    fi
    t=$(( t + 1 ))
    if [ "$t" -gt 600 ]; then
      echo "run_suite: $1 not ready after 60 s" >&2; cleanup; finish 1
    fi
    sleep 0.1
  done
  echo "run_suite: $2"
}

RECORDING=0
SUBS=1  # joint_states subscriptions the plant waits for in lock-step: the controller...
if [ -n "$RECORD" ]; then
  if REC="$(find_exe hpa-record hpa_bag_tools)"; then
    REC_ARGS=(-o "$RECORD")
    [ "$MODE" = lockstep ] && REC_ARGS+=(--ros-args -p use_sim_time:=true)
    start record "$REC" "${REC_ARGS[@]}"
    wait_ready record "hpa-record: ready"
    SUBS=$(( SUBS + 1 ))  # ... the recorder ...
    RECORDING=1
  else
    echo "run_suite: WARNING: hpa-record not found (src/hpa_bag_tools not installed?): not recording" >&2
  fi
fi

EXE="$(find_exe hpa-controller hpa_controller_node)" || { echo "run_suite: hpa-controller not found" >&2; finish 1; }
start controller "$EXE" "${ROS_ARGS[@]}"
wait_ready controller "hpa-controller: ready"
if [ "$GUIDANCE" = guidance ]; then
  EXE="$(find_exe hpa-guidance hpa_guidance_node)" || { echo "run_suite: hpa-guidance not found" >&2; cleanup; finish 1; }
  start guidance "$EXE" "${ROS_ARGS[@]}"
  wait_ready guidance "hpa-guidance: ready"
  SUBS=$(( SUBS + 1 ))  # ... and the guidance
fi
if [ "$RECORDING" = 1 ]; then
  # Discovery can take seconds here: let the recorder subscribe to the controller's (and the
  # guidance's) topics before sample 0 is published, so the bag holds the whole run. The
  # plant's own topics are covered by plant.wait_subscribers.
  WANT=(/hpa/flow_command /hpa/controller_state)
  [ "$GUIDANCE" = guidance ] && WANT+=(/hpa/guidance_force /hpa/guidance_state)
  for topic in "${WANT[@]}"; do
    t=0
    while ! grep -q "subscribed $topic " "$LOGDIR/record.out" 2>/dev/null; do
      t=$(( t + 1 ))
      if [ "$t" -gt 300 ]; then
        echo "run_suite: WARNING: the recorder has not subscribed to $topic after 30 s" >&2
        break
      fi
      sleep 0.1
    done
  done
fi
if [ "$NO_PLANT" = 1 ]; then
  echo "run_suite: no plant: waiting for a driver on /hpa/joint_states, /hpa/pressures," \
       "/hpa/handle_wrench; Ctrl-C stops"
  CTRL_PID="${PIDS[1]:-${PIDS[0]}}"
  [ "$RECORDING" = 1 ] || CTRL_PID="${PIDS[0]}"
  wait "$CTRL_PID"
  RC=$?
  cleanup
  echo "run_suite: done (controller exit code $RC)"
  finish "$RC"
fi
EXE="$(find_exe hpa-plant hpa_plant_node)" || { echo "run_suite: hpa-plant not found" >&2; cleanup; finish 1; }
start plant "$EXE" "${ROS_ARGS[@]}" -p "plant.wait_subscribers:=$SUBS" \
  -p "plant.wait_truth_subscribers:=$RECORDING"
PLANT_PID="${PIDS[$(( ${#PIDS[@]} - 1 ))]}"
wait_ready plant "hpa-plant: ready"

# The plant exits by itself after scenario.sim.duration (both modes); Ctrl-C stops earlier.
wait "$PLANT_PID"
RC=$?
if [ "$RC" -ne 0 ]; then
  echo "run_suite: the plant exited with code $RC:" >&2
  tail -n 20 "$LOGDIR/plant.err" >&2
fi
[ "$RECORDING" = 1 ] && sleep 0.5  # let the recorder take the last samples
cleanup
echo "run_suite: done (plant exit code $RC)"
finish "$RC"
