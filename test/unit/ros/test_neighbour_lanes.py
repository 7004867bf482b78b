"""local_planner_node._lane_of: a neighbour's path as the line it tracks, made once per path and map."""
from __future__ import annotations

from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest

from ommp_ros1.local_planner import LocalPlanner, LocalPlannerConfig


@pytest.fixture(scope="module")
def node_class(msgs):
    from ommp_ros1.ros.local_planner_node import LocalPlannerNode
    return LocalPlannerNode


def _node(offset_m: float, path) -> SimpleNamespace:
    config = LocalPlannerConfig()
    config = replace(config, lanes=replace(config.lanes, offset_m=offset_m))
    return SimpleNamespace(robot_id="r0", planner=LocalPlanner(config, None, "r0"), paths={"r1": path},
                           lane_paths={})


def test_the_trigger_compares_the_line_a_neighbour_tracks(node_class):
    xy = np.column_stack([np.linspace(0.0, 10.0, 101), np.zeros(101)])
    path = (xy, 10.0 - xy[:, 0])
    node = _node(0.4, path)
    line, weights = node_class._lane_of(node, "r1")
    assert np.allclose(line[40:60, 1], -0.4) and weights is path[1]
    assert node_class._lane_of(node, "r1")[0] is line  # once per path
    node.planner = LocalPlanner(node.planner.config, None, "r0")  # a new map: made again
    assert node_class._lane_of(node, "r1")[0] is not line


def test_without_lanes_the_path_is_the_line(node_class):
    xy = np.column_stack([np.linspace(0.0, 10.0, 101), np.zeros(101)])
    node = _node(0.0, (xy, 10.0 - xy[:, 0]))
    assert np.array_equal(node_class._lane_of(node, "r1")[0], xy)


def test_a_path_with_a_non_finite_point_is_kept_as_it_came(node_class, monkeypatch):
    import ommp_ros1.ros.local_planner_node as module
    monkeypatch.setattr(module.rospy, "logwarn_throttle", lambda *a: None)
    xy = np.column_stack([np.linspace(0.0, 10.0, 11), np.zeros(11)])
    xy[3, 0] = np.nan
    node = _node(0.4, (xy, np.arange(11.0)))
    assert node_class._lane_of(node, "r1")[0] is xy
