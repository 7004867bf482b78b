"""A robot squeezed in a convoy brakes (``barrier.followers_brake``, beyond the paper).

Traced in warehouse-32: r27 drove behind a braking higher robot with a higher
one at d0 behind it. Its NLP was infeasible, and braking was charged with the
robot behind, which published driving on, so r27 drove its previous plan's tail
into the robot ahead (0.20 m deep). A robot behind that drives this robot's way
can only keep its distance: it sees the braking a period later and brakes too.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from ommp_ros1.local_planner.controller import braking_plan, plan_from_speeds
from ommp_ros1.local_planner.plan import BRAKING, FALLBACK, SOLVED
from ommp_ros1.local_planner.planner import LocalPlanner
from ommp_ros1.local_planner.priority import TrajectoryObstacle
from ommp_ros1.local_planner.reference import ReferencePath

V = 1.6  # [m/s] the convoy's speed
PATH = ReferencePath.from_arrays([[0, 0], [20, 0]])
ME = np.array([0.0, 0.0, V, V, 0.0])


def neighbour(config, name, x, heading, braking, weight):
    """A fleet robot at (x, 0) driving at V along ``heading``: braking, or driving on."""
    state0 = np.array([x, 0.0, V, V, heading])
    if braking:
        plan = braking_plan(0.0, state0, config)
        return TrajectoryObstacle(name, plan.times, plan.states[:, :2], config.model.robot_radius_m,
                                  weight, committed=False, state0=state0)
    times = np.linspace(0.0, 1.5, 16)
    xy = state0[:2] + V * times[:, None] * np.array([np.cos(heading), np.sin(heading)])
    return TrajectoryObstacle(name, times, xy, config.model.robot_radius_m, weight, state0=state0)


def squeezed(config):
    """Me between a braking robot just ahead and a robot just behind that drives on, both higher."""
    gap = 2 * config.model.robot_radius_m + config.barrier.margin_m + 0.01
    ahead = neighbour(config, "ahead", gap, 0.0, braking=True, weight=50.0)
    behind = neighbour(config, "behind", -gap, 0.0, braking=False, weight=40.0)
    planner = LocalPlanner(config, robot_id="me")
    times = 0.1 * np.arange(config.horizon.matching_points + 1)
    # the previous plan's tail slows gently: it intrudes into the robot ahead less than
    # braking does into the robot behind
    speeds = np.maximum(V - 0.9 * times, 0.0)[:, None].repeat(2, axis=1)
    planner.last_solved = plan_from_speeds(times, ME, speeds, config, SOLVED)
    chosen = [ahead, behind]
    data, _, _ = planner._input(0.0, ME, PATH, chosen, 0.0)
    return planner, data, chosen, times


@pytest.mark.parametrize("rule, status", [(True, BRAKING), (False, FALLBACK)])
def test_a_squeezed_robot_brakes_rather_than_drive_its_tail_into_the_robot_ahead(config, rule, status):
    cfg = replace(config, barrier=replace(config.barrier, followers_brake=rule))
    planner, data, chosen, times = squeezed(cfg)
    plan = planner._least_intrusive(0.0, ME, data, chosen, None, times, "hard barriers infeasible")
    assert plan.status == status
    tail = planner._intrusion(planner.last_solved, data, len(chosen))
    assert tail[0] > 0  # the tail reaches into the braking robot ahead
    if status == BRAKING:
        assert "the tail would intrude" in plan.reason
        assert np.allclose(plan.states, braking_plan(0.0, ME, cfg).states)


def test_followers_are_the_fleet_robots_behind_that_drive_this_robots_way(config):
    planner = LocalPlanner(config, robot_id="me")
    chosen = [neighbour(config, "ahead", 1.0, 0.0, False, 50.0),
              neighbour(config, "behind", -1.0, 0.0, False, 40.0),
              neighbour(config, "behind, going away", -1.0, np.pi, False, 40.0),
              neighbour(config, "head-on", 1.0, np.pi, False, 40.0)]
    stop = braking_plan(0.0, chosen[1].state0, config)  # a lower robot as the guard sees it: no state
    chosen.append(TrajectoryObstacle("stopping", stop.times, stop.states[:, :2], 0.35))
    assert planner._followers(0.0, ME, chosen) == (1,)
    off = replace(config, barrier=replace(config.barrier, followers_brake=False))
    assert LocalPlanner(off, robot_id="me")._followers(0.0, ME, chosen) == ()
