"""The guard behind a higher robot (``barrier.guard_higher``, beyond the paper, off by default):
a robot following a higher-priority one keeps room to brake behind it."""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from ommp_ros1.local_planner.controller import braking_plan
from ommp_ros1.local_planner.cylinders import segment_distance
from ommp_ros1.local_planner.guard import follows
from ommp_ros1.local_planner.planner import LocalPlanner
from ommp_ros1.local_planner.priority import TrajectoryObstacle
from ommp_ros1.local_planner.reference import ReferencePath

PATH = ReferencePath.from_arrays([[0, 0], [30, 0]])  # 30 m: lower than the leader's 50 m
ME = np.array([0.0, 0.0, 1.8, 1.8, 0.0])


def leader(config, heading=0.0):
    """A higher robot 1.3 m ahead at 1.8 m/s; it publishes driving on at that speed."""
    state0 = np.array([1.3, 0.0, 1.8, 1.8, heading])
    times = np.linspace(0.0, 1.5, 16)
    xy = state0[:2] + 1.8 * times[:, None] * np.array([np.cos(heading), np.sin(heading)])
    return TrajectoryObstacle("lead", times, xy, config.model.robot_radius_m, 50.0, state0=state0)


def clearance_to_its_braking(config, plan, lead):
    stop = braking_plan(0.0, lead.state0, config)
    rel = plan.states[:, :2] - stop.states[:, :2]
    return float(np.min(segment_distance(rel[:-1], rel[1:])))


def d0(config):
    return 2 * config.model.robot_radius_m + config.barrier.margin_m


def test_off_by_default_the_follower_plans_on_the_leaders_prediction_only(config):
    lead = leader(config)
    plan = LocalPlanner(config, robot_id="me").step(0.0, ME, PATH, [lead])
    assert not config.barrier.guard_higher
    assert clearance_to_its_braking(config, plan, lead) < d0(config) - 0.05


def test_on_the_follower_keeps_clear_of_where_the_leader_would_stop(config):
    on = replace(config, barrier=replace(config.barrier, guard_higher=True))
    lead = leader(on)
    plan = LocalPlanner(on, robot_id="me").step(0.0, ME, PATH, [lead])
    assert clearance_to_its_braking(on, plan, lead) >= d0(on) - 1e-3


def test_a_higher_robot_coming_the_other_way_is_not_followed(config):
    assert not follows(ME, np.array([1.3, 0.0, 1.8, 1.8, np.pi]))
    assert not follows(ME, np.array([-1.3, 0.0, 1.8, 1.8, 0.0]))  # behind
    assert follows(ME, np.array([1.3, 0.2, 1.8, 1.8, 0.1]))
