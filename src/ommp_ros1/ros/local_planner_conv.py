"""Conversions between the local planner's core types and its ROS messages."""
from __future__ import annotations

import math
from typing import List, Optional, Sequence, Tuple

import numpy as np
import rospy
from nav_msgs.msg import Odometry
from ommp_ros1.msg import (LocalTrajectory, MovingObstacleArray, RobotState, TrajectoryPoint, WeightedPath)

from ..errors import InvalidState
from ..local_planner.plan import LocalPlan
from ..local_planner.priority import TrajectoryObstacle
from ..local_planner.reference import ReferencePath
from .conversions import quaternion_to_yaw


def odom_to_state(msg: Odometry, initial: Tuple[float, float, float], axle_m: float) -> np.ndarray:
    """[x, y, v_r, v_l, theta] in the map frame from odometry in ``<id>/odom``.

    ``initial`` is the static map -> odom transform (x, y, yaw); the wheel speeds
    come from the body twist (v, omega) and the axle track [m].
    """
    p, q = msg.pose.pose.position, msg.pose.pose.orientation
    ox, oy, oyaw = initial
    c, s = math.cos(oyaw), math.sin(oyaw)
    yaw = oyaw + quaternion_to_yaw(q)
    v, w = msg.twist.twist.linear.x, msg.twist.twist.angular.z
    return np.array([ox + c * p.x - s * p.y, oy + s * p.x + c * p.y,
                     v + 0.5 * w * axle_m, v - 0.5 * w * axle_m, yaw], dtype=float)


def path_to_reference(msg: WeightedPath) -> ReferencePath:
    """The path's poses as a ReferencePath; s from the remaining-length weights when given."""
    xy = np.array([[ps.pose.position.x, ps.pose.position.y] for ps in msg.path.poses], dtype=float)
    what = f"weighted_path of {msg.robot_id or '?'} (revision {msg.revision})"
    if len(xy) == 0:
        raise InvalidState(f"{what}: no poses")
    s = None
    if len(msg.weight) == len(xy):
        s = float(msg.weight[0]) - np.asarray(msg.weight, dtype=float)
    return ReferencePath.from_arrays(xy, s, what)


def trajectory_to_obstacle(msg: LocalTrajectory, path_xy: Optional[np.ndarray]) -> TrajectoryObstacle:
    """A neighbour's LocalTrajectory as a moving obstacle with its weight."""
    t0 = msg.header.stamp.to_sec()
    times = np.array([t0 + p.t for p in msg.points], dtype=float)
    xy = np.array([[p.x, p.y] for p in msg.points], dtype=float).reshape(-1, 2)
    first = msg.points[0] if msg.points else None  # where the guard's braking starts
    state0 = None if first is None else np.array([first.x, first.y, first.v_right, first.v_left, first.theta])
    return TrajectoryObstacle(msg.robot_id, times, xy, float(msg.radius), float(msg.weight), path_xy,
                              state0=state0)


_OFF_PLAN = (RobotState.STOPPED, RobotState.FAILED, RobotState.IDLE)
_SOLVE_GAP_S = 0.2  # a trajectory this much older than the state is no longer being published [s]
_STILL_S = 1.5  # a robot that stopped publishing trajectories is held still this long ahead [s]


def neighbour_obstacle(traj: LocalTrajectory, path_xy: Optional[np.ndarray], state: Optional[tuple],
                       now: float, timeout_s: float) -> TrajectoryObstacle:
    """A neighbour's trajectory with whether it is on a solved plan (see local_planner_node's doc).

    ``state`` is (receipt time [s], RobotState) or None (none received yet: taken
    as committed, the paper's rule). A neighbour off its plan (state STOPPED,
    FAILED or IDLE, or no state for ``timeout_s``) is not committed; if its last
    trajectory is older than its state (it stopped publishing them, e.g. on stale
    inputs), it is a still disc at the state's pose.
    """
    ob = trajectory_to_obstacle(traj, path_xy)
    if state is None:
        return ob
    seen, msg = state
    if now - seen <= timeout_s and msg.status not in _OFF_PLAN:
        return ob
    stamp = msg.header.stamp.to_sec()
    if stamp - float(ob.times[0]) > _SOLVE_GAP_S:
        return _still_at(ob.id, msg, now, ob.radius_m, ob.weight)
    return TrajectoryObstacle(ob.id, ob.times, ob.xy, ob.radius_m, ob.weight, ob.path_xy, committed=False)


