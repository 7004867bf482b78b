#!/usr/bin/env bash
# rviz under Xvfb (software GL), one screenshot as PNG.
#
#   scripts/screenshot.sh [--ns NS] [--out PNG] [--wait S]        a fleet on the running master
#   scripts/screenshot.sh --bag BAG [--at S] [--out PNG] [--wait S]  a recorded run, on a private master
#
# With --bag the script starts its own master on a free port, plays the bag from S seconds
# (looping), runs fleet_viz for the robots the bag holds and shoots rviz. Installs rviz,
# xvfb, x11-apps and imagemagick with apt-get when they are missing. Default output:
# docs/rviz.png. Every process it starts is stopped by its PID on exit.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
ns=/; out=docs/rviz.png; wait_s=10; bag=""; at=0
while [ $# -gt 0 ]; do
  case "$1" in
    --ns) ns=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --wait) wait_s=$2; shift 2 ;;
    --bag) bag=$2; shift 2 ;;
    --at) at=$2; shift 2 ;;
    -h|--help) sed -n 2,10p "$0"; exit 0 ;;
    *) echo "screenshot: unknown argument $1 (see --help)" >&2; exit 2 ;;
  esac
done
say() { printf '[screenshot] %s\n' "$*"; }

need=()
for pair in rviz:rviz Xvfb:xvfb xwd:x11-apps; do
  command -v "${pair%%:*}" >/dev/null || need+=("${pair##*:}")
done
dpkg-query -W -f='${db:Status-Abbrev}' imagemagick 2>/dev/null | grep -q '^ii' || need+=(imagemagick)
if [ ${#need[@]} -gt 0 ]; then
  say "installing ${need[*]}"
  sudo_if() { if [ "$(id -u)" -eq 0 ]; then "$@"; else sudo "$@"; fi; }
  export DEBIAN_FRONTEND=noninteractive
  sudo_if apt-get update -qq
  sudo_if apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null
fi

# shellcheck disable=SC1091
source scripts/env.sh
export ROS_HOME; ROS_HOME=${ROS_HOME:-$(mktemp -d /tmp/ommp_shot.XXXXXX)}
export ROS_LOG_DIR="$ROS_HOME/log"
pids=()
cleanup() {  # newest first (rviz before its X server), each given 3 s to end
  for ((i = ${#pids[@]} - 1; i >= 0; i--)); do
    kill -INT "${pids[i]}" 2>/dev/null || continue
    for _ in $(seq 30); do kill -0 "${pids[i]}" 2>/dev/null || break; sleep 0.1; done
    kill -KILL "${pids[i]}" 2>/dev/null || true
  done
}
trap cleanup EXIT
start() { "$@" >>"$ROS_HOME/screenshot.log" 2>&1 & pids+=("$!"); }

free_port() { .venv/bin/python -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }

if [ -n "$bag" ]; then
  [ -f "$bag" ] || { echo "screenshot: no bag file $bag" >&2; exit 2; }
  port=$(free_port)
  export ROS_MASTER_URI="http://127.0.0.1:$port"
  start rosmaster --core -p "$port"
  for _ in $(seq 50); do rostopic list >/dev/null 2>&1 && break; sleep 0.2; done
  # The bag's fleet namespace and robot ids, from its <ns>/<id>/state topics.
  read -r ns ids < <(.venv/bin/python -c 'import sys; from ommp_ros1.report import bag_fleet
ns, ids = bag_fleet(sys.argv[1]); print(ns, ",".join(ids))' "$bag")
  say "bag $bag: fleet $ns, robots $ids"
  start rosbag play --quiet --loop --start "$at" "$bag"
  start env ROS_NAMESPACE="$ns" .venv/bin/python nodes/fleet_viz _robots:="[$ids]"
fi
rostopic list >/dev/null 2>&1 || { echo "screenshot: no ROS master at $ROS_MASTER_URI (start a fleet, or use --bag)" >&2; exit 2; }

# rviz wants its fixed frame in tf: a static map -> screenshot_anchor is harmless to a fleet.
start .venv/bin/python -c '
import rospy, tf2_ros
from geometry_msgs.msg import TransformStamped
rospy.init_node("screenshot_anchor", anonymous=True)
t = TransformStamped(); t.header.frame_id = "map"; t.child_frame_id = "screenshot_anchor"
t.header.stamp = rospy.Time.now(); t.transform.rotation.w = 1.0
tf2_ros.StaticTransformBroadcaster().sendTransform(t); rospy.spin()'

display=""
for n in $(seq 90 120); do [ -e "/tmp/.X$n-lock" ] || { display=":$n"; break; }; done
[ -n "$display" ] || { echo "screenshot: no free X display number" >&2; exit 1; }
start Xvfb "$display" -screen 0 1280x800x24 -nolisten tcp
sleep 1
start env DISPLAY="$display" LIBGL_ALWAYS_SOFTWARE=1 ROS_NAMESPACE="$ns" rviz -d "$root/config/ommp.rviz"
say "rviz on $display in namespace $ns; waiting ${wait_s} s"
sleep "$wait_s"
mkdir -p "$(dirname "$out")"
DISPLAY="$display" xwd -root -silent | convert xwd:- "png:$out"
say "saved $out ($(du -h "$out" | cut -f1)); log: $ROS_HOME/screenshot.log"
