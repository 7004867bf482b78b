"""The guard over ROS latencies: a lower neighbour's braking starts where its plan has it now,
and the guard reaches farther when both robots are fast and the neighbour's plan is old."""
from __future__ import annotations

import numpy as np
import pytest

from ommp_ros1.local_planner.planner import LocalPlanner
from ommp_ros1.local_planner.guard import guard_reach, state_on_plan, stopping
from ommp_ros1.local_planner.priority import TrajectoryObstacle


def westbound(t0, x0, speed=2.0):
    """A lower-priority neighbour's plan: from (x0, 0) at t0, west at ``speed`` for 1.5 s."""
    times = t0 + np.linspace(0.0, 1.5, 16)
    xy = np.column_stack([x0 - speed * (times - t0), np.zeros_like(times)])
    return TrajectoryObstacle("low", times, xy, 0.3, 1.0, state0=np.array([x0, 0.0, speed, speed, np.pi]))


def test_the_state_on_a_plan_before_during_and_after_it():
    o = westbound(0.0, 5.0)
    assert np.allclose(state_on_plan(o, -1.0), o.state0)
    x, y, v_r, v_l, heading = state_on_plan(o, 0.25)
    assert (x, y) == pytest.approx((4.5, 0.0)) and (v_r, v_l) == pytest.approx((2.0, 2.0))
    assert abs(abs(heading) - np.pi) < 1e-9
    assert np.allclose(state_on_plan(o, 9.0)[:4], [2.0, 0.0, 0.0, 0.0])  # ended: at rest at its end


def test_the_guard_reach_at_the_papers_speeds():
    assert guard_reach(0.65, 2.0, 2.0, 0.1, 1.5) == pytest.approx(0.65 + 2 * 4 / 3 + 0.4)
    assert guard_reach(0.65, 0.0, 0.0, 0.3, 1.5) == pytest.approx(0.65)


def test_a_stale_lower_plan_is_braked_from_where_it_has_the_robot_now(config):
    """Its plan is 0.2 s old: it is 0.4 m on and stops 1.33 m further, not 1.33 m from its plan's start."""
    stop = stopping(config, westbound(0.0, 5.0), 0.2)
    assert stop.times[0] == pytest.approx(0.2)
    assert stop.xy[0] == pytest.approx([4.6, 0.0])
    assert stop.xy[-1] == pytest.approx([4.6 - 4.0 / 3.0, 0.0], abs=0.01)


def test_a_fast_head_on_lower_neighbour_is_guarded_beyond_the_fixed_radius(config):
    """3.7 m apart, both at 2 m/s head-on: inside the reach (3.7 m < 3.8 m) though outside 3.5 m."""
    assert config.barrier.guard_radius_m == pytest.approx(3.5)
    planner = LocalPlanner(config, robot_id="high")
    me = np.array([0.0, 0.0, 2.0, 2.0, 0.0])
    fast = westbound(-0.05, 3.8)  # one period old: at 3.7 m now
    assert [o.id for o in planner._obstacles(0.0, me, 20.0, [fast], [])] == ["low"]
    slow = westbound(-0.05, 3.725, speed=0.5)
    assert planner._obstacles(0.0, np.array([0.0, 0.0, 0.5, 0.5, 0.0]), 20.0, [slow], []) == []
