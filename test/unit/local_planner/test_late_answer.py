"""A converged answer that comes after the time limit: not driven in its own period, but the
next period drives it if the robot has not moved since and it is still clear, and otherwise
warm-starts the next solve from it.

Over ROS on a loaded machine (8 robots on 2 cores) robots at rest were warm-started
from braking after every late answer, needed ~3x the iterations, were late again
and stood for good while the rest of the fleet moved.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from ommp_ros1.local_planner.plan import SOLVED
from ommp_ros1.local_planner.planner import LocalPlanner
from ommp_ros1.local_planner.priority import TrajectoryObstacle
from ommp_ros1.local_planner.reference import ReferencePath

PATH = ReferencePath.from_arrays([[0, 0], [4, 0], [8, 3]])
AT_REST = np.array([0.0, 0.0, 0.0, 0.0, 0.0])


@pytest.fixture
def always_late(config):
    """Every answer late (and, for these tests, no overload cap: see test_overload.py)."""
    return replace(config, horizon=replace(config.horizon, solve_time_limit_s=1e-7),
                   overload=replace(config.overload, speed_mps=0.0))


def late_then(config, state, reference=PATH, neighbours=()):
    """The plans of a robot at rest whose first answer came late, and of its next period."""
    planner = LocalPlanner(config, robot_id="r5")
    first = planner.step(0.0, AT_REST, PATH)
    return first, planner.step(0.05, state, reference, list(neighbours))


def test_a_late_answer_is_driven_in_the_next_period_if_the_robot_is_still_there(always_late):
    first, second = late_then(always_late, AT_REST)
    assert first.status != SOLVED and "solve late" in first.reason
    assert np.allclose(first.states[:, 2:4], 0.0)  # it braked: at rest it stays at rest
    assert second.status == SOLVED and second.reason == "late answer, still clear"
    assert second.times[0] == pytest.approx(0.05)  # started now, not when it was asked
    assert second.states[-1, 0] > 1.0  # the answer drives off along the path


def test_a_late_answer_is_not_driven_if_a_neighbour_now_stands_in_its_way(always_late):
    _, free = late_then(always_late, AT_REST)
    where = free.states[6, :2]  # a robot that arrived since, on the answer's course
    blocker = TrajectoryObstacle("r2", np.array([0.0, 2.0]), np.array([where, where]), 0.3, None)
    _, second = late_then(always_late, AT_REST, neighbours=[blocker])
    assert second.reason != "late answer, still clear" and second.status != SOLVED


def test_a_late_answer_is_not_driven_for_a_new_path(always_late):
    _, second = late_then(always_late, AT_REST, reference=ReferencePath.from_arrays([[0, 0], [0, 6]]))
    assert second.status != SOLVED and "solve late" in second.reason


def test_a_robot_that_moved_meanwhile_solves_again_from_the_late_answer(always_late):
    moved = AT_REST + [0.1, 0.0, 0.0, 0.0, 0.0]
    first, second = late_then(always_late, moved)
    assert second.status != SOLVED and "solve late" in second.reason
    planner = LocalPlanner(always_late, robot_id="r5")  # the same period from a cold (braking) start
    cold = planner.step(0.05, moved, PATH)
    assert second.extra["iterations"] < cold.extra["iterations"]


def test_an_answer_on_time_is_driven_and_no_late_answer_is_kept(config):
    planner = LocalPlanner(config, robot_id="r5")
    plan = planner.step(0.0, AT_REST, PATH)
    assert plan.status == SOLVED and plan.reason == "" and planner.timing.late is None
