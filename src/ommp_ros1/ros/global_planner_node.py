"""``global_planner``: one per fleet; plans every robot, keeps neighbour sets, serves replans.

Parameters:
    ~scenario (str): a shipped scenario (map + robots); or
    ~map (str) and ~robots (str): map_server YAML and robots YAML; with ~map
        empty the map is taken from the latched ``map`` topic.
    ~planner (dict): ``GlobalPlannerConfig`` (config/global_planner.yaml); the
        robot radius defaults to the robots file's.
    ~frame_id (str, "map"): frame of the published paths.
    ~rebroadcast_rate (float, 0 Hz = never): how often every path is published again.
        The path topics are latched, so a late subscriber gets them anyway; at 1 Hz
        (the old default) deserialising the neighbours' ~500-pose paths was a quarter
        of each local planner's CPU in an 8-robot fleet. The local planners take the
        10 Hz neighbour sets as the sign that this node is alive.
    ~neighbour_rate (float, 10.0 Hz): how often the neighbour sets are published.
    ~v_ref (float, 0.5 m/s): speed of the travel-time choice before a robot has moved.
    ~state_timeout (float, 1.0 s): a robot whose ``state`` is older than this (its
        local planner died), or that has published none this long after the node
        started, is published on ``unresponsive_robots``.
    ~unresponsive_margin (float, 0.1 m): added to such a robot's radius there. It
        cannot react and is placed only by its odometry; in a traced fleet_e2e run a
        robot braking for its goal beside a dead one, its NLP infeasible at 1 m/s,
        drove tails 8 cm into the dead robot's d0, 3 cm past touching.
Robots that will not move -- unresponsive ones, and robots whose state has been
    STOPPED or FAILED for ``planner/replan/blocked_after_s`` -- are closed discs in
    every other robot's replans (whatever the request's regions: a local planner
    leaves an unresponsive robot out of its request), and once one has held for
    ``blocked_after_s`` every robot whose path runs through it is replanned without
    waiting for its own request (``FleetService.set_blockers``).
A replan request whose ``robot_id`` is not the robot of its topic, or whose frame
    is not ~frame_id, is logged (naming the robot) and ignored; unknown names among
    its ``blocking_robots`` are logged and the request is served (its regions are
    geometry). An unresponsive robot off the map is logged and not closed.
Subscribes (per robot id): ``<id>/state`` (RobotState), ``<id>/goal`` (PoseStamped,
    so rviz's "2D Nav Goal" works through a remap), ``<id>/replan_request``
    (ReplanRequest), ``<id>/local_trajectory`` (LocalTrajectory: the pace along the
    path, hence T_opti; without fresh ones the states' progress gives it),
    ``<id>/odom`` (nav_msgs/Odometry from the base driver; composed with the
    robot's start pose, the static map -> <id>/odom, it locates a robot whose
    planner died; subscribed only while the robot's state is silent).
Publishes (per robot id): ``<id>/global_path`` (nav_msgs/Path, latched),
    ``<id>/weighted_path`` (WeightedPath, latched), ``<id>/planner_status``
    (PlannerStatus, latched), ``<id>/neighbours`` (NeighbourSet); and for the fleet
    ``unresponsive_robots`` (MovingObstacleArray, with the neighbour sets): every
    robot whose ``state`` is older than ~state_timeout, or that has not published
    one yet, as a still disc at its odometry pose (or its start pose). Its local
    planner publishes no trajectory, so the robots near it would otherwise see
    nothing, or only where it meant to go;
    every local planner treats these as higher priority (never ignored).
Planning runs in ``FleetService``'s worker thread, so state callbacks and the
neighbour timer never wait for it. A robot that cannot be planned gets a status
naming the robot and the cell, keeps its previous path (or none), and every
other robot is served as before. A broken map, robots file or config ends the
node at start-up with a fatal log and exit status 1.
"""
from __future__ import annotations

import math
from typing import Dict, Optional, Tuple

import numpy as np
import rospy
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import OccupancyGrid, Odometry, Path
from ommp_ros1.msg import (LocalTrajectory, MovingObstacle, MovingObstacleArray, NeighbourSet, PlannerStatus,
                           ReplanRequest, RobotState, TrajectoryPoint, WeightedPath)

