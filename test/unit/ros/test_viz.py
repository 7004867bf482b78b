"""Fleet markers built from messages (rospy's message classes, no master)."""
from __future__ import annotations

import math

import pytest

rospy = pytest.importorskip("rospy")

from geometry_msgs.msg import PoseStamped  # noqa: E402
from visualization_msgs.msg import Marker  # noqa: E402

from ommp_ros1.config import from_dict  # noqa: E402
from ommp_ros1.errors import ConfigError  # noqa: E402
from ommp_ros1.ros import viz  # noqa: E402




def _state(msgs, rid, x, y, weight, status=None, replan=False, message=""):
    state = msgs.RobotState(robot_id=rid, weight=weight, replan=replan, message=message)
    state.pose.x, state.pose.y, state.pose.theta = x, y, 0.5
    state.status = msgs.RobotState.MOVING if status is None else status
    return state


def _trajectory(msgs, rid, points, radius=0.35):
    traj = msgs.LocalTrajectory(robot_id=rid, radius=radius)
    traj.points = [msgs.TrajectoryPoint(t=t, x=x, y=y) for t, x, y in points]
    return traj


def _weighted_path(msgs, rid, xy, revision, replanned=False):
    wp = msgs.WeightedPath(robot_id=rid, revision=revision, replanned=replanned)
    for x, y in xy:
        pose = PoseStamped()
        pose.pose.position.x, pose.pose.position.y = x, y
        wp.path.poses.append(pose)
    return wp


def _by_ns(array):
    out = {}
    for marker in array.markers:
        out.setdefault(marker.ns, []).append(marker)
    return out


def test_priority_colour_runs_from_blue_to_red():
    low, high = viz.priority_colour(0.0, 10.0), viz.priority_colour(10.0, 10.0)
    assert (low.r, low.b) == (0.0, 1.0) and (high.r, high.b) == (1.0, 0.0)
    mid = viz.priority_colour(5.0, 10.0)
    assert 0.0 < mid.r < 1.0 and 0.0 < mid.b < 1.0
    assert viz.priority_colour(3.0, 0.0).b == 1.0  # an all-zero fleet is not a division by zero
    assert viz.priority_colour(20.0, 10.0).r == 1.0  # clamped


def test_body_is_a_cylinder_of_the_trajectory_radius_coloured_by_weight(msgs):
    view = viz.FleetView(viz.VizConfig(), ["r0", "r1"])
    view.update_state("r0", _state(msgs, "r0", 1.0, 2.0, weight=10.0))
    view.update_state("r1", _state(msgs, "r1", 5.0, 2.0, weight=2.0))
    view.update_trajectory("r1", _trajectory(msgs, "r1", [(0.0, 5.0, 2.0), (0.5, 5.5, 2.0)], 0.4))
    bodies = {m.id: m for m in _by_ns(view.markers(rospy.Time(3)))["body"]}
    assert bodies[0].type == Marker.CYLINDER and bodies[0].header.frame_id == "map"
    assert (bodies[0].pose.position.x, bodies[0].pose.position.y) == (1.0, 2.0)
    assert bodies[0].scale.x == pytest.approx(0.7)  # default radius 0.35 before any trajectory
    assert bodies[1].scale.x == pytest.approx(0.8)  # the radius the trajectory carries
    assert bodies[0].color.r > bodies[1].color.r  # the higher weight is redder
    assert math.isclose(2.0 * math.atan2(bodies[0].pose.orientation.z, bodies[0].pose.orientation.w), 0.5)


def test_comm_circle_has_radius_r_around_the_robot(msgs):
    view = viz.FleetView(viz.VizConfig(comm_radius_m=2.5), ["r0"])
    view.update_state("r0", _state(msgs, "r0", 1.0, -1.0, 3.0))
    circle = _by_ns(view.markers(rospy.Time(0)))["comm"][0]
    assert circle.type == Marker.LINE_STRIP
    distances = [math.hypot(p.x - 1.0, p.y + 1.0) for p in circle.points]
    assert distances == pytest.approx([2.5] * len(distances))
    assert (circle.points[0].x, circle.points[0].y) == pytest.approx((circle.points[-1].x,
                                                                      circle.points[-1].y))


def test_oblique_cylinder_cross_sections_are_discs_on_the_segment():
    radius = 0.35
    triangles = viz.oblique_cylinder((0.0, 0.0, 0.0), (2.0, 1.0, 1.0), radius, segments=16)
    assert len(triangles) == 16 * 6
    for p in triangles:
        # the axis point at the vertex's height: a horizontal (not tilted) disc around it
        cx, cy = 2.0 * p.z, 1.0 * p.z
        assert math.hypot(p.x - cx, p.y - cy) == pytest.approx(radius)
        assert p.z in (0.0, 1.0)


