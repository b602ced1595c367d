#!/usr/bin/env bash
# Instructions per tick of each case of `cargo bench -p invar-host --bench scaling`, counted by
# valgrind's callgrind (needs `valgrind`; never needed by the tests or CI). Unlike wall time on a
# shared machine, the counts do not depend on the machine's load, so a table of them shows how
# the tick grows with joints and rows.
#
#     tools/scaling-instructions.sh [SECONDS]   # each case runs SECONDS (default 2) under valgrind
#
# Prints per case: ticks counted, instructions per tick (`Simulation::step` as criterion calls
# it; only what runs inside criterion's `Bencher::iter` is counted), of which the supervisor
# plugin's `supervise` and the plant's step.
set -euo pipefail
secs="${1:-2}"
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
command -v valgrind >/dev/null || { echo "valgrind not found" >&2; exit 1; }
bin=$(cargo bench -p invar-host --bench scaling --no-run 2>&1 | sed -nE 's/.*Executable .*\((.*scaling-[0-9a-f]+)\).*/\1/p' | tail -1)
[[ -x "$bin" ]] || { echo "scaling benchmark not built" >&2; exit 1; }
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
printf '%-10s %-4s %-5s %7s %12s %12s %12s\n' supervised dof rows ticks "instr/tick" supervisor plant
for mode in tool joints; do
  for case in "3 6" "6 6" "7 6" "7 16" "7 32" "7 64"; do
    set -- $case
    f="$out/$mode-$1-$2.out"
    valgrind --tool=callgrind --toggle-collect='*Bencher*::iter*' --callgrind-out-file="$f" \
      "$bin" --bench --profile-time "$secs" \
      "^host/scaling/tick $mode $1 dof $2 rows\$" >/dev/null 2>"$f.err"
    callgrind_annotate --threshold=100 --tree=caller --inclusive=yes "$f" 2>/dev/null >"$f.caller"
    line=$(grep -B6 "Simulation>::step \[" "$f.caller" | grep "Bencher<M>::iter (" | head -1)
    cost=$(echo "$line" | awk '{gsub(",","",$1); print $1}')
    ticks=$(echo "$line" | sed -E 's/.*\(([0-9,]+)x\).*/\1/' | tr -d ,)
    incl() { callgrind_annotate --threshold=100 --inclusive=yes "$f" 2>/dev/null | grep -E "$1" | head -1 | awk '{gsub(",","",$1); print $1}'; }
    sup=$(incl "Supervisor>::supervise \[")
    plant=$(incl "Plant::step \[")
    if [[ -z "$ticks" || -z "$cost" || -z "$sup" || -z "$plant" ]]; then
      echo "$mode $1 dof $2 rows: no counts found in callgrind's output; its last lines:" >&2
      tail -5 "$f.err" >&2
      exit 1
    fi
    printf '%-10s %-4s %-5s %7s %12s %12s %12s\n' "$mode" "$1" "$2" "$ticks" \
      $((cost / ticks)) $((sup / ticks)) $((plant / ticks))
  done
done
