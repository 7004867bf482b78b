"""Fleet safety beyond the paper's priority rule: robots off a solved plan, fallbacks that would hit.

The paper lets a robot ignore lower-priority neighbours; a neighbour that is not
on a solved plan (failed solve, braking, stopped) cannot get out of the way, so
it outranks everyone. And a fallback (the rest of a stale plan) that would come
closer than d0 to an obstacle is replaced by braking at once.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from ommp_ros1.local_planner.cylinders import segment_distance
from ommp_ros1.local_planner.plan import BRAKING, FALLBACK, SOLVED
from ommp_ros1.local_planner.planner import LocalPlanner
from ommp_ros1.local_planner.priority import PriorityMemory, TrajectoryObstacle
from ommp_ros1.local_planner.reference import ReferencePath


@pytest.fixture
def config(config):
    """The defaults with the rule on (it is off by default, see barrier.off_plan_outranks)."""
    return replace(config, barrier=replace(config.barrier, off_plan_outranks=True))


def d0(config):
    return 2 * config.model.robot_radius_m + config.barrier.margin_m


def closest(plan, xy):
    """Smallest distance [m] between the plan (between matching points too) and a still point."""
    rel = plan.states[:, :2] - np.asarray(xy)
    return float(np.min(segment_distance(rel[:-1], rel[1:])))


def still(rid, xy, weight, committed):
    """A lower-priority neighbour standing at ``xy`` over the horizon."""
    return TrajectoryObstacle(rid, np.array([0.0, 1.5]), np.array([xy, xy], dtype=float), 0.3, weight,
                              committed=committed)


def test_a_lower_neighbour_off_a_solved_plan_is_avoided(config):
    path = ReferencePath.from_arrays([[0, 0], [12, 0]])  # weight 12 m
    state = np.array([0, 0, 1.0, 1.0, 0])
    plans = {}
    for committed in (True, False):
        planner = LocalPlanner(config, robot_id="high")
        plans[committed] = planner.step(0.0, state, path, [still("low", [2.5, 0.0], 1.0, committed)])
    assert closest(plans[True], [2.5, 0.0]) < d0(config)  # the paper's rule: a solved lower robot is ignored
    # Solved (or, if the solve ran late on a loaded machine, braking): either way clear of it.
    assert closest(plans[False], [2.5, 0.0]) >= d0(config) - 1e-3


def test_default_neighbour_is_committed():
    o = TrajectoryObstacle("r1", np.array([0.0]), np.zeros((1, 2)), 0.3, 2.0)
    assert o.committed


def _failing_after_a_solve(config, monkeypatch):
    """A planner at 2 m/s eastwards with a solved plan, whose next solves all fail."""
    planner = LocalPlanner(config, robot_id="low")
    path = ReferencePath.from_arrays([[0, 0], [20, 0]])
    first = planner.step(0.0, np.array([0, 0, 2.0, 2.0, 0]), path)
    assert first.status == SOLVED and first.states[-1, 0] > 2.0
    monkeypatch.setattr(planner, "_violation", lambda data, result: 1.0)  # every solution rejected
    return planner, path, np.concatenate([first.states[1, :2], first.states[1, 2:]])


def test_a_fallback_that_would_hit_an_obstacle_brakes(config, monkeypatch):
    planner, path, state = _failing_after_a_solve(config, monkeypatch)
    times = np.array([0.0, 3.0])
    head_on = TrajectoryObstacle("high", times, np.array([[4.5, 0.0], [-1.5, 0.0]]), 0.3, 30.0)
    plan = planner.step(0.1, state, path, [head_on])
    assert plan.status == BRAKING and "braking" in plan.reason
    assert np.all(plan.states[-1, 2:4] == 0)


def test_a_clear_fallback_is_kept(config, monkeypatch):
    planner, path, state = _failing_after_a_solve(config, monkeypatch)
    far = TrajectoryObstacle("high", np.array([0.0, 3.0]), np.array([[4.5, 3.0], [-1.5, 3.0]]), 0.3, 30.0)
    plan = planner.step(0.1, state, path, [far])
    assert plan.status == FALLBACK


def test_off_plan_outranks_for_the_hold_after_it_was_last_seen():
    memory = PriorityMemory("high", 1.0, off_plan_hold_s=1.5)
    assert not memory.off_plan("low", True, 0.0)  # never seen off its plan
    assert memory.off_plan("low", False, 1.0)
    assert memory.off_plan("low", True, 2.5)  # solved again, but within the hold
    assert not memory.off_plan("low", True, 2.6)
    memory.off_plan("low", False, 3.0)
    memory.forget("low")
    assert not memory.off_plan("low", True, 3.1)
