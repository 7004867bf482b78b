"""rviz markers of a fleet, built from the fleet's own messages.

This is the one visualisation module of the package: every Marker the
package publishes is built here, from ROS messages only (``RobotState``,
``WeightedPath``, ``LocalTrajectory`` and ``nav_msgs/Path``), so planners never
hold a publisher and the functions are testable without a master.

What is drawn (one marker namespace per kind, marker id = robot index):
    ``body``      the robot's disc as a cylinder, coloured by priority (weight);
    ``comm``      its communication circle of radius R;
    ``path``      its global path;
    ``traj``      its local trajectory on the floor;
    ``spacetime`` the oblique cylinders its local trajectory sweeps in (x, y, t),
                  time drawn as height (the paper's 3-D space-time view);
    ``label``     its id, weight [m] and state as text;
    ``replan``    a marker where a replan was requested or a new path arrived.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Sequence, Tuple

from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

import rospy

CIRCLE_SEGMENTS = 32  # polygon sides of drawn circles: smooth enough at fleet scale


@dataclass(frozen=True)
class VizConfig:
    """How the fleet is drawn.

    Attributes:
        frame_id: fixed frame of every marker.
        comm_radius_m: communication radius R drawn around each robot [m].
        robot_radius_m: disc radius when no trajectory has told it yet [m].
        body_height_m: height of the body cylinders [m].
        time_scale_m_per_s: height per second of planned time in the space-time view [m/s].
        line_width_m: width of path and trajectory lines [m].
        lifetime_s: markers vanish this long after their last refresh [s].
        replan_lifetime_s: how long a replan event stays visible [s].
        rate_hz: how often the fleet's markers are published [Hz].
    """

    frame_id: str = "map"
    comm_radius_m: float = 1.5
    robot_radius_m: float = 0.35
    body_height_m: float = 0.3
    time_scale_m_per_s: float = 0.5
    line_width_m: float = 0.04
    lifetime_s: float = 1.0
    replan_lifetime_s: float = 5.0
    rate_hz: float = 5.0

    def validate(self) -> None:
        """Raise ValueError on non-positive sizes or rates."""
        for name in ("comm_radius_m", "robot_radius_m", "body_height_m", "time_scale_m_per_s",
                     "line_width_m", "lifetime_s", "replan_lifetime_s", "rate_hz"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)}")
        if not self.frame_id:
            raise ValueError("frame_id must not be empty")


def status_name(state) -> str:
    """The name of ``state.status`` from the message class's constants (e.g. ``MOVING``)."""
    for name in dir(type(state)):
        if name.isupper() and getattr(type(state), name) == state.status:
            return name
    return f"status {state.status}"


def priority_colour(weight: float, max_weight: float, alpha: float = 1.0) -> ColorRGBA:
    """Blue for the lowest priority (weight 0) to red for the highest (``max_weight``).

    Args:
        weight: the robot's weight, its remaining path length [m].
        max_weight: the largest weight in the fleet [m].
        alpha: opacity in [0, 1].
    """
    share = min(max(weight / max_weight, 0.0), 1.0) if max_weight > 0.0 else 0.0
    return ColorRGBA(r=share, g=0.25 * (1.0 - abs(2.0 * share - 1.0)), b=1.0 - share, a=alpha)


def _marker(cfg: VizConfig, ns: str, index: int, kind: int, stamp: rospy.Time,
            colour: ColorRGBA, lifetime_s: Optional[float] = None) -> Marker:
    """A Marker with the fields every kind shares filled in."""
    marker = Marker(ns=ns, id=index, type=kind, action=Marker.ADD, color=colour)
    marker.header.frame_id = cfg.frame_id
    marker.header.stamp = stamp
    marker.pose.orientation.w = 1.0
    marker.lifetime = rospy.Duration(cfg.lifetime_s if lifetime_s is None else lifetime_s)
    marker.frame_locked = False
    return marker


def body_marker(cfg: VizConfig, index: int, state, radius: float, colour: ColorRGBA,
                stamp: rospy.Time) -> Marker:
    """The robot's disc of ``radius`` [m] as an upright cylinder at ``state.pose``."""
    marker = _marker(cfg, "body", index, Marker.CYLINDER, stamp, colour)
    marker.pose.position = Point(x=state.pose.x, y=state.pose.y, z=cfg.body_height_m / 2.0)
    marker.pose.orientation.z = math.sin(state.pose.theta / 2.0)
    marker.pose.orientation.w = math.cos(state.pose.theta / 2.0)
    marker.scale.x = marker.scale.y = 2.0 * radius
    marker.scale.z = cfg.body_height_m
    return marker


