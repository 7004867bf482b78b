"""A converged answer that comes after the time limit is not driven, but warm-starts the next solve.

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
from ommp_ros1.local_planner.reference import ReferencePath

PATH = ReferencePath.from_arrays([[0, 0], [4, 0], [8, 3]])
AT_REST = np.array([0.0, 0.0, 0.0, 0.0, 0.3])


@pytest.fixture
def always_late(config):
    return replace(config, horizon=replace(config.horizon, solve_time_limit_s=1e-7))


def test_a_late_answer_is_not_driven_but_starts_the_next_solve(always_late):
    planner = LocalPlanner(always_late, robot_id="r5")
    first = planner.step(0.0, AT_REST, PATH)
    second = planner.step(0.05, AT_REST, PATH)  # the robot stood still: braking was driven
    for plan in (first, second):
        assert plan.status != SOLVED and "solve late" in plan.reason
        assert np.allclose(plan.states[:, 2:4], 0.0)  # at rest it stays at rest
    assert second.extra["iterations"] < 0.8 * first.extra["iterations"]


def test_without_a_late_answer_every_solve_starts_from_braking(always_late):
    """The comparison the test above relies on: cold starts take the same iterations each time."""
    planner = LocalPlanner(always_late, robot_id="r5")
    first = planner.step(0.0, AT_REST, PATH)
    planner._late = None  # what the planner did before it kept late answers
    second = planner.step(0.05, AT_REST, PATH)
    assert second.extra["iterations"] == first.extra["iterations"]


def test_an_answer_on_time_is_driven_and_no_late_answer_is_kept(config):
    planner = LocalPlanner(config, robot_id="r5")
    plan = planner.step(0.0, AT_REST, PATH)
    assert plan.status == SOLVED and planner._late is None
