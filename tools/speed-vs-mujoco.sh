#!/usr/bin/env bash
# Runs tools/speed_vs_mujoco.py (the ViSHaRD3 and the Panda, see its doc) in tools/.venv-mujoco. `--install` creates that venv and installs
# the `mujoco` package first (never needed by the tests or CI).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
venv="$here/.venv-mujoco"
if [[ "${1:-}" == "--install" ]]; then
  shift
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q mujoco numpy
fi
if [[ ! -x "$venv/bin/python" ]]; then
  echo "no $venv: run $0 --install first" >&2
  exit 1
fi
exec "$venv/bin/python" "$here/speed_vs_mujoco.py" "$@"
