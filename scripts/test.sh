#!/usr/bin/env bash
# Run the whole test suite (core, every plugin, the example third-party plugin), setting up the venv first.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="${FACTR_VENV:-$ROOT/.venv}"
bash "$ROOT/scripts/setup_env.sh"
export MUJOCO_GL="${MUJOCO_GL:-egl}"
cd "$ROOT"
paths=(tests examples/third_party_arm/tests)
while IFS= read -r d; do paths+=("$d"); done < <(find plugins -type d -name tests -not -path '*/.*' | sort)
set +e
"$VENV/bin/python" -m pytest "${paths[@]}" "$@"
rc=$?
set -e
# pytest exits 5 when it collected nothing: that is a broken suite, not a pass.
[ "$rc" -eq 5 ] && { echo "no tests were collected" >&2; exit 1; }
exit "$rc"