def test_spacetime_height_is_planned_time_times_the_scale(msgs):
    cfg = viz.VizConfig(time_scale_m_per_s=2.0)
    view = viz.FleetView(cfg, ["r0"])
    view.update_trajectory("r0", _trajectory(msgs, "r0", [(0.0, 0.0, 0.0), (0.5, 1.0, 0.0),
                                                          (1.0, 2.0, 0.0)]))
    marker = _by_ns(view.markers(rospy.Time(0)))["spacetime"][0]
    assert marker.type == Marker.TRIANGLE_LIST
    assert len(marker.points) == 2 * viz.CIRCLE_SEGMENTS * 6  # two segments
    assert max(p.z for p in marker.points) == pytest.approx(2.0)  # 1 s x 2 m/s
    assert min(p.z for p in marker.points) == 0.0
    floor = _by_ns(view.markers(rospy.Time(0)))["traj"][0]
    assert [(p.x, p.y) for p in floor.points] == [(0.0, 0.0), (1.0, 0.0), (2.0, 0.0)]


def test_label_says_id_weight_state_and_why(msgs):
    view = viz.FleetView(viz.VizConfig(), ["r7"])
    view.update_state("r7", _state(msgs, "r7", 0.0, 0.0, 12.34, status=msgs.RobotState.STOPPED,
                                   message="odometry stale"))
    label = _by_ns(view.markers(rospy.Time(0)))["label"][0]
    assert label.type == Marker.TEXT_VIEW_FACING
    assert label.text == "r7 12.3 m STOPPED\nodometry stale"


def test_global_path_is_drawn_from_the_weighted_path(msgs):
    view = viz.FleetView(viz.VizConfig(), ["r0"])
    view.update_path("r0", _weighted_path(msgs, "r0", [(0.0, 0.0), (1.0, 0.5), (2.0, 1.0)], 1))
    path = _by_ns(view.markers(rospy.Time(0)))["path"][0]
    assert [(p.x, p.y) for p in path.points] == [(0.0, 0.0), (1.0, 0.5), (2.0, 1.0)]


def test_replan_events_are_sent_once_with_their_own_lifetime(msgs):
    cfg = viz.VizConfig(replan_lifetime_s=4.0)
    view = viz.FleetView(cfg, ["r0", "r1"])
    view.update_path("r1", _weighted_path(msgs, "r1", [(0.0, 0.0)], 1))
    view.update_state("r1", _state(msgs, "r1", 1.0, 1.0, 5.0, replan=True))
    view.update_state("r1", _state(msgs, "r1", 1.0, 1.0, 5.0, replan=True))  # still raised: no new event
    view.update_path("r1", _weighted_path(msgs, "r1", [(3.0, 4.0)], 2, replanned=True))
    view.update_path("r1", _weighted_path(msgs, "r1", [(3.0, 4.0)], 3, replanned=False))  # a goal change
    events = _by_ns(view.markers(rospy.Time(9)))["replan"]
    assert [e.text for e in events] == ["r1: replan requested", "r1: new path (revision 2)"]
    assert len({e.id for e in events}) == 2 and all(e.lifetime.to_sec() == 4.0 for e in events)
    assert (events[1].pose.position.x, events[1].pose.position.y) == (3.0, 4.0)
    assert all(e.header.stamp == rospy.Time(9) for e in events)
    assert "replan" not in _by_ns(view.markers(rospy.Time(10)))


def test_marker_ids_are_unique_per_namespace(msgs):
    view = viz.FleetView(viz.VizConfig(), ["r0", "r1", "r2"])
    for i, rid in enumerate(["r0", "r1", "r2"]):
        view.update_state(rid, _state(msgs, rid, float(i), 0.0, float(i)))
        view.update_trajectory(rid, _trajectory(msgs, rid, [(0.0, i, 0.0), (1.0, i, 1.0)]))
    keys = [(m.ns, m.id) for m in view.markers(rospy.Time(0)).markers]
    assert len(keys) == len(set(keys)) == 3 * 5


def test_unknown_robot_and_duplicate_ids_are_errors(msgs):
    view = viz.FleetView(viz.VizConfig(), ["r0"])
    with pytest.raises(ValueError, match="robot 'r9' is not in the fleet"):
        view.update_state("r9", _state(msgs, "r9", 0.0, 0.0, 1.0))
    with pytest.raises(ValueError, match="duplicate robot ids"):
        viz.FleetView(viz.VizConfig(), ["r0", "r0"])


def test_config_rejects_unknown_keys_and_bad_values():
    assert from_dict(viz.VizConfig, {"comm_radius_m": 2.0}).comm_radius_m == 2.0
    with pytest.raises(ConfigError, match="unknown key"):
        from_dict(viz.VizConfig, {"radius": 2.0}, "fleet_viz")
    with pytest.raises(ConfigError, match="rate_hz must be > 0"):
        from_dict(viz.VizConfig, {"rate_hz": 0.0}, "fleet_viz")
