"""The yielding rule's decisions on the single lane: who gives way, where it waits, when it resumes."""
from __future__ import annotations

import math

import numpy as np
import pytest

from ommp_ros1.scenario import load_named
from ommp_ros1.sim.config import SimConfig
from ommp_ros1.sim.fleet import Fleet


@pytest.fixture
def lane():
    """r0 (eastbound, longer path) and r2 (westbound) nose to nose under the passing bay."""
    fleet = Fleet(load_named("single_lane").first(3), SimConfig(yielding=True))
    fleet.plan_all()
    r0, r2 = fleet.by_id["r0"], fleet.by_id["r2"]
    r0.plant.state[:] = [11.2, 3.5, 0.0, 0.0, 0.0]
    r2.plant.state[:] = [12.1, 3.5, 0.0, 0.0, math.pi]
    r2.follow(fleet.global_planner.plan("r2", r2.xy, r2.spec.goal))
    r0.follow(fleet.global_planner.plan("r0", r0.xy, r0.spec.goal))
    fleet.by_id["r1"].plant.state[:2] = [1.8, 5.2]  # far away, still at its start
    return fleet


def test_the_lower_robot_waits_in_the_bay_clear_of_the_other_path(lane):
    r0, r2 = lane.by_id["r0"], lane.by_id["r2"]
    assert r0.weight() > r2.weight()  # r0 goes first
    path, (x, y) = lane.policy._refuge(r2, r0)
    assert 10.5 < x < 13.5 and 4.3 <= y <= 5.6 - 0.35  # in the bay, above the lane
    ahead = r0.reference.xy[r0.reference.s >= r0.reference.project(r0.xy)[0][0]]
    assert np.min(np.hypot(*(ahead - (x, y)).T)) >= 2 * 0.35 + 0.3
    assert np.allclose(path.xy[-1], (x, y), atol=1e-6)


def test_give_way_lock_and_resume(lane):
    r0, r2 = lane.by_id["r0"], lane.by_id["r2"]
    for rid in ("r0", "r2"):  # both stalled for 5 s
        robot = lane.by_id[rid]
        lane.stall.update(0.0, rid, lane.progress.distance(rid, *robot.xy))
    lane.policy.step(5.0)
    way = lane.policy.giving_way["r2"]
    assert way.blocker == "r0" and "r0" not in lane.policy.giving_way
    assert lane.policy.locked("r0", "r2") and lane.policy.outranks("r0", "r2")
    assert np.allclose(r2.reference.end, way.refuge)
    r0.plant.state[:2] = [16.0, 3.5]  # r0 went by
    lane.policy.step(8.0)
    assert "r2" not in lane.policy.giving_way and not lane.policy.locked("r0", "r2")
    assert np.hypot(*(r2.reference.end - (r2.spec.goal.x, r2.spec.goal.y))) < 1e-6  # back to its goal
