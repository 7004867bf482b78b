"""Progress field and stall monitor: what counts as progress, when the fleet counts as stuck."""
from __future__ import annotations

import math

import pytest

from ommp_ros1.scenario_gen import draw
from ommp_ros1.sim.deadlock import ProgressField, StallMonitor


def test_geodesic_distance_goes_around_a_wall():
    grid = draw(10.0, 6.0, [(4.8, 0.0, 5.2, 4.8)])  # a wall with a gap only at the top
    field = ProgressField(grid, 0.35, 0.2, {"a": (8.0, 1.0)})
    around = field.distance("a", 2.0, 1.0)
    over_the_gap = 2 * math.hypot(3.0, 4.3)  # up to the gap at (5, 5.3) and down again
    assert over_the_gap - 0.3 < around < over_the_gap + 0.6
    assert field.distance("a", 8.0, 1.0) < 0.5


def test_unreachable_goal_falls_back_to_straight_line():
    grid = draw(10.0, 6.0, [(4.8, 0.0, 5.2, 6.0)])  # a wall across the whole room
    field = ProgressField(grid, 0.35, 0.2, {"a": (8.0, 1.0)})
    assert field.distance("a", 2.0, 1.0) == pytest.approx(6.0, abs=0.01)


def test_stall_monitor_needs_a_real_drop():
    mon = StallMonitor(stall_time_s=5.0, progress_min_m=0.2)
    mon.update(0.0, "a", 10.0)
    for k in range(1, 60):  # oscillating by 0.15 m is no progress (a livelock)
        mon.update(k * 0.1, "a", 10.0 - 0.15 * (k % 2))
    assert mon.stuck(5.9, ["a"]) == ["a"] and mon.deadlocked(5.9, ["a"])
    mon.update(6.0, "a", 9.7)
    assert not mon.deadlocked(6.0, ["a"]) and mon.idle_s(7.0, "a") == pytest.approx(1.0)


def test_fleet_is_stuck_only_when_every_active_robot_is():
    mon = StallMonitor(stall_time_s=2.0, progress_min_m=0.2)
    mon.update(0.0, "a", 5.0)
    mon.update(0.0, "b", 5.0)
    mon.update(2.5, "b", 4.0)
    assert mon.stuck(3.0, ["a", "b"]) == ["a"]
    assert not mon.deadlocked(3.0, ["a", "b"])
    assert not mon.deadlocked(3.0, [])


def test_an_arrival_is_progress_for_whoever_is_left():
    """Single_lane seed 0: r0 gave way (idle for 25 s) until r3 arrived, and was reported
    deadlocked the moment r3 did, instead of being left the stall time to go on."""
    mon = StallMonitor(stall_time_s=10.0, progress_min_m=0.2)
    mon.update(0.0, "waiting", 5.0)
    for k in range(31):  # "last" drives home in 30 s
        mon.update(float(k), "last", 30.0 - k)
    mon.arrived(30.0)
    assert mon.stuck(30.0, ["waiting"]) == ["waiting"]
    assert not mon.deadlocked(30.0, ["waiting"]) and not mon.deadlocked(39.9, ["waiting"])
    assert mon.deadlocked(40.0, ["waiting"])
