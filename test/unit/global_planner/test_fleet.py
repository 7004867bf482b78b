"""FleetService: plans in a worker, keeps old paths on failure, replans only when faster."""
from __future__ import annotations

import threading

import numpy as np
import pytest

from ommp_ros1.errors import GoalOccupied, OutsideMap
from ommp_ros1.global_planner import GlobalPlanner
from ommp_ros1.global_planner.fleet import FleetService

from .conftest import island_map

ROBOTS = [("a", (1.0, 2.6, 0.0), (9.0, 2.6, 0.0)), ("bad", (1.0, 1.0, 0.0), (20.0, 1.0, 0.0)),
          ("c", (1.0, 5.0, 0.0), (9.0, 5.0, 0.0))]
BLOCKER = np.array([[5.0, 1.0], [5.2, 1.0], [4.8, 1.0]])


@pytest.fixture
def fleet():
    outcomes = []
    service = FleetService(GlobalPlanner(island_map()), ROBOTS, outcomes.append)
    service.outcomes = outcomes
    service.start()
    service.plan_all()
    assert service.wait_idle()
    yield service
    service.stop()


def test_every_robot_is_planned_and_a_bad_one_only_reports(fleet):
    by_robot = {o.robot: o for o in fleet.outcomes}
    assert set(by_robot) == {"a", "bad", "c"}
    assert isinstance(by_robot["bad"].error, OutsideMap) and by_robot["bad"].path is None
    assert by_robot["a"].revision == 1 and by_robot["c"].revision == 1
    assert np.allclose(fleet.path("a").xy[-1], (9.0, 2.6))


def test_new_goal_plans_from_the_latest_state_and_a_bad_goal_keeps_the_old_path(fleet):
    fleet.update_state("c", 2.0, 5.0, 1.0)
    fleet.set_goal("c", (8.0, 1.0))
    fleet.set_goal("a", (5.0, 3.0))  # inside the island
    assert fleet.wait_idle()
    c, a = fleet.outcomes[-2], fleet.outcomes[-1]
    assert c.robot == "c" and c.revision == 2 and np.allclose(c.path.xy[0], (2.0, 5.0))
    assert a.robot == "a" and isinstance(a.error, GoalOccupied) and a.revision == 1
    assert fleet.path("a") is a.path and np.allclose(a.path.xy[-1], (9.0, 2.6))


def _drive(fleet, robot, xy, seconds):
    for k, t in enumerate(np.linspace(0.0, seconds, len(xy))):
        fleet.update_state(robot, xy[k][0], xy[k][1], float(t))


def test_replan_is_taken_when_the_old_path_means_waiting(fleet):
    old = fleet.path("a")
    _drive(fleet, "a", old.xy[:21], 1.0)  # 20 steps of < 5 cm in 1 s
    passed = np.linalg.norm(np.diff(old.xy[:21], axis=0), axis=1).sum()
    here = tuple(old.xy[20])
    fleet.update_local_trajectory("a", tuple(old.xy[30]), duration_s=8.0)  # 0.45 m in 8 s: stuck
    fleet.replan("a", here, BLOCKER, 0.7)
    assert fleet.wait_idle()
    out = fleet.outcomes[-1]
    assert out.kind == "replan" and not out.rejected and out.error is None
    assert out.choice.use_new and out.choice.mean_speed_mps == pytest.approx(passed / 1.0)
    assert out.revision == 2 and fleet.path("a") is out.path
    assert np.linalg.norm(out.path.xy[:, None] - BLOCKER[None], axis=2).min() >= 0.65


def test_replan_is_rejected_when_the_old_path_is_still_faster(fleet):
    old = fleet.path("a")
    _drive(fleet, "a", old.xy[:21], 1.0)
    fleet.update_local_trajectory("a", tuple(old.xy[60]), duration_s=2.0)  # 1.8 m in 2 s: fine
    fleet.replan("a", tuple(old.xy[20]), BLOCKER, 0.7)
    assert fleet.wait_idle()
    out = fleet.outcomes[-1]
    assert out.rejected and not out.choice.use_new and out.revision == 1 and fleet.path("a") is old


def test_neighbours_nearest_first_with_distances(fleet):
    fleet.update_state("a", 1.0, 1.0, 0.0)
    fleet.update_state("bad", 1.0, 2.0, 0.0)
    fleet.update_state("c", 1.0, 1.5, 0.0)
    near = fleet.neighbours()
    assert near["a"] == [("c", pytest.approx(0.5)), ("bad", pytest.approx(1.0))]


def test_states_and_neighbours_are_served_while_the_worker_plans():
    release, busy = threading.Event(), threading.Event()

    def slow(outcome):
        busy.set()
        release.wait(10)

    service = FleetService(GlobalPlanner(island_map()), ROBOTS, slow)
    service.start()
    service.plan_all()
    assert busy.wait(10)  # the worker is stuck inside a request
    service.update_state("a", 1.0, 1.0, 0.0)
    service.update_state("c", 1.5, 1.0, 0.0)
    assert service.neighbours()["a"] == [("c", pytest.approx(0.5))]
    release.set()
    assert service.wait_idle()
    service.stop()


def test_unknown_robot_and_bad_state_are_rejected(fleet):
    with pytest.raises(KeyError, match="unknown robot 'zz'"):
        fleet.set_goal("zz", (1.0, 1.0))
    with pytest.raises(ValueError, match="non-finite"):
        fleet.update_state("a", float("nan"), 1.0, 0.0)


def test_a_non_finite_request_is_reported_not_dropped(fleet):
    fleet.replan("a", (float("nan"), 1.0), BLOCKER, 0.7)
    fleet.set_goal("c", (float("inf"), 1.0))
    assert fleet.wait_idle()
    replan, goal = fleet.outcomes[-2], fleet.outcomes[-1]
    assert replan.robot == "a" and "robot a: bad replan request" in str(replan.error)
    assert goal.robot == "c" and "robot c: bad plan request" in str(goal.error)
    assert fleet.path("a") is replan.path and replan.revision == 1
