#!/usr/bin/env bash
# Source me: creates .venv on first use from requirements.txt, installs the workspace
# packages in editable mode, and activates it. Safe to source repeatedly.
HPA_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export HPA_ROOT
HPA_VENV="${HPA_VENV:-$HPA_ROOT/.venv}"
_hpa_setup() {
  local stamp="$HPA_VENV/.hpa-installed" want pkg t0 n i=0
  want="$(cat "$HPA_ROOT/requirements.txt" "$HPA_ROOT"/src/*/setup.py "$HPA_ROOT/scripts/env.sh" | sha256sum | cut -c1-16)"
  if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ]; then return 0; fi
  t0=$SECONDS
  n=$(ls -d "$HPA_ROOT"/src/*/ | wc -l)
  echo "[hpa] setting up $HPA_VENV (first use or requirements changed); about 110 packages, ~480 MB in the venv: 40 s to a few minutes, by the network" >&2
  echo "[hpa] 1/3 virtual environment" >&2
  python3 -m venv "$HPA_VENV" || return 1
  local pip=("$HPA_VENV/bin/python" -m pip --disable-pip-version-check)
  echo "[hpa] 2/3 pinned requirements (requirements.txt), pip's progress follows" >&2
  "${pip[@]}" install --progress-bar off -r "$HPA_ROOT/requirements.txt" 2> >(grep -v '^WARNING: Location' >&2) \
    | grep --line-buffered -E '^(Collecting|Downloading|Installing|Successfully)' >&2
  [ "${PIPESTATUS[0]}" = 0 ] || return 1
  echo "[hpa]     requirements done at $(( SECONDS - t0 )) s" >&2
  # Console scripts can move between workspace packages (hpa-report: hpa_bag -> hpa_analysis):
  # remove the old editable installs first, or reinstalling one deletes scripts another now owns.
  for pkg in "$HPA_ROOT"/src/*/; do
    "${pip[@]}" uninstall -y -q "$(basename "$pkg")" >/dev/null 2>&1 || true
  done
  for pkg in "$HPA_ROOT"/src/*/; do
    i=$(( i + 1 ))
    echo "[hpa] 3/3 workspace package $i/$n: $(basename "$pkg") (editable)" >&2
    "${pip[@]}" install -q --no-deps --no-build-isolation --use-pep517 -e "$pkg" 2> >(grep -v '^WARNING: Location' >&2) || return 1
  done
  echo "$want" > "$stamp"
  echo "[hpa] set-up done in $(( SECONDS - t0 )) s" >&2
}
_hpa_setup || { echo "[hpa] environment set-up failed" >&2; return 1 2>/dev/null || exit 1; }
unset -f _hpa_setup
# shellcheck disable=SC1091
. "$HPA_VENV/bin/activate"
export HPA_CONFIG="${HPA_CONFIG:-$HPA_ROOT/config}"