def state_only_obstacle(rid: str, state: tuple, now: float, radius_m: float) -> TrajectoryObstacle:
    """A neighbour that publishes its state but no trajectory yet (its planner is still preparing
    the map's NLP, or has no path): a still disc at the state's pose, off its plan.

    Without it such a robot was invisible to the others, and one drove into it at its start.
    Its radius is this robot's (RobotState carries none).
    """
    return _still_at(rid, state[1], now, float(radius_m), state[1].weight)


def _still_at(rid: str, msg: RobotState, now: float, radius_m: float, weight: float) -> TrajectoryObstacle:
    """A robot off its plan as a disc standing at its state's pose for the next ``_STILL_S``."""
    xy = np.array([[msg.pose.x, msg.pose.y]] * 2, dtype=float)
    return TrajectoryObstacle(rid, np.array([now, now + _STILL_S]), xy, radius_m, weight, None, committed=False)


def moving_obstacles(msg: MovingObstacleArray) -> List[TrajectoryObstacle]:
    """People, forklifts, foreign robots: always higher priority (weight None)."""
    t0 = msg.header.stamp.to_sec()
    out = []
    for ob in msg.obstacles:
        times = np.array([t0 + p.t for p in ob.points], dtype=float)
        xy = np.array([[p.x, p.y] for p in ob.points], dtype=float).reshape(-1, 2)
        out.append(TrajectoryObstacle(ob.id, times, xy, float(ob.radius)))
    return out


_STATUS = {"solved": LocalTrajectory.SOLVED, "fallback": LocalTrajectory.FALLBACK,
           "braking": LocalTrajectory.BRAKING, "evading": LocalTrajectory.EVADING,
           "overdue": LocalTrajectory.OVERDUE}


def plan_status(status: str) -> int:
    """A LocalPlan's status string as the message's constant (ValueError names an unknown one)."""
    try:
        return _STATUS[status]
    except KeyError:
        raise ValueError(f"local plan status {status!r} unknown; known: {', '.join(_STATUS)}") from None


def plan_to_msg(plan: LocalPlan, robot_id: str, radius: float, frame_id: str) -> LocalTrajectory:
    """A LocalPlan as the LocalTrajectory the neighbours read, with its solve's figures.

    The period figures (``cycle_time``, ``missed_periods``, ``period``) are the
    node's, set by it just before publishing.
    """
    msg = LocalTrajectory()
    msg.header.stamp = rospy.Time.from_sec(float(plan.times[0]))
    msg.header.frame_id = frame_id
    msg.robot_id, msg.weight, msg.radius = robot_id, float(plan.weight), float(radius)
    t0 = float(plan.times[0])
    msg.points = [TrajectoryPoint(t=float(t) - t0, x=float(q[0]), y=float(q[1]), theta=float(q[4]),
                                  v_right=float(q[2]), v_left=float(q[3]))
                  for t, q in zip(plan.times, plan.states)]
    msg.status, msg.solver = plan_status(plan.status), str(plan.solver)
    msg.solver_status = str(plan.extra.get("status", ""))
    msg.solve_time, msg.cpu_time = float(plan.solve_time_s), float(plan.extra.get("cpu_s", 0.0))
    return msg


def path_arrays(msg: WeightedPath) -> Tuple[np.ndarray, np.ndarray]:
    """A neighbour's path as (xy (n, 2), remaining-length weights (n,)), converted once on receipt:
    converting its ~500 poses at every solve for every neighbour cost ~0.8 ms a period."""
    xy = np.array([[ps.pose.position.x, ps.pose.position.y] for ps in msg.path.poses], dtype=float).reshape(-1, 2)
    return xy, np.asarray(msg.weight, dtype=float)


def path_ahead(path: Tuple[np.ndarray, np.ndarray], weight: float, reach_m: float) -> np.ndarray:
    """The part of a neighbour's path (``path_arrays``) from its current remaining length ``weight`` on,
    ``reach_m`` long."""
    xy, w = path
    if len(w) != len(xy) or len(xy) == 0:
        return xy
    keep = (w <= weight + 1e-6) & (w >= weight - reach_m)
    return xy[keep] if np.any(keep) else xy[-1:]


def names(ids: Sequence[str]) -> List[str]:
    """Neighbour ids without empties or duplicates, order kept."""
    return [i for i in dict.fromkeys(ids) if i]