def circle_points(x: float, y: float, radius: float, z: float = 0.0,
                  segments: int = CIRCLE_SEGMENTS) -> List[Point]:
    """A closed polygon of ``segments`` sides around (x, y) at height z [m]."""
    return [Point(x=x + radius * math.cos(2.0 * math.pi * k / segments),
                  y=y + radius * math.sin(2.0 * math.pi * k / segments), z=z)
            for k in range(segments + 1)]


def comm_marker(cfg: VizConfig, index: int, state, colour: ColorRGBA, stamp: rospy.Time) -> Marker:
    """The communication circle of radius R around the robot, on the floor."""
    marker = _marker(cfg, "comm", index, Marker.LINE_STRIP, stamp,
                     ColorRGBA(r=colour.r, g=colour.g, b=colour.b, a=0.5))
    marker.scale.x = cfg.line_width_m / 2.0
    marker.points = circle_points(state.pose.x, state.pose.y, cfg.comm_radius_m, z=0.01)
    return marker


def path_marker(cfg: VizConfig, index: int, path, colour: ColorRGBA, stamp: rospy.Time) -> Marker:
    """A nav_msgs/Path as a thin line on the floor, in a lighter shade of the robot's colour."""
    marker = _marker(cfg, "path", index, Marker.LINE_STRIP, stamp,
                     ColorRGBA(r=0.5 + 0.5 * colour.r, g=0.5 + 0.5 * colour.g, b=0.5 + 0.5 * colour.b,
                               a=0.8))
    marker.scale.x = cfg.line_width_m / 2.0
    marker.points = [Point(x=p.pose.position.x, y=p.pose.position.y, z=0.005) for p in path.poses]
    return marker


def trajectory_marker(cfg: VizConfig, index: int, traj, colour: ColorRGBA,
                      stamp: rospy.Time) -> Marker:
    """A LocalTrajectory's planned positions as a line on the floor."""
    marker = _marker(cfg, "traj", index, Marker.LINE_STRIP, stamp, colour)
    marker.scale.x = cfg.line_width_m
    marker.points = [Point(x=p.x, y=p.y, z=0.02) for p in traj.points]
    return marker


def oblique_cylinder(p0: Tuple[float, float, float], p1: Tuple[float, float, float],
                     radius: float, segments: int = CIRCLE_SEGMENTS) -> List[Point]:
    """Triangles of the mantle of the oblique cylinder between two space-time points.

    The cylinder's horizontal cross-sections are discs of ``radius`` centred on
    the segment p0 -> p1 (x [m], y [m], height [m]), which is the set a disc
    moving uniformly from p0 to p1 sweeps (the paper's Fig. 2c), not a tilted
    right cylinder.
    """
    bottom = circle_points(p0[0], p0[1], radius, p0[2], segments)
    top = circle_points(p1[0], p1[1], radius, p1[2], segments)
    triangles: List[Point] = []
    for k in range(segments):
        triangles += [bottom[k], bottom[k + 1], top[k + 1], bottom[k], top[k + 1], top[k]]
    return triangles


def spacetime_marker(cfg: VizConfig, index: int, traj, colour: ColorRGBA,
                     stamp: rospy.Time) -> Marker:
    """The oblique cylinders of a LocalTrajectory, planned time drawn as height.

    Height = ``points[i].t`` x ``time_scale_m_per_s``, so a waiting robot is an
    upright column and a fast one a steeply leaning tube.
    """
    marker = _marker(cfg, "spacetime", index, Marker.TRIANGLE_LIST, stamp,
                     ColorRGBA(r=colour.r, g=colour.g, b=colour.b, a=0.35))
    marker.scale.x = marker.scale.y = marker.scale.z = 1.0
    radius = traj.radius if traj.radius > 0.0 else cfg.robot_radius_m
    scale = cfg.time_scale_m_per_s
    points = [(p.x, p.y, max(p.t, 0.0) * scale) for p in traj.points]
    for p0, p1 in zip(points[:-1], points[1:]):
        marker.points += oblique_cylinder(p0, p1, radius)
    return marker


def label_marker(cfg: VizConfig, index: int, state, stamp: rospy.Time) -> Marker:
    """The robot's id, weight [m] and state (and why, when it says) above its body."""
    marker = _marker(cfg, "label", index, Marker.TEXT_VIEW_FACING, stamp,
                     ColorRGBA(r=1.0, g=1.0, b=1.0, a=1.0))
    marker.pose.position = Point(x=state.pose.x, y=state.pose.y, z=cfg.body_height_m + 0.4)
    marker.scale.z = 0.3
    text = f"{state.robot_id} {state.weight:.1f} m {status_name(state)}"
    if state.replan:
        text += " REPLAN"
    marker.text = f"{text}\n{state.message}" if state.message else text
    return marker


