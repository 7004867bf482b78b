#!/usr/bin/env bash
# make demo: for now, draw the shipped scenarios and print their summaries.
# (The full ROS fleet demo replaces this once the planners and drivers land.)
set -euo pipefail
cd "$(dirname "$0")/.."
out=out/demo
mkdir -p "$out"
for name in warehouse random queuing replan; do
  .venv/bin/python -m ommp_ros1 scenario show "$name" --out "$out/$name.png"
done
echo "[demo] pictures in $out/"
