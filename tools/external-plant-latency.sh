#!/usr/bin/env bash
# The external-plant link's latency and a paced loop's misses on this machine: a scene run
# against `invar plant-server` in another process over each transport, in lockstep (each step
# waits for its command: the round trip) and paced (the plant steps on its own clock at the
# scene's tick, as a real arm; a command not there by its step is late), at 2 kHz and 1 kHz.
# The host runs on CPU 0, the server on CPU 1 (taskset), as a real loop would pin them.
# Prints one line per case from the run's report and the server's count. Never part of the tests.
#
#   tools/external-plant-latency.sh [--bin target/release/invar] [--scene scenes/X.toml] [--duration S]
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
bin="$here/target/release/invar"
scene="$here/scenes/trajectory_supervision.toml"
duration=10
while [[ $# -gt 0 ]]; do
  case "$1" in
    --bin) bin="$2"; shift 2 ;;
    --scene) scene="$2"; shift 2 ;;
    --duration) duration="$2"; shift 2 ;;
    *) echo "unknown argument $1" >&2; exit 2 ;;
  esac
done
[[ -x "$bin" ]] || { echo "$bin not found: cargo build --release first" >&2; exit 1; }
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
udp_port=47311
for transport in unix udp; do
  for mode in lockstep paced; do
    for dt in 0.0005 0.001; do
      case "$transport" in
        unix) address="unix:$tmp/plant.sock" ;;
        udp) address="udp:127.0.0.1:$udp_port"; udp_port=$((udp_port + 1)) ;;
      esac
      paced=()
      [[ "$mode" == paced ]] && paced=(--paced)
      taskset -c 1 "$bin" plant-server "$scene" --listen "$address" --set "dt=$dt" "${paced[@]}" \
        > "$tmp/server.out" 2> "$tmp/server.err" &
      server=$!
      if [[ "$transport" == unix ]]; then
        for _ in $(seq 100); do [[ -S "$tmp/plant.sock" ]] && break; sleep 0.05; done
      else
        sleep 1
      fi
      taskset -c 0 "$bin" run "$scene" --quiet --no-record --duration "$duration" --report "$tmp/r.json" \
        --set "dt=$dt" --set 'plant.kind="external"' --set "plant.address=\"$address\"" \
        --set plant.max_missed=1000000 --set plant.timeout_s=10 > /dev/null 2> "$tmp/host.err"
      wait "$server"
      python3 - "$tmp/r.json" "$tmp/server.out" "$transport" "$mode" "$dt" <<'EOF'
import json, re, sys
r = json.load(open(sys.argv[1]))
p = r["plant"]
late = re.search(r"(\d+) commands late", open(sys.argv[2]).read())
print(
    f"{sys.argv[3]:4} {sys.argv[4]:8} {1 / float(sys.argv[5]):6.0f} Hz: "
    f"round trip p50 {p['round_trip_us']['p50']:7.1f} µs p99 {p['round_trip_us']['p99']:7.1f} µs max {p['round_trip_us']['max']:8.1f} µs; "
    f"host response p50 {p['response_us']['p50']:5.1f} µs p99 {p['response_us']['p99']:6.1f} µs; "
    f"{p['states']} states, {p['missed_states']} missed, {late.group(1) if late else '?'} commands late at the plant"
)
EOF
      rm -f "$tmp/plant.sock"
    done
  done
done