from ..config import from_dict
from ..errors import (FitError, GoalOccupied, NoPathFound, OmmpError, OutsideMap, PlannerError,
                      StartOccupied)
from ..geometry import Pose2D
from ..global_planner import GlobalPath, GlobalPlanner, GlobalPlannerConfig
from ..global_planner.blockers import BlockerTracker
from ..global_planner.fleet import FleetService, Outcome
from ..gridmap import GridMap
from ..mapfile import load_map
from ..scenario import load_robots, shipped_paths
from . import logbridge
from .conversions import msg_to_grid, msg_to_pose, pose_to_msg

STATUS_NAMES = {RobotState.IDLE: "idle", RobotState.MOVING: "moving", RobotState.WAITING: "waiting",
                RobotState.ARRIVED: "arrived", RobotState.STOPPED: "stopped", RobotState.FAILED: "failed"}
CODES = ((StartOccupied, PlannerStatus.START_OCCUPIED), (GoalOccupied, PlannerStatus.GOAL_OCCUPIED),
         (OutsideMap, PlannerStatus.OUTSIDE_MAP), (NoPathFound, PlannerStatus.NO_PATH),
         (FitError, PlannerStatus.FIT_FAILED))


def path_msgs(path: GlobalPath, frame_id: str, stamp: rospy.Time, revision: int,
              replanned: bool) -> Tuple[Path, WeightedPath]:
    """A GlobalPath as nav_msgs/Path and as WeightedPath (same poses)."""
    plain = Path()
    plain.header.frame_id, plain.header.stamp = frame_id, stamp
    for (x, y), yaw in zip(path.xy, path.yaw):
        pose = PoseStamped()
        pose.header = plain.header
        pose.pose = pose_to_msg(Pose2D(float(x), float(y), float(yaw)))
        plain.poses.append(pose)
    weighted = WeightedPath(robot_id=path.robot, revision=revision, replanned=replanned, path=plain,
                            weight=path.weight.tolist(), curvature=path.curvature.tolist())
    weighted.header = plain.header
    return plain, weighted


def status_code(outcome: Outcome) -> int:
    """The PlannerStatus code of an outcome."""
    if outcome.rejected:
        return PlannerStatus.REPLAN_REJECTED
    for kind, code in CODES:
        if isinstance(outcome.error, kind):
            return code
    return PlannerStatus.NO_PATH if isinstance(outcome.error, PlannerError) else PlannerStatus.OK


def request_problem(msg: ReplanRequest, rid: str, fleet, frame_id: str) -> str:
    """Why a replan request on ``<rid>/replan_request`` cannot be served ('' if it can)."""
    named = msg.robot_id.strip()
    if named and named != rid:
        known = "a robot of this fleet" if named in fleet else f"not a robot of this fleet ({', '.join(fleet)})"
        return f"replan request on {rid}/replan_request names robot {named!r} ({known}), not {rid}"
    if msg.header.frame_id and msg.header.frame_id.lstrip("/") != frame_id:
        return f"robot {rid}: replan request in frame {msg.header.frame_id!r}, expected {frame_id!r}"
    if not (math.isfinite(msg.max_pace) and msg.max_pace >= 0):
        return f"robot {rid}: replan request with max_pace {msg.max_pace} m/s, expected a finite pace >= 0 (0: none)"
    return ""


def odom_in_map(msg: Odometry, start: Tuple[float, float, float]) -> Tuple[float, float]:
    """(x, y) [m] in the map frame of an odometry pose in ``<id>/odom`` (map -> odom = ``start``)."""
    p = msg.pose.pose.position
    c, s = np.cos(start[2]), np.sin(start[2])
    return float(start[0] + c * p.x - s * p.y), float(start[1] + s * p.x + c * p.y)


def number_param(name: str, value, positive: bool = False) -> float:
    """``value`` of parameter ``name`` as a finite float, >= 0 (> 0 if ``positive``).

    Raises:
        OmmpError: it is not; the message names the parameter.
    """
    try:
        out = float(value)
    except (TypeError, ValueError):
        out = math.nan
    if not (math.isfinite(out) and (out > 0.0 if positive else out >= 0.0)):
        raise OmmpError(f"global_planner: {name} must be a number {'>' if positive else '>='} 0, got {value!r}")
    return out


