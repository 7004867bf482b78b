#!/usr/bin/env bash
# make demo [SCENARIO=warehouse] [ROBOTS=8] [RVIZ=1]: a whole fleet through real ROS, headless.
#
#   scripts/demo.sh [SCENARIO] [ROBOTS] [RVIZ]
#
# A private master on a free port; fleet.launch with the map, the global planner, one local
# planner, base driver and fake base per robot on the loopback CAN bus, fleet_viz (RVIZ=1) and a bag of
# the fleet's topics; until every robot reports ARRIVED or DEMO_TIME_LIMIT seconds (default 300)
# pass after every robot is up (robots may take DEMO_START_LIMIT s, default 900, to come up). Then the fleet is stopped, `python -m ommp_ros1 report` turns the bag into
# trajectories.csv, summary.json and plots, and the summary is printed. Everything stays in
# the folder the script names (DEMO_OUT, default out/demo/<scenario>_<robots>_<time>).
# RVIZ=1: rviz in a window when DISPLAY is set, else under Xvfb with a screenshot (rviz.png).
# The local planners' compiled NLP is built once before the robots start (cached: the first
# run on a machine takes minutes, later ones seconds).
set -euo pipefail
cd "$(dirname "$0")/.."
scenario=${1:-warehouse}; robots=${2:-8}; rviz=${3:-0}
limit=${DEMO_TIME_LIMIT:-300}
start_limit=${DEMO_START_LIMIT:-900}
out=${DEMO_OUT:-out/demo/${scenario}_${robots}_$(date +%Y%m%d_%H%M%S)}
mkdir -p "$out"; out=$(cd "$out" && pwd)
say() { printf '[demo] %s\n' "$*"; }

# shellcheck disable=SC1091
source scripts/env.sh
export ROS_HOME="$out/ros"; export ROS_LOG_DIR="$ROS_HOME/log"; mkdir -p "$ROS_LOG_DIR"
export ROS_HOSTNAME=127.0.0.1
free_port() { .venv/bin/python -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }
port=$(free_port); can_port=$(free_port)
export ROS_MASTER_URI="http://127.0.0.1:$port"

# Fail before starting anything on a bad scenario or count.
.venv/bin/python - "$scenario" "$robots" > "$out/robots.txt" <<'EOF'
import sys
from ommp_ros1.errors import OmmpError
from ommp_ros1.scenario import load_named
try:
    scenario = load_named(sys.argv[1], int(sys.argv[2]))
except (OmmpError, ValueError) as err:
    sys.exit(f"[demo] {err}")
print(" ".join(r.id for r in scenario.robots))
EOF
ids=$(cat "$out/robots.txt")

gui=false
[ "$rviz" = 1 ] && [ -n "${DISPLAY:-}" ] && gui=true
viz=false  # fleet_viz only for rviz: headless, nobody reads its markers, and it took 0.17 of a core
[ "$rviz" = 1 ] && viz=true
say "$scenario with $robots robots ($ids); master $ROS_MASTER_URI; output $out"
# A simulated robot's nodes (planner, driver, its share of the fake bases and the bus) need about
# 0.4 of a core in real time (README, "Real-time capacity"): say so before a long wait.
cores=$(nproc)
if [ $((robots * 4)) -gt $((cores * 10)) ]; then
  say "note: $robots simulated robots need about $((robots * 4 / 10)) cores in real time, this machine has $cores;" \
      "expect late solves and slow robots (on 2 cores, ROBOTS=2 keeps about 99 % of solves within 50 ms)"
fi
roslaunch -p "$port" ommp_ros1 fleet.launch scenario:="$scenario" robots:="$robots" \
  can_port:="$can_port" record:="$out/fleet.bag" rviz:="$gui" viz:="$viz" startup_timeout:=600 \
  > "$out/launch.log" 2>&1 &
launch=$!
stop_fleet() {
  kill -0 "$launch" 2>/dev/null || return 0
  kill -INT "$launch"; wait "$launch" || true
}
trap stop_fleet EXIT
for _ in $(seq 100); do rostopic list >/dev/null 2>&1 && break; sleep 0.2; done  # the master is up

