#!/usr/bin/env bash
# The sim quickstart: bilateral teleop in MuJoCo records demos, a tiny FACTR policy trains, evaluation on a train
# and an unseen object, and a short report. Sets up the venv first. Extra arguments go to `factr compose`.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="${FACTR_VENV:-$ROOT/.venv}"
bash "$ROOT/scripts/setup_env.sh"
export MUJOCO_GL="${MUJOCO_GL:-egl}"
cd "$ROOT"
exec "$VENV/bin/factr" compose examples/quickstart.yaml "$@"