class GlobalPlannerNode:
    """Wires a FleetService to the fleet's topics."""

    def __init__(self, grid: GridMap, robots, config: GlobalPlannerConfig) -> None:
        # every number read (and refused, naming it) before anything starts
        self.frame_id = rospy.get_param("~frame_id", "map")
        v_ref = number_param("~v_ref", rospy.get_param("~v_ref", 0.5), positive=True)
        self.state_timeout = number_param("~state_timeout", rospy.get_param("~state_timeout", 1.0), positive=True)
        self.unresponsive_margin = number_param("~unresponsive_margin", rospy.get_param("~unresponsive_margin", 0.1))
        neighbour_rate = number_param("~neighbour_rate", rospy.get_param("~neighbour_rate", 10.0), positive=True)
        rebroadcast = number_param("~rebroadcast_rate", rospy.get_param("~rebroadcast_rate", 0.0))
        self.service = FleetService(GlobalPlanner(grid, config), robots, self._on_outcome,
                                    config.comm_radius_m, v_ref)
        self.radius = config.comm_radius_m
        self.robot_radius = config.robot_radius_m
        self._start = {str(r.id): (float(r.start.x), float(r.start.y), float(r.start.yaw)) for r in robots}
        self.tracker = BlockerTracker(self.state_timeout, config.replan.blocked_after_s)
        for rid, (x, y, _) in self._start.items():
            self.tracker.expect(rid, (x, y), rospy.get_time())
        self.pub_unresponsive = rospy.Publisher("unresponsive_robots", MovingObstacleArray, queue_size=1)
        self._replanned: Dict[str, bool] = {}
        self._odom_subs: Dict[str, rospy.Subscriber] = {}
        self._silent_at: Dict[str, float] = {}  # rid -> when its state was last found silent [s]
        self._msgs: Dict[str, tuple] = {}
        self.pub: Dict[str, Dict[str, rospy.Publisher]] = {}
        for rid in self.service.robots:
            self.pub[rid] = {
                "path": rospy.Publisher(f"{rid}/global_path", Path, queue_size=1, latch=True),
                "weighted": rospy.Publisher(f"{rid}/weighted_path", WeightedPath, queue_size=1, latch=True),
                "status": rospy.Publisher(f"{rid}/planner_status", PlannerStatus, queue_size=4, latch=True),
                "neighbours": rospy.Publisher(f"{rid}/neighbours", NeighbourSet, queue_size=1),
            }
            rospy.Subscriber(f"{rid}/state", RobotState, self._on_state, rid, queue_size=4)
            rospy.Subscriber(f"{rid}/goal", PoseStamped, self._on_goal, rid, queue_size=2)
            rospy.Subscriber(f"{rid}/replan_request", ReplanRequest, self._on_replan, rid, queue_size=2)
            rospy.Subscriber(f"{rid}/local_trajectory", LocalTrajectory, self._on_trajectory, rid,
                             queue_size=1)
        self.service.start()
        self.service.plan_all()
        rospy.Timer(rospy.Duration(1.0 / neighbour_rate), self._publish_neighbours)
        if rebroadcast > 0.0:
            rospy.Timer(rospy.Duration(1.0 / rebroadcast), self._rebroadcast)

    def shutdown(self) -> None:
        """Stop the planning worker."""
        self.service.stop()

    # -- callbacks (rospy threads) ---------------------------------------------
    def _on_state(self, msg: RobotState, rid: str) -> None:
        stamp = msg.header.stamp.to_sec() if not msg.header.stamp.is_zero() else rospy.get_time()
        self.tracker.observe_state(rid, (msg.pose.x, msg.pose.y), STATUS_NAMES.get(msg.status, "unknown"),
                                   rospy.get_time())
        try:
            self.service.update_state(rid, msg.pose.x, msg.pose.y, stamp)
        except ValueError as err:
            rospy.logwarn_throttle(5.0, f"global_planner: {err}; state ignored")

    def _on_odom(self, msg: Odometry, rid: str) -> None:
        self.tracker.observe_odometry(rid, odom_in_map(msg, self._start[rid]))

    def _on_goal(self, msg: PoseStamped, rid: str) -> None:
        if msg.header.frame_id and msg.header.frame_id.lstrip("/") != self.frame_id:
            self._status(rid, PlannerStatus.NO_PATH, f"robot {rid}: goal in frame "
                         f"{msg.header.frame_id!r}, expected {self.frame_id!r}; ignored")
            return
        rospy.loginfo(f"global_planner: new goal for robot {rid}: "
                      f"({msg.pose.position.x:.2f}, {msg.pose.position.y:.2f})")
        self.service.set_goal(rid, (msg.pose.position.x, msg.pose.position.y))

    def _on_replan(self, msg: ReplanRequest, rid: str) -> None:
        problem = request_problem(msg, rid, self.service.robots, self.frame_id)
        if problem:
            rospy.logwarn(f"global_planner: {problem}; request ignored")
            return
        unknown = [b for b in msg.blocking_robots if b not in self.service.robots]
        if unknown:
            rospy.logwarn(f"global_planner: robot {rid}: replan request names blocking robot(s) "
                          f"{', '.join(map(repr, unknown))} not in this fleet; its regions are still avoided")
        avoid = np.array([[p.x, p.y] for p in msg.avoid], dtype=float).reshape(-1, 2)
        radius: Optional[float] = msg.avoid_radius if msg.avoid_radius > 0 else None
        self.service.replan(rid, (msg.pose.x, msg.pose.y), avoid, radius, msg.max_pace or None)

    def _on_trajectory(self, msg: LocalTrajectory, rid: str) -> None:
        if msg.points:
            txy = np.array([[p.t, p.x, p.y] for p in msg.points], dtype=float)
            stamp = msg.header.stamp.to_sec() if not msg.header.stamp.is_zero() else rospy.get_time()
            try:
                self.service.update_local_trajectory(rid, txy, stamp)
            except ValueError as err:
                rospy.logwarn_throttle(5.0, f"global_planner: {err}; trajectory ignored")

    # -- outputs ---------------------------------------------------------------
    def _on_outcome(self, outcome: Outcome) -> None:
        code = status_code(outcome)
        if outcome.error is not None:
            rospy.logwarn(f"global_planner: {outcome.error}; robot {outcome.robot} keeps its "
                          f"{'previous path' if outcome.path is not None else 'lack of a path'}")
            self._status(outcome.robot, code, str(outcome.error))
            return
        if outcome.rejected:
            choice = outcome.choice
            self._status(outcome.robot, code, f"robot {outcome.robot}: replan not faster "
                         f"(T_new {choice.t_new_s:.1f} s >= T_old {choice.t_old_s:.1f} s); old path kept")
            return
        self._replanned[outcome.robot] = outcome.kind == "replan"
        self._publish_path(outcome.robot)
        why = f" (replanned without the travel-time comparison: {outcome.reason})" if outcome.reason else ""
        if why:
            rospy.loginfo(f"global_planner: robot {outcome.robot}: new path{why}")
        self._status(outcome.robot, code, f"robot {outcome.robot}: path revision {outcome.revision}, "
                     f"{outcome.path.length_m:.2f} m{why}")

    def _status(self, rid: str, code: int, message: str) -> None:
        msg = PlannerStatus(robot_id=rid, code=code, message=message)
        msg.header.stamp = rospy.Time.now()
        self.pub[rid]["status"].publish(msg)

    def _publish_path(self, rid: str) -> None:
        path, revision = self.service.path(rid), self.service.revision(rid)
        if path is None:
            return
        cached = self._msgs.get(rid)
        if cached is None or cached[0] != revision:  # build once per path: re-broadcasts reuse it
            cached = (revision, *path_msgs(path, self.frame_id, rospy.Time.now(), revision,
                                           self._replanned.get(rid, False)))
            self._msgs[rid] = cached
        self.pub[rid]["path"].publish(cached[1])
        self.pub[rid]["weighted"].publish(cached[2])

    def _rebroadcast(self, _event) -> None:
        for rid in self.service.robots:
            self._publish_path(rid)

    def _publish_neighbours(self, _event) -> None:
        stamp = rospy.Time.now()
        for rid, near in self.service.neighbours().items():
            msg = NeighbourSet(robot_id=rid, radius=self.radius, neighbours=[n for n, _ in near],
                               distance=[d for _, d in near])
            msg.header.stamp, msg.header.frame_id = stamp, self.frame_id
            self.pub[rid]["neighbours"].publish(msg)
        self._publish_unresponsive(stamp)

    _ODOM_HOLD_S = 10.0  # odometry followed this long after a robot's state was last silent [s]

    def _follow_odometry(self, robots, now: float) -> None:
        """Follow the odometry of ``robots`` (those whose state is silent) and of robots silent
        within ``_ODOM_HOLD_S``.

        Odometry is only needed where a robot's own state no longer tells its pose, and a
        fleet's odometry at 50 Hz each was much of this node's CPU; the hold keeps a robot
        whose state comes and goes (a loaded machine) from re-subscribing every time.
        """
        self._silent_at.update((rid, now) for rid in robots)
        for rid in [r for r in self._odom_subs if now - self._silent_at.get(r, now) > self._ODOM_HOLD_S]:
            self._odom_subs.pop(rid).unregister()
            self.tracker.forget_odometry(rid)
        for rid in set(robots) - set(self._odom_subs):
            if rid in self._start:
                self._odom_subs[rid] = rospy.Subscriber(f"{rid}/odom", Odometry, self._on_odom, rid, queue_size=1)

    def _publish_unresponsive(self, stamp: rospy.Time) -> None:
        """Robots whose ``state`` went stale, as still discs where their odometry says they are;
        then every robot that will not move goes to the service as a blocker."""
        out = MovingObstacleArray()
        out.header.stamp, out.header.frame_id = stamp, self.frame_id
        now = rospy.get_time()
        gone = self.tracker.unresponsive(now)
        self._follow_odometry({b.robot for b in gone}, now)
        for b in gone:
            points = [TrajectoryPoint(t=t, x=b.xy[0], y=b.xy[1]) for t in (0.0, 1.0)]
            out.obstacles.append(MovingObstacle(id=b.robot, radius=float(self.robot_radius + self.unresponsive_margin),
                                                points=points))
        self.pub_unresponsive.publish(out)
        blockers = self.tracker.blockers(now)
        sent = self.service.set_blockers(blockers, now)
        if sent:
            rospy.loginfo(f"global_planner: robots that will not move: "
                          f"{', '.join(f'{b.robot} ({b.reason})' for b in blockers)}; replanning "
                          f"{', '.join(sent)}, whose paths run through them")