shot=""
if [ "$rviz" = 1 ] && [ "$gui" = false ]; then
  # headless rviz: a screenshot once the robots are under way
  ( sleep 1; .venv/bin/python - "$ids" <<'EOF'
import sys, rospy
from ommp_ros1.msg import RobotState
rospy.init_node("demo_shot_wait", anonymous=True)
moving = set()
ids = sys.argv[1].split()
def seen(msg):
    if msg.status == RobotState.MOVING:
        moving.add(msg.robot_id)
subs = [rospy.Subscriber(f"{rid}/state", RobotState, seen) for rid in ids]
while not rospy.is_shutdown() and len(moving) < max(1, len(ids) // 2):
    rospy.sleep(0.5)
EOF
    sleep 5; bash scripts/screenshot.sh --out "$out/rviz.png" --wait 25 ) > "$out/screenshot.log" 2>&1 &
  shot=$!
fi

# Watch the fleet: progress every 10 s, until all arrive or the time limit.
set +e
.venv/bin/python - "$limit" "$ids" "$start_limit" <<'EOF'
import sys, time
import rospy
from ommp_ros1.msg import RobotState
limit, ids, start_limit = float(sys.argv[1]), sys.argv[2].split(), float(sys.argv[3])
rospy.init_node("demo_watch", anonymous=True)
states = {}
subs = [rospy.Subscriber(f"{rid}/state", RobotState, lambda m, r=rid: states.__setitem__(r, m))
        for rid in ids]
launched = time.monotonic()
while not rospy.is_shutdown() and len(states) < len(ids):
    if time.monotonic() - launched > start_limit:
        sys.exit(f"[demo] not up after {start_limit:.0f} s: {', '.join(r for r in ids if r not in states)}")
    time.sleep(0.5)
print(f"[demo] every robot is up after {time.monotonic() - launched:.0f} s (local NLP compiled or cached)",
      flush=True)
start, last = time.monotonic(), -10.0
names = {getattr(RobotState, n): n for n in ("IDLE", "MOVING", "WAITING", "ARRIVED", "STOPPED", "FAILED")}
while not rospy.is_shutdown():
    now = time.monotonic() - start
    arrived = [r for r in ids if r in states and states[r].status == RobotState.ARRIVED]
    if now - last >= 10.0 or len(arrived) == len(ids):
        last = now
        counts = {}
        for r in ids:
            name = names.get(states[r].status, "?") if r in states else "not up"
            counts[name] = counts.get(name, 0) + 1
        print(f"[demo] {now:5.0f} s: " + ", ".join(f"{n} {k}" for k, n in sorted(counts.items())), flush=True)
    if len(arrived) == len(ids):
        print(f"[demo] every robot arrived {now:.0f} s after the fleet came up")
        sys.exit(0)
    if now > limit:
        late = [r for r in ids if r not in arrived]
        print(f"[demo] time limit {limit:.0f} s: not arrived: {', '.join(late)}")
        for r in late:
            if r in states and states[r].message:
                print(f"[demo]   {r}: {names.get(states[r].status)}: {states[r].message}")
        sys.exit(1)
    time.sleep(0.5)
sys.exit("[demo] interrupted before every robot arrived")  # rospy ended the loop (SIGINT)
EOF
watch_rc=$?
set -e
[ -n "$shot" ] && { wait "$shot" || say "screenshot failed (see $out/screenshot.log)"; }
say "stopping the fleet"
stop_fleet
# what went wrong with a robot (its "is up" lines came after the run and read like news)
grep -E "fleet_spawner: robot|did not come up" "$out/launch.log" | grep -v " is up$" | sed 's/^/[demo] /' || true

say "report of $out/fleet.bag"
.venv/bin/python -m ommp_ros1 report "$out/fleet.bag" --out "$out/report" \
  --scenario "$scenario" --robots-count "$robots" | tee "$out/report.txt"
.venv/bin/python - "$out/report" <<'EOF'
import json, sys
from pathlib import Path
folder = Path(sys.argv[1])
s = json.loads((folder / "summary.json").read_text())
solves = json.loads((folder / "solves.json").read_text())
per = (solves or {}).get("robots", {})
for r in s["robots"]:
    own = per.get(r["id"])
    timing = "" if own is None else (f", solves within period {own['within_period'] * 100:.1f} %, "
                                     f"fallbacks {own['fallbacks']}")
    print(f"[demo]   {r['id']}: reached {r['reached']}, arrival {r['arrival_s']} s, "
          f"path {r['path_length_m']} m, replans {r['replans']}{timing}")
print(f"[demo] makespan {s['makespan_s']} s, sum of arrivals {s['sum_of_arrival_s']} s, "
      f"min separation {s['min_separation_m']} m (2 x radius = {2 * s['robot_radius']} m), "
      f"collisions {s['collisions']}, deadlock {s['deadlock']}")
if solves is None:
    print("[demo] local solves: no solve figures in the bag")
else:
    ms = lambda q: "/".join(f"{q[k]:.1f}" for k in ("median", "p95", "max"))  # noqa: E731
    print(f"[demo] local solves: {solves['solves']}, {solves['within_period'] * 100:.2f} % within their "
          f"{solves['period_ms']:.0f} ms period ({solves['late']} late, {solves['missed_periods']} periods "
          f"without a solve, {solves.get('reused_late', 0)} late answers re-checked and driven, {solves.get('overdue_forecasts', 0)} overdue forecasts; target >= 99 %); NLP solve ms median/p95/max {ms(solves['solve_ms'])}, "
          f"period start to publication {ms(solves['cycle_ms'])}; fallbacks {solves['fallbacks']} "
          f"({', '.join(f'{k} {n}' for k, n in solves['statuses'].items() if k != 'solved')})")
EOF
say "bag, report and plots in $out"
exit "$watch_rc"
