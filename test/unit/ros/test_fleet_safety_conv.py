"""Neighbours off a solved plan over ROS: what a local planner makes of their state (no master)."""
from __future__ import annotations

import importlib
import math

import numpy as np
import pytest

from ommp_ros1.errors import OmmpError

rospy = pytest.importorskip("rospy")





@pytest.fixture(scope="module")
def conv(msgs):
    return importlib.import_module("ommp_ros1.ros.local_planner_conv")


def trajectory(msgs, t0=10.0):
    """r1 driving east from (0, 0) at 1 m/s over 1.5 s, stamped ``t0``."""
    traj = msgs.LocalTrajectory(robot_id="r1", weight=3.0, radius=0.35)
    traj.header.stamp = rospy.Time.from_sec(t0)
    traj.points = [msgs.TrajectoryPoint(t=t, x=t, y=0.0) for t in (0.0, 0.5, 1.0, 1.5)]
    return traj


def state(msgs, status, stamp, x=0.1, y=0.0):
    msg = msgs.RobotState(robot_id="r1", status=status)
    msg.header.stamp = rospy.Time.from_sec(stamp)
    msg.pose.x, msg.pose.y = x, y
    return msg


def test_a_neighbour_without_state_or_moving_is_committed(msgs, conv):
    assert conv.neighbour_obstacle(trajectory(msgs), None, None, 10.05, 0.5).committed
    moving = (10.0, state(msgs, msgs.RobotState.MOVING, 10.0))
    waiting = (10.0, state(msgs, msgs.RobotState.WAITING, 10.0))
    assert conv.neighbour_obstacle(trajectory(msgs), None, moving, 10.05, 0.5).committed
    assert conv.neighbour_obstacle(trajectory(msgs), None, waiting, 10.05, 0.5).committed


@pytest.mark.parametrize("status", ["STOPPED", "FAILED"])
def test_a_stopped_neighbour_outranks_on_its_trajectory(msgs, conv, status):
    st = (10.0, state(msgs, getattr(msgs.RobotState, status), 10.0))
    ob = conv.neighbour_obstacle(trajectory(msgs), None, st, 10.05, 0.5)
    assert not ob.committed and ob.weight == 3.0
    np.testing.assert_allclose(ob.xy[-1], [1.5, 0.0])


def test_a_neighbour_with_a_stale_state_is_not_committed(msgs, conv):
    st = (10.0, state(msgs, msgs.RobotState.MOVING, 10.0))
    assert not conv.neighbour_obstacle(trajectory(msgs), None, st, 10.6, 0.5).committed


def test_a_neighbour_that_stopped_publishing_trajectories_is_still_at_its_state(msgs, conv):
    st = (11.0, state(msgs, msgs.RobotState.STOPPED, 11.0, x=0.8, y=0.2))  # 1 s after its last trajectory
    ob = conv.neighbour_obstacle(trajectory(msgs), None, st, 11.05, 0.5)
    assert not ob.committed
    np.testing.assert_allclose(ob.xy, [[0.8, 0.2], [0.8, 0.2]])
    assert ob.times[0] == pytest.approx(11.05)


def test_a_neighbour_with_a_state_but_no_trajectory_is_a_still_disc_the_planner_keeps_clear_of(msgs, conv):
    """A robot whose planner still prepares the map's NLP publishes its state only: over ROS
    a neighbour drove into it at its start (the node had skipped robots without a trajectory)."""
    from ommp_ros1.local_planner import LocalPlanner, LocalPlannerConfig
    from ommp_ros1.local_planner.reference import ReferencePath
    st = state(msgs, msgs.RobotState.STOPPED, 5.0, x=2.0, y=0.0)
    st.weight = 0.0
    ob = conv.state_only_obstacle("r6", (5.0, st), 5.05, 0.3)
    assert (ob.id, ob.committed, ob.weight, ob.radius_m) == ("r6", False, 0.0, 0.3)
    np.testing.assert_allclose(ob.xy, [[2.0, 0.0], [2.0, 0.0]])
    config = LocalPlannerConfig()
    planner = LocalPlanner(config, robot_id="r4")
    plan = planner.step(5.05, np.array([0.0, 0.0, 1.0, 1.0, 0.0]), ReferencePath.from_arrays([[0, 0], [10, 0]]), [ob])
    d0 = 2 * config.model.robot_radius_m + config.barrier.margin_m
    assert np.min(np.hypot(*(plan.states[:, :2] - [2.0, 0.0]).T)) >= d0 - 1e-3


def test_odometry_composed_with_the_start_pose(msgs):
    from nav_msgs.msg import Odometry
    gp = importlib.import_module("ommp_ros1.ros.global_planner_node")
    odom = Odometry()
    odom.pose.pose.position.x, odom.pose.pose.position.y = 1.0, 0.5
    assert gp.odom_in_map(odom, (1.0, 2.0, math.pi / 2)) == pytest.approx((0.5, 3.0))


def test_a_trajectory_carries_its_first_state_for_the_guard(msgs, conv):
    traj = trajectory(msgs)
    traj.points[0].theta, traj.points[0].v_right, traj.points[0].v_left = 0.5, 1.0, 0.8
    ob = conv.trajectory_to_obstacle(traj, None)
    assert ob.state0.tolist() == [0.0, 0.0, 1.0, 0.8, 0.5]
    with pytest.raises(OmmpError, match="obstacle r1: need times"):  # the node passes only trajectories with points
        conv.trajectory_to_obstacle(msgs.LocalTrajectory(robot_id="r1"), None)


def test_a_raised_flag_asks_again_after_the_cooldown(msgs):
    """Once per path revision only, a robot whose first request was rejected never asked again."""
    node_module = importlib.import_module("ommp_ros1.ros.local_planner_node")
    node = object.__new__(node_module.LocalPlannerNode)  # the decision only, no master
    node.replan_sent, node.replan_cooldown = (3, 10.0), 2.0
    assert not node._may_ask(3, 11.0)  # same path, within the cooldown
    assert node._may_ask(3, 12.0)  # same path, the flag still up 2 s later
    assert node._may_ask(4, 10.5)  # a new path: its first request goes out at once


def test_a_neighbours_path_ahead_is_cut_from_arrays_converted_once(msgs, conv):
    from geometry_msgs.msg import PoseStamped
    path = msgs.WeightedPath(robot_id="r1", revision=3)
    for i in range(11):  # x = 0 .. 10 m, remaining length 10 .. 0 m
        pose = PoseStamped()
        pose.pose.position.x = float(i)
        path.path.poses.append(pose)
    path.weight = [10.0 - i for i in range(11)]
    arrays = conv.path_arrays(path)
    np.testing.assert_allclose(conv.path_ahead(arrays, 7.0, 3.0)[:, 0], [3.0, 4.0, 5.0, 6.0])
    np.testing.assert_allclose(conv.path_ahead(arrays, -1.0, 3.0), [[10.0, 0.0]])  # past its end: the end
    path.weight = []  # no weights: the whole path
    assert len(conv.path_ahead(conv.path_arrays(path), 7.0, 3.0)) == 11
