"""Braking room at the horizon's end (``barrier.terminal_stop``, beyond the paper, on by default).

The CBF lets the margin to a hard obstacle halve every step, so a plan may end at
d0 still at speed behind a slower robot, and the next solves can no longer stop
in time (random-16 seed 3: a robot at 1.8 m/s closed on one at 0.4 m/s and hit it).
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from ommp_ros1.gridmap import GridMap
from ommp_ros1.local_planner.controller import braking_plan
from ommp_ros1.local_planner.plan import SOLVED
from ommp_ros1.local_planner.planner import LocalPlanner
from ommp_ros1.local_planner.priority import TrajectoryObstacle
from ommp_ros1.local_planner.reference import ReferencePath

Y = 1.5  # the corridor's centre line [m]
PATH = ReferencePath.from_arrays([[1, Y], [13, Y]])  # 12 m: lower than the leader
ME = np.array([1.0, Y, 1.8, 1.8, 0.0])


@pytest.fixture(scope="module")
def corridor():
    """20 m x 3 m at 0.1 m with a 1 m wide corridor along y = 1.5 m: no room to overtake."""
    data = np.full((30, 200), 100, dtype=np.int8)
    data[10:20, :] = 0
    return GridMap(data, 0.1)


def slow_leader(config, speed=0.4, gap=3.5):
    """A higher robot ``gap`` m ahead, driving on in the corridor at ``speed`` m/s."""
    state0 = np.array([ME[0] + gap, Y, speed, speed, 0.0])
    times = np.linspace(0.0, 1.5, 16)
    xy = np.column_stack([state0[0] + speed * times, np.full_like(times, Y)])
    return TrajectoryObstacle("lead", times, xy, config.model.robot_radius_m, 50.0, state0=state0)


def gap_after_both_brake(config, plan, lead):
    """Distance [m] between where this robot stops, braking from its plan's end, and where the
    leader stops, braking from its predicted end."""
    me = braking_plan(plan.times[-1], plan.states[-1], config).states[-1, :2]
    end = np.array([lead.xy[-1, 0], lead.xy[-1, 1], lead.state0[2], lead.state0[3], 0.0])
    them = braking_plan(plan.times[-1], end, config).states[-1, :2]
    return float(np.hypot(*(them - me)))


def d0(config):
    return 2 * config.model.robot_radius_m + config.barrier.margin_m


@pytest.fixture
def config(config):
    return replace(config, horizon=replace(config.horizon, solve_time_limit_s=10.0))  # logic, not speed


@pytest.mark.parametrize("on", [True, False])
def test_a_follower_keeps_room_to_stop_behind_a_slower_robot(config, corridor, on):
    config = replace(config, barrier=replace(config.barrier, terminal_stop=on))
    lead = slow_leader(config)
    plan = LocalPlanner(config, corridor, robot_id="me").step(0.0, ME, PATH, [lead])
    assert plan.status == SOLVED
    if on:
        assert gap_after_both_brake(config, plan, lead) >= d0(config) - 1e-3
    else:  # the paper's CBF alone: the plan ends too fast to stop short of d0
        assert gap_after_both_brake(config, plan, lead) < d0(config) - 0.1


def test_on_by_default_and_a_leader_at_the_same_speed_is_followed_at_speed(config, corridor):
    assert config.barrier.terminal_stop
    lead = slow_leader(config, speed=1.8, gap=1.2)
    plan = LocalPlanner(config, corridor, robot_id="me").step(0.0, ME, PATH, [lead])
    assert plan.status == SOLVED
    assert 0.5 * (plan.states[-1, 2] + plan.states[-1, 3]) > 1.7  # equal braking distances: d0 is enough


def test_a_soft_obstacle_sets_no_braking_room(config, corridor):
    far = replace(config, barrier=replace(config.barrier, hard_radius_m=1.0))  # the leader is beyond R_l
    lead = slow_leader(far)
    plan = LocalPlanner(far, corridor, robot_id="me").step(0.0, ME, PATH, [lead])
    assert gap_after_both_brake(far, plan, lead) < d0(far) - 0.1
