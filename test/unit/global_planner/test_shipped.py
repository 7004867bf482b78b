"""The shipped scenarios: every robot planned, every path safe (checked point by point)."""
from __future__ import annotations

import numpy as np
import pytest

from ommp_ros1.global_planner import AgsConfig, GlobalPath, GlobalPlanner, GlobalPlannerConfig
from ommp_ros1.scenario import load_named

from .conftest import disc_clear


@pytest.mark.parametrize("name", ["warehouse", "random", "queuing", "replan"])
def test_every_shipped_robot_gets_a_safe_path(name):
    scenario = load_named(name)
    planner = GlobalPlanner(scenario.map, GlobalPlannerConfig(robot_radius_m=scenario.robot_radius))
    results = planner.plan_fleet(scenario.robots)
    assert all(isinstance(p, GlobalPath) for p in results.values()), results
    for robot in scenario.robots:
        path = results[robot.id]
        assert np.allclose(path.xy[0], robot.start[:2]) and np.allclose(path.xy[-1], robot.goal[:2])
        assert disc_clear(scenario.map, path.xy, scenario.robot_radius) >= scenario.robot_radius


def test_fit_converges_where_repeated_fit_points_once_stalled():
    """warehouse_64 robots r13 and r34 with a 1.05 heuristic once ended in FitError."""
    scenario = load_named("warehouse_64")
    planner = GlobalPlanner(scenario.map, GlobalPlannerConfig(ags=AgsConfig(heuristic_weight=1.05)))
    for robot in scenario.robots:
        if robot.id in ("r13", "r34"):
            path = planner.plan(robot.id, robot.start, robot.goal)
            assert disc_clear(scenario.map, path.xy, 0.35) >= 0.35
