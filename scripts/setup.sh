#!/usr/bin/env bash
# make setup: Debian packages, the venv, the pinned Python requirements and the
# catkin workspace. Idempotent: each step says what it does or that it is done.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
stamps=.stamps
mkdir -p "$stamps"
say() { printf '[setup] %s\n' "$*"; }

sudo_if_needed() { if [ "$(id -u)" -eq 0 ]; then "$@"; else sudo "$@"; fi; }

packages=$(grep -v '^#' scripts/apt-packages.txt | xargs)
missing=$(dpkg-query -W -f='${db:Status-Abbrev} ${Package}\n' $packages 2>/dev/null \
          | awk '$1 == "ii" {print $2}' | sort > "$stamps/apt-present"; \
          printf '%s\n' $packages | sort | comm -23 - "$stamps/apt-present" | xargs)
if [ -n "$missing" ]; then
  say "installing Debian packages: $missing"
  export DEBIAN_FRONTEND=noninteractive
  sudo_if_needed apt-get update -qq
  sudo_if_needed apt-get install -y -qq --no-install-recommends $missing >/dev/null 2>&1 || { say "apt-get install failed"; exit 1; }
else
  say "Debian packages: all present"
fi

if [ ! -x .venv/bin/python ] || [ "$(readlink -f .venv/bin/python)" != "$(readlink -f /usr/bin/python3)" ]; then
  say "creating .venv from /usr/bin/python3 (--system-site-packages, so rospy imports)"
  rm -rf .venv
  /usr/bin/python3 -m venv --system-site-packages .venv
else
  say ".venv: present"
fi

req_hash=$(sha256sum requirements.txt | cut -d' ' -f1)
if [ "$(cat "$stamps/requirements" 2>/dev/null)" != "$req_hash" ]; then
  say "pip-installing requirements.txt into .venv"
  .venv/bin/python -m pip install -q --disable-pip-version-check -r requirements.txt
  echo "$req_hash" > "$stamps/requirements"
else
  say "Python requirements: up to date"
fi
site=$(.venv/bin/python -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')
echo "$root/src" > "$site/ommp_ros1_src.pth"

mkdir -p .catkin_ws/src
ln -sfn ../.. .catkin_ws/src/ommp_ros1
ws_hash=$(cat package.xml CMakeLists.txt setup.py msg/*.msg | sha256sum | cut -d' ' -f1)
ws_hash="$ws_hash $(ls nodes test/rostest 2>/dev/null | sha256sum | cut -d' ' -f1)"
if [ "$(cat "$stamps/ws" 2>/dev/null)" != "$ws_hash" ] || [ ! -f .catkin_ws/devel/setup.bash ]; then
  say "building the catkin workspace .catkin_ws/ (catkin_make -DPYTHON_EXECUTABLE=/usr/bin/python3)"
  (cd .catkin_ws && flock ../.stamps/ws.lock catkin_make -DPYTHON_EXECUTABLE=/usr/bin/python3 >../.stamps/catkin.log 2>&1) \
    || { tail -30 .stamps/catkin.log; say "catkin_make failed (full log: .stamps/catkin.log)"; exit 1; }
  echo "$ws_hash" > "$stamps/ws"
else
  say "catkin workspace: up to date"
fi
say "done. For ROS commands in a shell: source scripts/env.sh"
