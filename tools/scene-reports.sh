#!/usr/bin/env bash
# Writes every shipped scene's report, without its wall-clock fields, to OUT_DIR; with --sweeps
# also every shipped sweep's variants. Two such directories from two builds compare with
# `diff -r A B`: a change that should not alter behaviour leaves them identical.
#
#   tools/scene-reports.sh [--sweeps] [--bin PATH] OUT_DIR
#
# The binary defaults to ./target/release/invar (build it first: `cargo build --release`).
# Needs jq. Never run by the tests: it is a tool for a refactoring's before and after.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bin="$root/target/release/invar"
sweeps=0
while [[ $# -gt 1 ]]; do
  case "$1" in
    --sweeps) sweeps=1; shift ;;
    --bin) bin="$2"; shift 2 ;;
    *) break ;;
  esac
done
if [[ $# -ne 1 ]]; then
  echo "usage: $0 [--sweeps] [--bin PATH] OUT_DIR" >&2
  exit 2
fi
out="$1"
command -v jq >/dev/null || { echo "$0 needs jq" >&2; exit 1; }
[[ -x "$bin" ]] || { echo "no $bin: run cargo build --release first" >&2; exit 1; }
mkdir -p "$out"
# The same keys `invar sweep` leaves out of variants.jsonl (crates/invar-cli/src/sweep/run.rs),
# and the plugin paths, which name the checkout.
strip='del(.wall_time_s, .realtime_factor, .tick_us, .supervisor_us, .realtime) | .plugins |= map(.path |= sub(".*/"; ""))'
cd "$root"
for scene in scenes/*.toml; do
  name="$(basename "$scene" .toml)"
  tmp="$(mktemp)"
  "$bin" run "$scene" --report "$tmp" --quiet --no-record >/dev/null 2>&1 || true
  if [[ -s "$tmp" ]]; then
    jq -S "$strip" "$tmp" >"$out/$name.json"
  else
    echo "no report" >"$out/$name.json"
  fi
  rm -f "$tmp"
  echo "$name"
done
if [[ $sweeps -eq 1 ]]; then
  for sweep in sweeps/*.toml; do
    name="$(basename "$sweep" .toml)"
    dir="$(mktemp -d)"
    "$bin" sweep "$sweep" --out "$dir" --quiet >/dev/null 2>&1 || true
    # Variants in index order (as written), each with its values, error and report (already
    # without wall-clock fields).
    jq -S -c '{index, values, error, report: (.report | if . == null then null else (.plugins |= map(.path |= sub(".*/"; ""))) end)}' \
      "$dir/variants.jsonl" >"$out/sweep-$name.jsonl"
    rm -rf "$dir"
    echo "sweep $name"
  done
fi
