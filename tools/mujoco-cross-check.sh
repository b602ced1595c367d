#!/usr/bin/env bash
# The cross-check of docs/external-plant.md: each scene run twice with the same controllers and
# supervisor, once on rapier in Invar's process and once on MuJoCo through the external-plant
# bridge (tools/mujoco_plant.py in tools/.venv-mujoco, `tools/speed-vs-mujoco.sh --install`
# makes it), and their figures printed side by side as a Markdown table. Never part of the
# tests.
#
#   tools/mujoco-cross-check.sh [--bin target/release/invar] [SCENE.toml ...]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bin="$root/target/release/invar"
if [[ "${1:-}" == "--bin" ]]; then bin="$2"; shift 2; fi
python="$root/tools/.venv-mujoco/bin/python"
[[ -x "$python" ]] || { echo "no tools/.venv-mujoco: run tools/speed-vs-mujoco.sh --install first" >&2; exit 1; }
[[ -x "$bin" ]] || { echo "$bin not found: cargo build --release first" >&2; exit 1; }
scenes=("$@")
if [[ ${#scenes[@]} -eq 0 ]]; then
  scenes=(trajectory_supervision trajectory_passthrough trajectory_model_error trajectory_realistic trajectory_cbf
    joints_supervision haptic_rendering haptic_model_error haptic_realistic panda_workspace panda_passthrough
    ur5_workspace so101_workspace)
fi
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
rows=()
for name in "${scenes[@]}"; do
  scene="$root/scenes/${name%.toml}.toml"
  "$bin" run "$scene" --quiet --no-record --report "$tmp/rapier.json" > /dev/null 2>&1
  substeps="$(python3 -c "import tomllib,sys; print(tomllib.load(open(sys.argv[1],'rb')).get('plant',{}).get('substeps',1))" "$scene")"
  "$python" "$root/tools/mujoco_plant.py" "$scene" --listen "unix:$tmp/mj.sock" --substeps "$substeps" \
    > /dev/null 2> "$tmp/mujoco.err" &
  plant=$!
  for _ in $(seq 200); do [[ -S "$tmp/mj.sock" ]] && break; sleep 0.05; done
  "$bin" run "$scene" --quiet --no-record --report "$tmp/mujoco.json" \
    --set 'plant.kind="external"' --set "plant.address=\"unix:$tmp/mj.sock\"" \
    --set plant.deadline_ms=1000 --set plant.timeout_s=30 > /dev/null 2> "$tmp/host.err" \
    || { cat "$tmp/host.err" "$tmp/mujoco.err" >&2; exit 1; }
  wait "$plant"
  rows+=("$(python3 - "$name" "$tmp/rapier.json" "$tmp/mujoco.json" <<'EOF'
import json, sys
name, a, b = sys.argv[1], json.load(open(sys.argv[2])), json.load(open(sys.argv[3]))
def derived(r):
    # Fig. 6 scenes supervise a reference: its own rows' largest value, and the inner loop's
    # error instead of the tracking error.
    refs = [c["max_y_reference"] for c in r["constraints"] if c["max_y_reference"] is not None]
    r["reference_m"] = max(refs) if refs else None
    r["rmse_m"] = r["tracking_rmse_m"] if r["tracking_rmse_m"] is not None else r["inner_loop_rmse_m"]
    return r
a, b = derived(a), derived(b)
def f(r, k):
    v = r.get(k)
    return "–" if v is None else (f"{v:.2e}" if isinstance(v, float) else str(v))
cells = [f"{f(a, k)} / {f(b, k)}" for k in ("max_violation_m", "reference_m", "max_violation_rad", "rmse_m", "max_joint_speed_fraction", "saturated_ticks", "infeasible_ticks")]
print(f"| `{name}` | " + " | ".join(cells) + f" | {len(a['faults'])} / {len(b['faults'])} |")
EOF
)")
  rm -f "$tmp/mj.sock"
done
echo "| scene (rapier / MuJoCo) | max violation m | on the reference m | max violation rad | RMSE m (tracking; inner loop) | joint speed / limit | saturated ticks | infeasible ticks | faults |"
echo "|---|---|---|---|---|---|---|---|---|"
printf '%s\n' "${rows[@]}"
