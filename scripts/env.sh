# Source this file (bash) to use ommp_ros1 with ROS from this checkout:
#   source scripts/env.sh
# It sources the catkin workspace and puts the venv's packages (casadi,
# python-can, ...) in front, so nodes run by roslaunch/rosrun find them too.
_ommp_root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
# catkin's profile scripts read unset variables: relax `set -u` while sourcing.
_ommp_u=$([[ $- == *u* ]] && echo 1 || true)
set +u
# shellcheck disable=SC1091
source "$_ommp_root/.catkin_ws/devel/setup.bash"
[ -n "$_ommp_u" ] && set -u
_ommp_site=$("$_ommp_root/.venv/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')
export PATH="$_ommp_root/.venv/bin:$PATH"
export PYTHONPATH="$_ommp_site:${PYTHONPATH:-}"
export ROS_HOSTNAME="${ROS_HOSTNAME:-127.0.0.1}"
unset _ommp_root _ommp_site _ommp_u
