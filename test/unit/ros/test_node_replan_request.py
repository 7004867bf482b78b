"""The local planner node's replan request avoids what the simulator's replans avoid (no master)."""
from __future__ import annotations

import importlib
import threading
from types import SimpleNamespace

import numpy as np
import pytest

rospy = pytest.importorskip("rospy")


@pytest.fixture
def node(msgs):
    """A LocalPlannerNode with only what ``request_replan`` reads, its publisher a list."""
    module = importlib.import_module("ommp_ros1.ros.local_planner_node")
    from ommp_ros1.local_planner import LocalPlannerConfig
    rospy.rostime.set_rostime_initialized(True)  # header stamps from the wall clock
    node = object.__new__(module.LocalPlannerNode)
    node.config, node.robot_id, node.frame_id, node.lock = LocalPlannerConfig(), "r1", "map", threading.Lock()
    node.planner = SimpleNamespace(trigger=SimpleNamespace(max_pace_mps=None))
    node.sent = []
    node.pub_replan = SimpleNamespace(publish=node.sent.append)
    return node


def _neighbour(rid, weight, x0, path=None):
    from ommp_ros1.local_planner import TrajectoryObstacle
    xy = np.column_stack([np.linspace(x0, x0 + 1.0, 4), np.full(4, 1.0)])
    return TrajectoryObstacle(rid, np.arange(4) * 0.5, xy, 0.35, weight=weight, path_xy=path)


def test_only_the_higher_neighbours_regions_are_asked_for(node):
    path = np.array([[3.0, 1.0], [4.0, 1.0]])
    higher, lower = _neighbour("r0", 20.0, 1.0, path), _neighbour("r2", 5.0, 2.0)
    node.request_replan(np.array([0.0, 0.0, 0.0, 0.0, 0.0]), 10.0, [higher, lower])
    (msg,) = node.sent
    assert list(msg.blocking_robots) == ["r0"]  # the message's field: the higher robots that block it
    avoid = np.array([[p.x, p.y] for p in msg.avoid])
    assert np.array_equal(avoid, np.concatenate([higher.xy, path]))  # its trajectory, then its path ahead
    assert msg.avoid_radius == 0.0 and msg.pose.x == 0.0 and msg.robot_id == "r1"


def test_with_no_higher_neighbour_nothing_is_avoided(node):
    node.request_replan(np.zeros(5), 10.0, [_neighbour("r2", 5.0, 2.0)])
    (msg,) = node.sent
    assert list(msg.blocking_robots) == [] and list(msg.avoid) == []
