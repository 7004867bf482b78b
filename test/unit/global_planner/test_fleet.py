"""FleetService: plans in a worker, keeps old paths on failure, replans only when faster."""
from __future__ import annotations

import threading

import numpy as np
import pytest

from ommp_ros1.errors import GoalOccupied, OutsideMap
from ommp_ros1.global_planner import GlobalPlanner
from ommp_ros1.global_planner.fleet import FleetService

from .conftest import island_map, planned_fleet

ROBOTS = [("a", (1.0, 2.6, 0.0), (9.0, 2.6, 0.0)), ("bad", (1.0, 1.0, 0.0), (20.0, 1.0, 0.0)),
          ("c", (1.0, 5.0, 0.0), (9.0, 5.0, 0.0))]
BLOCKER = np.array([[5.0, 1.0], [5.2, 1.0], [4.8, 1.0]])


@pytest.fixture
def fleet():
    with planned_fleet(ROBOTS) as service:
        yield service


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


def _drive(fleet, robot, xy, seconds, t0=0.0):
    for k, t in enumerate(np.linspace(t0, t0 + seconds, len(xy))):
        fleet.update_state(robot, xy[k][0], xy[k][1], float(t))


def _trajectory(points, t0=0.0, seconds=1.5):
    """A local trajectory through ``points`` [m] over ``seconds`` as (t, x, y) rows."""
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    return np.column_stack([np.linspace(t0, t0 + seconds, len(points)), points])


# Robot a has driven 1.9 m of its path in 2 s (its 40th sample) towards the lower gap,
# where BLOCKER stands; the detour by the upper gap is ~1.9 m longer than what remains.
def _queued(fleet):
    old = fleet.path("a")
    _drive(fleet, "a", old.xy[:41], 2.0)
    return old, tuple(old.xy[40])


def test_replan_is_taken_when_the_local_plan_queues(fleet):
    old, here = _queued(fleet)
    passed = np.linalg.norm(np.diff(old.xy[:41], axis=0), axis=1).sum()
    # the 1.5 s local plan stays where it is: it queues behind the blocker. With T_opti the
    # plan's fixed 1.5 s the detour never won (T_old = 1.5 s + remain / v).
    fleet.update_local_trajectory("a", _trajectory([here] * 16, 2.0), 2.0)
    fleet.replan("a", here, BLOCKER, 0.7)
    assert fleet.wait_idle()
    out = fleet.outcomes[-1]
    assert out.kind == "replan" and not out.rejected and out.error is None
    assert out.choice.use_new and out.choice.mean_speed_mps == pytest.approx(passed / 2.0)
    assert out.path.length_m > old.weight[40] + 1.5  # it is a detour, and it is taken
    assert out.revision == 2 and fleet.path("a") is out.path
    assert np.linalg.norm(out.path.xy[:, None] - BLOCKER[None], axis=2).min() >= 0.65


def test_replan_is_rejected_when_the_local_plan_keeps_its_pace(fleet):
    old, here = _queued(fleet)
    fleet.update_local_trajectory("a", _trajectory(old.xy[40:71], 2.0), 2.0)  # 1.5 m in 1.5 s
    fleet.replan("a", here, BLOCKER, 0.7)
    assert fleet.wait_idle()
    out = fleet.outcomes[-1]
    assert out.rejected and not out.choice.use_new and out.revision == 1 and fleet.path("a") is old
    assert out.choice.t_old_s == pytest.approx(old.weight[40] / out.choice.mean_speed_mps, rel=0.1)


def test_a_stalled_robot_is_held_to_its_pace_bound_whatever_its_trajectory_shows(fleet):
    """Its local plans showed progress (each one moving only after a first interval at rest)
    that it never made: with the stall's bound the detour wins, as when the plan queues."""
    old, here = _queued(fleet)
    fleet.update_local_trajectory("a", _trajectory(old.xy[40:71], 2.0), 2.0)  # 1.5 m in 1.5 s
    fleet.replan("a", here, BLOCKER, 0.7, max_pace_mps=0.2 / 3.0)
    assert fleet.wait_idle()
    out = fleet.outcomes[-1]
    assert out.choice.use_new and not out.rejected and fleet.revision("a") == 2


def test_without_a_fresh_trajectory_the_pace_is_the_recent_progress(fleet):
    old, here = _queued(fleet)
    # an old trajectory that made good progress is ignored (received 3 s before the last state)
    fleet.update_local_trajectory("a", _trajectory(old.xy[40:71], 2.0), 2.0)
    _drive(fleet, "a", [here] * 31, 3.0, t0=2.0)  # then 3 s standing still
    fleet.replan("a", here, BLOCKER, 0.7)
    assert fleet.wait_idle()
    assert fleet.outcomes[-1].choice.use_new and fleet.revision("a") == 2


def test_recent_progress_keeps_the_old_path():
    outcomes = []
    service = FleetService(GlobalPlanner(island_map()), ROBOTS[:1], outcomes.append)
    service.start()
    service.plan_all()
    assert service.wait_idle()
    old = service.path("a")
    _drive(service, "a", old.xy[:41], 2.0)  # states only, never a trajectory
    service.replan("a", tuple(old.xy[40]), BLOCKER, 0.7)
    assert service.wait_idle()
    service.stop()
    assert outcomes[-1].rejected and service.path("a") is old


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
