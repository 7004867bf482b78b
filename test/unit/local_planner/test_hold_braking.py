"""Leaving braking in order (beyond the paper): a robot that braked goes on braking while a
higher-priority neighbour nearby is braking and still moving.

Two robots that leave braking in the same period each count on the other to go on
braking; in circle_swap that was how discs met at 1-1.5 m/s.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from ommp_ros1.local_planner.controller import braking_plan
from ommp_ros1.local_planner.plan import BRAKING, SOLVED
from ommp_ros1.local_planner.planner import LocalPlanner
from ommp_ros1.local_planner.priority import TrajectoryObstacle
from ommp_ros1.local_planner.reference import ReferencePath

PATH = ReferencePath.from_arrays([[0, 0], [10, 0]])  # this robot's weight: 10 m
STATE = np.array([0.0, 0.0, 0.8, 0.8, 0.0])


def neighbour(weight, speed=1.0, committed=False, y=2.0):
    """A neighbour beside the path at height ``y``, driving along +x at ``speed`` over 1.5 s."""
    xy0 = np.array([0.5, y])
    return TrajectoryObstacle("n1", np.array([0.0, 1.5]), np.array([xy0, xy0 + [1.5 * speed, 0.0]]), 0.3, weight,
                              committed=committed, state0=np.array([xy0[0], xy0[1], speed, speed, 0.0]))


def step(config, other, previous=BRAKING):
    """One step of a robot whose last plan had status ``previous``."""
    planner = LocalPlanner(config, robot_id="me")
    if previous == BRAKING:
        planner.previous = braking_plan(-0.05, STATE, config, "infeasible")
    else:
        planner.step(-0.05, STATE, PATH)
    return planner.step(0.0, STATE, PATH, [other])


def test_a_braking_robot_waits_for_a_higher_braking_neighbour(config):
    plan = step(config, neighbour(weight=20.0))
    assert plan.status == BRAKING and "n1" in plan.reason
    assert np.all(np.diff(np.abs(plan.states[:, 2:4]), axis=0) <= 1e-9)  # it slows, never speeds up


@pytest.mark.parametrize("other, previous", [
    (neighbour(weight=20.0, speed=0.0), BRAKING),       # at rest: it brakes no more
    (neighbour(weight=5.0), BRAKING),                   # lower by weight: it waits for this robot instead
    (neighbour(weight=20.0, committed=True), BRAKING),  # on a solved plan
    (neighbour(weight=20.0, y=4.5), BRAKING),           # beyond the guard radius
    (neighbour(weight=20.0), SOLVED),                   # this robot was not braking
])
def test_nobody_else_holds_it(config, other, previous):
    assert step(config, other, previous).status == SOLVED


def test_off_switch(config):
    off = replace(config, barrier=replace(config.barrier, hold_braking=False))
    assert step(off, neighbour(weight=20.0)).status == SOLVED