def _load() -> Tuple[GridMap, list, float]:
    """The map, the robots and their radius, from the parameters (or the map topic)."""
    name = rospy.get_param("~scenario", "") or ""
    map_path, robots_path = (str(p) for p in shipped_paths(name)) if name else (
        rospy.get_param("~map", "") or "", rospy.get_param("~robots", "") or "")
    if not robots_path:
        raise OmmpError("global_planner: set ~scenario, or ~robots (with ~map or the map topic)")
    robots, radius = load_robots(robots_path)
    if map_path:
        return load_map(map_path), robots, radius
    rospy.loginfo("global_planner: waiting for the map topic")
    return msg_to_grid(rospy.wait_for_message("map", OccupancyGrid), rospy.resolve_name("map")), robots, radius


def main() -> None:
    """Run the node."""
    rospy.init_node("global_planner")
    logbridge.attach()
    try:
        grid, robots, radius = _load()
        params = dict(rospy.get_param("~planner", {}) or {})
        params.setdefault("robot_radius_m", radius)
        config = from_dict(GlobalPlannerConfig, params, "~planner")
        node = GlobalPlannerNode(grid, robots, config)
    except OmmpError as err:
        logbridge.fatal("global_planner: %s", err)
    rospy.loginfo(f"global_planner: {len(node.service.robots)} robots on a {grid.width} x {grid.height} "
                  f"map at {grid.resolution:g} m; planning")
    rospy.on_shutdown(node.shutdown)
    rospy.spin()
