#!/usr/bin/env bash
# Create or refresh the project's virtual environment: core + every plugin in this repository, editable.
# Idempotent and quick when nothing changed (a stamp of the dependency files is kept in the venv).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="${FACTR_VENV:-$ROOT/.venv}"
PY="${PYTHON:-$(command -v python3.11 || command -v python3)}"

# Offscreen rendering needs EGL (Mesa's software renderer on machines without a GPU).
if ! ldconfig -p 2>/dev/null | grep -q 'libEGL.so.1'; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    echo "[setup] installing EGL/Mesa for offscreen rendering"
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libegl1 libgl1-mesa-dri libgles2 >/dev/null
  else
    echo "[setup] warning: libEGL not found; MuJoCo cameras need it (apt-get install libegl1 libgl1-mesa-dri)" >&2
  fi
fi

[ -x "$VENV/bin/python" ] || { echo "[setup] creating $VENV"; "$PY" -m venv "$VENV"; }
PIP=("$VENV/bin/python" -m pip --disable-pip-version-check -q)

# Every distribution in the repository: the core, the plugins, shipped in dependency order for pip's resolver.
mapfile -t DISTS < <(cd "$ROOT" && { echo "."; find plugins -name pyproject.toml -not -path '*/.*' -printf '%h\n' | sort; })
stamp_file="$VENV/.factr-stamp"
stamp=$(cd "$ROOT" && cat constraints.txt "${DISTS[@]/%//pyproject.toml}" | sha256sum | cut -d' ' -f1)
if [ -f "$stamp_file" ] && [ "$(cat "$stamp_file")" = "$stamp" ]; then
  echo "[setup] environment up to date ($VENV)"
  exit 0
fi
echo "[setup] installing torch==2.13.0 (CPU) first"
"${PIP[@]}" install "torch==2.13.0"
echo "[setup] installing factr and ${#DISTS[@]} distributions (editable)"
args=()
for d in "${DISTS[@]}"; do args+=(-e "$ROOT/$d"); done
"${PIP[@]}" install -c "$ROOT/constraints.txt" "${args[@]}" "pytest>=8" "hypothesis>=6"
echo "$stamp" > "$stamp_file"
echo "[setup] done: $VENV"
