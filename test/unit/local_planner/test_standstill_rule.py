"""standstill.standing / gets_on / waits_for: which plans stand, when they are solved again, which
second plan is taken."""
from __future__ import annotations

import numpy as np
import pytest

from ommp_ros1.local_planner import LocalPlanner
from ommp_ros1.local_planner import planner as planner_module
from ommp_ros1.local_planner.plan import SOLVED, LocalPlan
from ommp_ros1.local_planner.priority import TrajectoryObstacle
from ommp_ros1.local_planner.reference import ReferencePath
from ommp_ros1.local_planner.standstill import gets_on, standing, waits_for

REF = ReferencePath.from_arrays([[0.0, 0.0], [10.0, 0.0]])


def _plan(v1, v_end, x_end):
    """A plan from rest at x = 0: wheel speeds v1 after the first interval, v_end at the end at x_end."""
    n = 16
    v = np.concatenate([[0.0, v1], np.linspace(v1, v_end, n - 2)])
    states = np.column_stack([np.linspace(0.0, x_end, n), np.zeros(n), v, v, np.zeros(n)])
    return LocalPlan(0.1 * np.arange(n), states, np.zeros((n - 1, 2)), SOLVED)


def test_a_plan_that_moves_only_after_its_first_interval_stands():
    assert standing(_plan(0.01, 1.0, 1.1), REF, 0.0)  # claims 1.1 m, but not now
    assert not standing(_plan(0.15, 1.0, 1.1), REF, 0.0)


def test_near_the_paths_end_a_robot_may_stand():
    assert not standing(_plan(0.0, 0.0, 0.0), REF, 9.6)


def test_the_second_plan_is_taken_only_if_it_moves_now_and_gets_along_the_path():
    assert gets_on(_plan(0.15, 1.0, 1.1), REF, 0.0)
    assert not gets_on(_plan(0.01, 1.0, 1.1), REF, 0.0)
    assert not gets_on(_plan(0.15, 0.0, 0.05), REF, 0.0)


def _obs(*moves):
    """Obstacles at the 16 matching instants, each moving ``move`` metres along x over the horizon."""
    return np.stack([np.column_stack([np.linspace(3.0, 3.0 + m, 16), np.full(16, 1.0)]) for m in moves])


def test_only_a_hard_obstacle_that_moves_is_worth_waiting_for():
    """A parked robot (still) never moves out of the way; a moving hard one may; a moving one that
    is only penalised (soft) is no reason to stand either."""
    assert not waits_for(_obs(0.0), np.array([True]))
    assert waits_for(_obs(0.0, 1.5), np.array([True, True]))
    assert not waits_for(_obs(0.0, 1.5), np.array([True, False]))
    assert not waits_for(np.zeros((0, 16, 2)), np.zeros(0, dtype=bool))


@pytest.mark.parametrize("move, solved_again", [(0.0, True), (1.5, False)])
def test_a_standing_plan_beside_a_still_robot_is_solved_again_along_the_path(config, monkeypatch, move,
                                                                               solved_again):
    planner = LocalPlanner(config, None, "r0")
    calls = []
    monkeypatch.setattr(planner_module, "standing", lambda *a: True)
    monkeypatch.setattr(LocalPlanner, "_along_path", lambda self, *a: calls.append(a) or a[-1])
    times = 0.1 * np.arange(16)
    parked = TrajectoryObstacle("r1", times, _obs(move)[0], 0.3, None)
    planner.step(0.0, np.zeros(5), REF, [], [parked])
    assert bool(calls) == solved_again
