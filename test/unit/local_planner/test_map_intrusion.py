"""The fallback candidates are scored by how deep they reach into the map's obstacles too.

A robot evading a robot met head-on braked straight on into a shelf: the tail and
braking plans were compared by their intrusion into other robots' d0 only.
"""
from __future__ import annotations

import numpy as np
import pytest

from ommp_ros1.gridmap import GridMap
from ommp_ros1.local_planner.controller import braking_plan, plan_from_speeds
from ommp_ros1.local_planner.plan import BRAKING, FALLBACK, SOLVED
from ommp_ros1.local_planner.planner import LocalPlanner
from ommp_ros1.local_planner.static import StaticObstacles


@pytest.fixture
def walled():
    """10 m x 6 m at 0.1 m, a wall x >= 6 m."""
    data = np.zeros((60, 100), dtype=np.int8)
    data[:, 60:] = 100
    return GridMap(data, 0.1)


def test_depth_is_how_far_the_disc_reaches_past_a_straight_wall(config, walled):
    static = StaticObstacles(walled, config)
    r = config.model.robot_radius_m
    beside = np.array([[6.0 - r - 0.2, 0.0], [6.0 - r + 0.1, 0.0], [6.0 - r + 0.25, 0.0]])
    level = beside + [0.0, 3.05]  # level with a row of cell centres: exact
    assert static.depth(level) == pytest.approx([0.0, 0.1, 0.25], abs=1e-9)
    between = beside + [0.0, 3.0]  # between two rows: measured to centres, a little shallow
    assert static.depth(between) == pytest.approx([0.0, 0.1, 0.25], abs=0.015)


@pytest.mark.parametrize("previous_speed, chosen", [(1.5, BRAKING), (0.0, FALLBACK)])
def test_a_tail_that_drives_into_a_wall_loses_to_braking_short_of_it(config, walled, previous_speed, chosen):
    planner = LocalPlanner(config, walled, robot_id="r0")
    state = np.array([4.6, 3.0, 1.5, 1.5, 0.0])  # 1.05 m short of the wall at 1.5 m/s: braking stops in 0.75 m
    times = 0.1 * np.arange(config.horizon.matching_points + 1)
    speeds = np.full((len(times), 2), previous_speed)  # the stale plan went on at this speed
    planner.last_solved = plan_from_speeds(times, state, speeds, config, SOLVED)
    plan = planner._least_intrusive(0.0, state, None, [], None, times, "solve late")
    assert plan.status == chosen
    if chosen == BRAKING:
        assert "the tail would intrude" in plan.reason
        assert np.max(StaticObstacles(walled, config).depth(plan.states[:, :2])) == 0.0
        assert np.allclose(plan.states, braking_plan(0.0, state, config).states)
