"""Replan trigger (Algorithm 2) and the regions a replan request avoids (Algorithm 3)."""
from __future__ import annotations

import numpy as np

from ommp_ros1.local_planner.config import TriggerConfig
from ommp_ros1.local_planner.priority import TrajectoryObstacle
from ommp_ros1.local_planner.trigger import ReplanTrigger, _boxes_apart, _polyline_gap, avoid_points

LOCAL = np.column_stack([np.linspace(0, 3, 16), np.zeros(16)])


def test_common_set_with_a_higher_path_raises_the_flag():
    trig = ReplanTrigger(TriggerConfig())
    crossing = np.array([[1.5, -2.0], [1.5, 2.0]])  # no vertex near the local plan, the segment is
    assert trig.update(0.0, 10.0, LOCAL, [crossing], d0_m=0.65)
    assert "common set" in trig.reason


def test_far_paths_do_not_raise_it():
    trig = ReplanTrigger(TriggerConfig())
    assert not trig.update(0.0, 10.0, LOCAL, [np.array([[0.0, 3.0], [3.0, 3.0]])], d0_m=0.65)


def test_boxes_apart_only_where_the_polylines_are_apart_too():
    """The bounding boxes' test skips the gap; it must never skip a gap below d0."""
    rng = np.random.default_rng(7)
    skipped = 0
    for _ in range(3000):
        a = rng.uniform(0, 4, (16, 2)) * [1.0, rng.uniform(0.01, 1.0)]
        b = rng.uniform(0, 4, (int(rng.integers(1, 8)), 2)) + rng.uniform(-5, 5, 2)
        if _boxes_apart(a, b, 0.75):
            skipped += 1
            assert _polyline_gap(a, b) >= 0.75
    assert skipped > 300  # the case it is there for


def test_paused_time_does_not_count_towards_a_stall():
    trig = ReplanTrigger(TriggerConfig(stall_time_s=2.0))
    trig.update(0.0, 10.0, LOCAL, [], 0.65)
    trig.pause(2.5, 1.5)  # its own solves were late for 1.5 s of the first 2.5
    assert not trig.update(2.5, 10.0, LOCAL, [], 0.65)
    assert trig.update(3.5, 10.0, LOCAL, [], 0.65) and "no progress for 2.0 s" in trig.reason
    late = ReplanTrigger(TriggerConfig(stall_time_s=2.0))
    late.update(0.0, 10.0, LOCAL, [], 0.65)
    late.pause(0.5, 9.0)  # never beyond now: the clock restarts there
    assert not late.update(2.4, 10.0, LOCAL, [], 0.65) and late.update(2.5, 10.0, LOCAL, [], 0.65)


def test_no_progress_raises_it_after_the_threshold_and_reset_lowers_it():
    trig = ReplanTrigger(TriggerConfig(stall_time_s=2.0))
    for t in np.arange(0.0, 1.95, 0.05):
        assert not trig.update(t, 10.0, LOCAL, [], 0.65)
    assert trig.update(2.0, 10.0, LOCAL, [], 0.65)
    trig.reset(2.0)
    assert not trig.update(2.05, 10.0, LOCAL, [], 0.65)


def test_a_stall_bounds_the_pace_and_a_common_set_does_not():
    trig = ReplanTrigger(TriggerConfig(stall_time_s=2.0, progress_min_m=0.2))
    for t in np.arange(0.0, 2.0, 0.05):
        trig.update(t, 10.0, LOCAL, [], 0.65)
    assert trig.update(2.0, 10.0, LOCAL, [], 0.65) and trig.max_pace_mps == 0.1  # < 0.2 m in 2 s
    trig.reset(2.0)
    assert trig.max_pace_mps is None
    crossing = np.array([[1.5, -2.0], [1.5, 2.0]])
    assert trig.update(2.05, 10.0, LOCAL, [crossing], 0.65) and trig.max_pace_mps is None


def test_a_stall_under_a_raised_common_set_still_counts():
    """The flag rose for a common set and no answer lowered it: after stall_time_s without progress
    it says so and bounds the pace (warehouse-32: r17 stood behind a parked robot, 2 m from its
    goal, its flag up for a common set, and never asked again)."""
    trig = ReplanTrigger(TriggerConfig(stall_time_s=2.0, progress_min_m=0.2))
    crossing = np.array([[1.5, -2.0], [1.5, 2.0]])
    for t in np.arange(0.0, 2.0, 0.05):
        assert trig.update(t, 10.0, LOCAL, [crossing], 0.65) and trig.max_pace_mps is None
    assert trig.update(2.0, 10.0, LOCAL, [crossing], 0.65)
    assert "no progress" in trig.reason and trig.max_pace_mps == 0.1


def test_progress_keeps_it_down():
    trig = ReplanTrigger(TriggerConfig(stall_time_s=1.0))
    assert not any(trig.update(t, 10.0 - t, LOCAL, [], 0.65) for t in np.arange(0, 5, 0.05))


def _neighbour(rid, x0, path=None):
    xy = np.column_stack([np.linspace(x0, x0 + 1.0, 4), np.ones(4)])
    return TrajectoryObstacle(rid, np.arange(4) * 0.5, xy, 0.35, weight=5.0, path_xy=path)


def test_avoid_points_are_the_trajectories_and_paths_ahead_of_those_within_reach():
    path = np.array([[2.0, 1.0], [3.0, 1.0]])
    near, far = _neighbour("a", 1.0, path), _neighbour("b", 9.0)
    points = avoid_points((0.0, 0.0), [near, far], radius_m=2.0)
    assert np.array_equal(points, np.concatenate([near.xy, path]))
    assert avoid_points((0.0, 0.0), [far], radius_m=2.0) is None
    assert avoid_points((0.0, 0.0), [], radius_m=2.0) is None
