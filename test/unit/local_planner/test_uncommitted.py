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

from ommp_ros1.errors import InvalidState
from ommp_ros1.local_planner.cylinders import segment_distance
from ommp_ros1.local_planner.controller import braking_plan
from ommp_ros1.local_planner.plan import BRAKING, EVADING, FALLBACK, SOLVED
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
    assert plan.status == BRAKING and "braking instead" in plan.reason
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


def _head_on(config):
    """A higher robot 1.5 m ahead comes head-on at 2 m/s at a robot at rest: no plan keeps d0."""
    config = replace(config, horizon=replace(config.horizon, solve_time_limit_s=10.0))  # logic, not speed
    head_on = TrajectoryObstacle("high", np.array([0.0, 3.0]), np.array([[1.5, 0.0], [-4.5, 0.0]]), 0.3, 30.0)
    return config, ReferencePath.from_arrays([[0, 0], [10, 0]]), head_on


def _closest_approach(plan, obstacle):
    at = plan.times
    rel = plan.states[:, :2] - np.column_stack([np.interp(at, obstacle.times, obstacle.xy[:, 0]),
                                                np.interp(at, obstacle.times, obstacle.xy[:, 1])])
    return float(np.min(segment_distance(rel[:-1], rel[1:])))


def test_an_infeasible_barrier_gives_an_evasive_plan_that_intrudes_less_than_braking(config):
    """The relaxed NLP (smaller d0) still finds a plan that steps aside; braking would be run over."""
    config, path, head_on = _head_on(config)
    plan = LocalPlanner(config, robot_id="low").step(0.0, np.zeros(5), path, [head_on])
    assert plan.status == EVADING and "evading" in plan.reason
    braking = braking_plan(0.0, np.zeros(5), config)
    assert _closest_approach(braking, head_on) < 1e-6
    assert _closest_approach(plan, head_on) > 0.05


def test_with_the_relaxed_retry_off_the_same_robot_brakes(config):
    config, path, head_on = _head_on(replace(config, barrier=replace(config.barrier, relaxed_d0_factors=())))
    assert LocalPlanner(config, robot_id="low").step(0.0, np.zeros(5), path, [head_on]).status == BRAKING


def _lower_ahead(state0):
    """A lower-priority neighbour 2.5 m ahead on a solved plan, with its state (the guard's input)."""
    return TrajectoryObstacle("low", np.array([0.0, 1.5]), np.array([[2.5, 0.0], [2.5, 0.0]]), 0.3, 1.0,
                              state0=state0)


@pytest.mark.parametrize("guard_m, keeps_clear", [(3.5, True), (0.0, False)])
def test_the_guard_keeps_clear_of_a_near_lower_neighbours_braking(config, guard_m, keeps_clear):
    """Within the guard radius a higher robot avoids where a lower one would stop; with 0, the paper's rule."""
    config = replace(config, barrier=replace(config.barrier, guard_radius_m=guard_m),
                     horizon=replace(config.horizon, solve_time_limit_s=10.0))
    path = ReferencePath.from_arrays([[0, 0], [12, 0]])
    # The lower robot drives west towards us at 1 m/s: braking, it stops 0.33 m on.
    low = _lower_ahead(np.array([2.5, 0.0, 1.0, 1.0, np.pi]))
    plan = LocalPlanner(config, robot_id="high").step(0.0, np.array([0, 0, 1.0, 1.0, 0]), path, [low])
    stop = braking_plan(0.0, low.state0, config)
    rel = plan.states[:, :2] - stop.states[:, :2]
    assert (float(np.min(segment_distance(rel[:-1], rel[1:]))) >= d0(config) - 1e-3) == keeps_clear


def test_a_lower_neighbour_beyond_the_guard_is_ignored(config):
    path = ReferencePath.from_arrays([[0, 0], [12, 0]])
    far = TrajectoryObstacle("low", np.array([0.0, 1.5]), np.array([[4.0, 0.0], [4.0, 0.0]]), 0.3, 1.0,
                             state0=np.array([4.0, 0.0, 0.0, 0.0, 0.0]))
    planner = LocalPlanner(config, robot_id="high")
    assert planner._obstacles(0.0, np.zeros(5), 12.0, [far], []) == []
    near = replace(far, xy=np.array([[3.0, 0.0], [3.0, 0.0]]), state0=np.array([3.0, 0.0, 0.0, 0.0, 0.0]))
    assert [o.weight for o in planner._obstacles(0.0, np.zeros(5), 12.0, [near], [])] == [None]


def test_a_malformed_state0_names_the_obstacle():
    with pytest.raises(InvalidState, match="obstacle low: state0"):
        _lower_ahead(np.array([1.0, np.nan, 0.0, 0.0, 0.0]))


def test_with_a_hard_obstacle_the_slow_fallback_solver_is_skipped_for_the_relaxed_retries(config):
    """The uncompiled fallback solver took a failing step past the time limit before the evasive
    retries ran (a ROS robot met head-on then braked into a shelf); with hard obstacles the
    retries are the fallback."""
    config, path, head_on = _head_on(config)
    planner = LocalPlanner(config, robot_id="low")
    asked, solver = [], planner.solver
    planner.solver = lambda count, name: asked.append(name) or solver(count, name)
    assert planner.step(0.0, np.zeros(5), path, [head_on]).status == EVADING
    assert config.solver.fallback and config.solver.fallback not in asked
