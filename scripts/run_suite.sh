#!/usr/bin/env bash
# Runs the HPA node suite on one scenario: plant + controller (+ guidance when the scenario
# sets loop.guidance) (+ the hpa-record bag recorder with --record).
#
#   scripts/run_suite.sh SCENARIO [--mode lockstep|realtime] [--record DIR] [--domain N]
#                        [--logs DIR] [--no-plant] [--in-process] [--driver sim|udp]
#                        [-- EXTRA ROS ARGS...]
#
# SCENARIO is a name under config/scenarios/ (hold, amplify_sine, ...) or a YAML path.
# Every node gets the same parameter files, in this order (later files win):
#   config/rig.yaml config/controller.yaml [config/guidance.yaml] SCENARIO
# then -p timing.mode:=MODE and the EXTRA ROS ARGS, e.g.
#   scripts/run_suite.sh amplify_sine -- -p loop.duration:=2.0
#
# lockstep (default): the plant is the /clock; the run is deterministic, ends after
#   loop.duration simulated seconds (as fast as the machine allows), then every
#   node is stopped. realtime: wall-clock 1 kHz loop; ends after the duration or Ctrl-C.
# Node output goes to --logs DIR (kept); without --logs to a temporary folder that is removed
#   when the run succeeds and kept (its path printed) when it fails.
# DDS domain: --domain N, else an exported ROS_DOMAIN_ID, else one derived from the process id
#   (printed): a recorder or a tool in another terminal must use the same ROS_DOMAIN_ID.
# --no-plant (real time only): start everything but the simulated plant, for a hardware
#   driver that publishes the sensor topics and applies /hpa/flow_command (docs/driver.md);
#   runs until Ctrl-C.
# --in-process: no controller or guidance node; the plant runs them in its own process through
#   the hardware port (plant.in_process, docs/interfaces.md "In-process"), topics still published.
# --driver sim|udp: the driver template hpa-driver (docs/driver.md) in place of hpa-plant, same
#   node /hpa/plant, with -p driver.adapter:=sim (the simulated rig inside the driver) or udp
#   (the simulated rig in its own process behind UDP: hpa-udp-rig is started first on a free
#   port with the same parameter files and mode, and stopped after the driver).
#
# Every node starts with -p autostart:=false and is brought up through its lifecycle services
#   (configure, activate; ready = lifecycle state active), then stopped in reverse order.
#   The work is done by the Python supervisor hpa_procs.suite (console script hpa-suite);
#   this script only sets up the environment.
# With a full ROS 2 install (colcon build; . install/setup.bash) each line below maps to
#   ros2 run hpa_plant_node hpa-plant --ros-args --params-file config/rig.yaml ...
#   ros2 run hpa_controller_node hpa-controller --ros-args ...
#   ros2 run hpa_guidance_node hpa-guidance --ros-args ...
#   ros2 run hpa_bag_tools hpa-record -o DIR
# with exactly the same --ros-args; set HPA_NO_VENV=1 to use the sourced ROS environment
# instead of the workspace's .venv (the executables are then found on PATH or under
# install/<pkg>/lib/<pkg>/).
set -uo pipefail

usage() { sed -n '2,43p' "$0" | sed 's/^# \{0,1\}//'; }
for a in "$@"; do
  case "$a" in
    -h|--help) usage; exit 0 ;;
    --) break ;;
  esac
done
[ $# -gt 0 ] || { usage >&2; exit 2; }

HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
if [ "${HPA_NO_VENV:-0}" != 1 ]; then
  # shellcheck disable=SC1091
  . "$HERE/env.sh" || exit 1
fi
# LOCALHOST mode (the default): DDS on loopback and shared memory only, through the shipped
# Fast DDS profile, unless you set a profiles file or ROS_STATIC_PEERS yourself
# (docs/security.md; hpa_ros.discovery applies the same in every node and tool)
if [ -z "${FASTRTPS_DEFAULT_PROFILES_FILE:-}${FASTDDS_DEFAULT_PROFILES_FILE:-}${ROS_STATIC_PEERS:-}" ] \
   && [ "${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}" = LOCALHOST ]; then
  HPA_DDS_PROFILE="$(python3 -c 'from hpa_ros.discovery import localhost_profile as p; print(p())')"
  export FASTRTPS_DEFAULT_PROFILES_FILE="$HPA_DDS_PROFILE" FASTDDS_DEFAULT_PROFILES_FILE="$HPA_DDS_PROFILE"
fi
exec python3 -m hpa_procs.suite "$@"
