#!/usr/bin/env bash
# Screenshot of the Rerun viewer on a recording, without a display: runs the viewer under Xvfb
# with `--screenshot-to`. Needs `pip install rerun-sdk==0.36.3` and Xvfb (Debian: xvfb,
# mesa-vulkan-drivers for the software renderer).
#   tools/viewer-screenshot.sh trajectory_supervision.rrd docs/images/trajectory_supervision.png
set -euo pipefail
rrd=${1:?usage: $0 RECORDING.rrd OUT.png [WIDTHxHEIGHT]}
out=${2:?usage: $0 RECORDING.rrd OUT.png [WIDTHxHEIGHT]}
size=${3:-1600x900}
display=:${INVAR_XVFB_DISPLAY:-97}
Xvfb "$display" -screen 0 "${size}x24" >/dev/null 2>&1 &
xvfb=$!
trap 'kill $xvfb' EXIT
sleep 1
# The viewer exits non-zero after writing the screenshot (rerun 0.36.3); the file decides.
rm -f "$out"
DISPLAY=$display XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-/tmp} rerun "$rrd" --window-size "$size" --screenshot-to "$out" >/dev/null 2>&1 || true
test -s "$out" || { echo "no screenshot written" >&2; exit 1; }
echo "wrote $out"