def replan_marker(cfg: VizConfig, index: int, serial: int, x: float, y: float, text: str,
                  stamp: rospy.Time) -> Marker:
    """An orange ring and text at (x, y) [m] marking a replan event; lives ``replan_lifetime_s``."""
    marker = _marker(cfg, "replan", index * 1000 + serial % 1000, Marker.TEXT_VIEW_FACING, stamp,
                     ColorRGBA(r=1.0, g=0.55, b=0.0, a=1.0), cfg.replan_lifetime_s)
    marker.pose.position = Point(x=x, y=y, z=cfg.body_height_m + 0.9)
    marker.scale.z = 0.35
    marker.text = text
    return marker


@dataclass
class RobotView:
    """The latest messages of one robot, and its replan bookkeeping."""

    index: int
    state: object = None
    path: object = None
    trajectory: object = None
    revision: Optional[int] = None
    replan_flag: bool = False
    events: List[Marker] = field(default_factory=list)
    serial: int = 0


class FleetView:
    """Keeps each robot's latest state, path and trajectory; builds the fleet's MarkerArray.

    Args:
        cfg: the drawing configuration.
        robot_ids: the fleet's robot ids (their order fixes the marker ids).
    """

    def __init__(self, cfg: VizConfig, robot_ids: Sequence[str]) -> None:
        if len(set(robot_ids)) != len(robot_ids):
            raise ValueError(f"duplicate robot ids in {list(robot_ids)}")
        self.cfg = cfg
        self.robots: Dict[str, RobotView] = {rid: RobotView(i) for i, rid in enumerate(robot_ids)}

    def _view(self, robot_id: str) -> RobotView:
        try:
            return self.robots[robot_id]
        except KeyError:
            raise ValueError(f"robot {robot_id!r} is not in the fleet "
                             f"({', '.join(self.robots)})") from None

    def update_state(self, robot_id: str, state) -> None:
        """Store a RobotState; a rising replan flag is a replan event."""
        view = self._view(robot_id)
        if state.replan and not view.replan_flag:
            self._event(view, state.pose.x, state.pose.y, f"{robot_id}: replan requested")
        view.replan_flag = bool(state.replan)
        view.state = state

    def update_path(self, robot_id: str, weighted_path) -> None:
        """Store a WeightedPath; a new revision produced by a replan is a replan event."""
        view = self._view(robot_id)
        new = view.revision is not None and weighted_path.revision != view.revision
        if new and weighted_path.replanned and weighted_path.path.poses:
            start = weighted_path.path.poses[0].pose.position
            self._event(view, start.x, start.y,
                        f"{robot_id}: new path (revision {weighted_path.revision})")
        view.revision = weighted_path.revision
        view.path = weighted_path.path

    def update_trajectory(self, robot_id: str, trajectory) -> None:
        """Store a LocalTrajectory."""
        self._view(robot_id).trajectory = trajectory

    def _event(self, view: RobotView, x: float, y: float, text: str) -> None:
        view.serial += 1
        view.events.append(replan_marker(self.cfg, view.index, view.serial, x, y, text,
                                         rospy.Time(0)))

    def markers(self, stamp: rospy.Time) -> MarkerArray:
        """Every robot's markers at ``stamp``; replan events are sent once each."""
        weights = [v.state.weight for v in self.robots.values() if v.state is not None]
        max_weight = max(weights) if weights else 0.0
        out = MarkerArray()
        for view in self.robots.values():
            out.markers += self._robot_markers(view, max_weight, stamp)
        return out

    def _robot_markers(self, view: RobotView, max_weight: float, stamp: rospy.Time) -> List[Marker]:
        cfg, markers = self.cfg, []
        weight = view.state.weight if view.state is not None else 0.0
        colour = priority_colour(weight, max_weight)
        radius = cfg.robot_radius_m
        if view.trajectory is not None:
            radius = view.trajectory.radius if view.trajectory.radius > 0.0 else radius
            markers += [trajectory_marker(cfg, view.index, view.trajectory, colour, stamp),
                        spacetime_marker(cfg, view.index, view.trajectory, colour, stamp)]
        if view.path is not None:
            markers.append(path_marker(cfg, view.index, view.path, colour, stamp))
        if view.state is not None:
            markers += [body_marker(cfg, view.index, view.state, radius, colour, stamp),
                        comm_marker(cfg, view.index, view.state, colour, stamp),
                        label_marker(cfg, view.index, view.state, stamp)]
        for event in view.events:
            event.header.stamp = stamp
        markers += view.events
        view.events = []
        return markers
