#!/usr/bin/env bash
# Source me: creates .venv on first use from requirements.txt, installs the workspace
# packages in editable mode, and activates it. Safe to source repeatedly.
HPA_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export HPA_ROOT
HPA_VENV="${HPA_VENV:-$HPA_ROOT/.venv}"
_hpa_setup() {
  local stamp="$HPA_VENV/.hpa-installed" want pkg
  want="$(cat "$HPA_ROOT/requirements.txt" "$HPA_ROOT"/src/*/setup.py "$HPA_ROOT/scripts/env.sh" | sha256sum | cut -c1-16)"
  if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ]; then return 0; fi
  echo "[hpa] setting up $HPA_VENV (first use or requirements changed)" >&2
  python3 -m venv "$HPA_VENV" || return 1
  local pip=("$HPA_VENV/bin/python" -m pip -q --disable-pip-version-check)
  "${pip[@]}" install -r "$HPA_ROOT/requirements.txt" 2> >(grep -v '^WARNING: Location' >&2) || return 1
  for pkg in "$HPA_ROOT"/src/*/; do
    "${pip[@]}" install --no-deps --no-build-isolation --use-pep517 -e "$pkg" 2> >(grep -v '^WARNING: Location' >&2) || return 1
  done
  echo "$want" > "$stamp"
}
_hpa_setup || { echo "[hpa] environment set-up failed" >&2; return 1 2>/dev/null || exit 1; }
unset -f _hpa_setup
# shellcheck disable=SC1091
. "$HPA_VENV/bin/activate"
export HPA_CONFIG="${HPA_CONFIG:-$HPA_ROOT/config}"
