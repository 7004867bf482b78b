"""barrier.hard_within_reach: a neighbour beyond R_l that can meet this robot inside the horizon is hard."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from ommp_ros1.local_planner import LocalPlanner
from ommp_ros1.local_planner.priority import TrajectoryObstacle
from ommp_ros1.local_planner.reference import ReferencePath


def _straight(rid: str, x0: float, vx: float) -> TrajectoryObstacle:
    times = 0.1 * np.arange(16)
    xy = np.column_stack([x0 + vx * times, np.zeros_like(times)])
    return TrajectoryObstacle(rid, times, xy, 0.35, 30.0)


def _hard_flags(config, on: bool, obstacles) -> list:
    cfg = replace(config, barrier=replace(config.barrier, hard_within_reach=on))
    planner = LocalPlanner(cfg, None, "r0")
    state = np.array([0.0, 0.0, 2.0, 2.0, 0.0])
    reference = ReferencePath.from_arrays([[0.0, 0.0], [30.0, 0.0]])
    data, _, _ = planner._input(0.0, state, reference, list(obstacles), 0.0)
    return [bool(h) for h in data.hard[: len(obstacles)]]


@pytest.mark.parametrize("on, expected", [(True, [True, False]), (False, [False, False])])
def test_only_a_neighbour_that_can_reach_the_robot_in_the_horizon_is_hard(config, on, expected):
    """6.5 m ahead, beyond R_l (5 m): one drives at the robot at 2 m/s (they can meet: 6.5 m <
    2 x 2 m/s x 1.5 s + d0), one drives away; off, both are only penalised (the paper's rule)."""
    assert config.barrier.hard_radius_m < 6.5
    head_on, leaving = _straight("r1", 6.5, -2.0), _straight("r2", 6.5, 2.0)
    assert _hard_flags(config, on, [head_on, leaving]) == expected


def test_within_r_l_a_neighbour_is_hard_either_way(config):
    assert _hard_flags(config, False, [_straight("r1", 4.0, 2.0)]) == [True]
