"""standstill.standing / gets_on: which plans stand, and which second plan is taken."""
from __future__ import annotations

import numpy as np

from ommp_ros1.local_planner.plan import SOLVED, LocalPlan
from ommp_ros1.local_planner.reference import ReferencePath
from ommp_ros1.local_planner.standstill import gets_on, standing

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
