#!/usr/bin/env bash
# Runs every test: ruff, then pytest (unit, property and integration tests).
# Creates the virtual environment on first use. Extra arguments go to pytest.
set -euo pipefail
. "$(dirname "$0")/env.sh"
cd "$HPA_ROOT"
ruff check src tests scripts
# Each test run gets its own DDS domain and localhost-only discovery.
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$(( (RANDOM % 100) + 100 ))}"  # HPA_TEST_DOMAINS=LO-HI: every test in that range (tests/domains.py)
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
set +e
python -m pytest "$@"
rc=$?
set -e
if [ "$rc" = 5 ]; then echo "pytest collected no tests: that is a failure" >&2; exit 1; fi
exit "$rc"
