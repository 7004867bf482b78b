#!/usr/bin/env bash
# Run every test/rostest/*.test with rostest against its own master; fail if any fails.
# (catkin_make run_tests exits 0 even when tests fail, so each rostest's exit code is used.)
set -uo pipefail
cd "$(dirname "$0")/.."
source scripts/env.sh
export ROS_HOME; ROS_HOME=$(mktemp -d /tmp/ommp_ros_home.XXXXXX)
passed=0; failed=0; failures=()

# A test with retry="1" that passed the second time: say so, with the first attempt's report.
first_attempt() {
  grep -qs "failed, retrying" "$ROS_LOG_DIR"/rostest-*.log || return 0
  echo "[rostest] $1 passed on its retry; the first attempt failed:"
  grep -rh -A60 "report:" "$ROS_LOG_DIR" --include='*.log' | grep -E "^(ok   |FAIL |closest|  )" | head -60
}
tests=("$@")
[ ${#tests[@]} -gt 0 ] || tests=(test/rostest/*.test)
for test in "${tests[@]}"; do
  [ -e "$test" ] || continue
  name=$(basename "$test")
  start=$(date +%s)
  export ROS_LOG_DIR="$ROS_HOME/log/$name"
  if timeout 1800 rostest "$test" > "$ROS_HOME/$name.log" 2>&1; then
    passed=$((passed + 1)); echo "[rostest] PASS $name ($(( $(date +%s) - start )) s)"
    first_attempt "$name"
  else
    failed=$((failed + 1)); failures+=("$name"); echo "[rostest] FAIL $name ($(( $(date +%s) - start )) s)"
    tail -40 "$ROS_HOME/$name.log"
  fi
done
echo "rostest: $passed passed, $failed failed"
# CI shows only the end of the output: repeat each failure's assertion there.
for name in "${failures[@]}"; do
  echo "[rostest] $name failed:"
  awk 'on && /^--------------------/ {exit} /^(FAILURE|ERROR): / {on=1} on' "$ROS_HOME/$name.log" | head -60
done
[ "$failed" -eq 0 ] || { echo "[rostest] failed: ${failures[*]} (logs in $ROS_HOME)"; exit 1; }
rm -rf "$ROS_HOME"
