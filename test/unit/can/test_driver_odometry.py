"""The driver's odometry integrator: exact on arcs, robust to wheel-counter resets."""
from __future__ import annotations

import math

import pytest
from hypothesis import given, strategies as st

from ommp_ros1.can.odometry import Odometry
from ommp_ros1.geometry import Pose2D


@given(st.floats(-2.0, 2.0), st.floats(-3.0, 3.0), st.integers(1, 200))
def test_twist_steps_land_on_the_exact_arc(linear, angular, steps):
    odom = Odometry(0.45)
    total = 1.0
    for _ in range(steps):
        odom.add_twist(linear, angular, total / steps)
    if abs(angular) < 1e-9:
        expected = (linear * total, 0.0)
    else:
        radius = linear / angular
        expected = (radius * math.sin(angular * total), radius * (1 - math.cos(angular * total)))
    assert odom.pose.x == pytest.approx(expected[0], abs=1e-9)
    assert odom.pose.y == pytest.approx(expected[1], abs=1e-9)
    assert -math.pi <= odom.pose.yaw <= math.pi


def test_wheel_distances_turn_in_place_by_the_track():
    odom = Odometry(0.5)
    odom.add_wheels(10.0, 20.0)  # first reading is the baseline, wherever the counters are
    odom.add_wheels(10.0 - 0.125, 20.0 + 0.125)
    assert odom.pose == pytest.approx(Pose2D(0.0, 0.0, 0.5))


def test_a_counter_jump_is_a_reset_not_motion():
    odom = Odometry(0.5, max_step_m=0.5)
    odom.add_wheels(100.0, 100.0)
    odom.add_wheels(100.1, 100.1)
    odom.add_wheels(0.0, 0.0)  # base rebooted: counters back to zero
    odom.add_wheels(0.1, 0.1)
    assert odom.resets == 1 and odom.pose.x == pytest.approx(0.2)


def test_reset_sets_the_pose_and_rebaselines():
    odom = Odometry(0.5)
    odom.add_wheels(1.0, 1.0)
    odom.reset(Pose2D(1.0, 2.0, 0.3))
    odom.add_wheels(5.0, 5.0)  # new baseline, no motion
    assert odom.pose == Pose2D(1.0, 2.0, 0.3)


def test_counters_restarted_near_zero_are_a_reset_even_within_the_bound():
    odom = Odometry(0.5, max_step_m=0.5)
    odom.add_wheels(0.0, 0.0)
    odom.add_wheels(0.18, 0.18)  # 0.18 m driven, then the base reboots
    odom.add_wheels(0.0, 0.0)
    odom.add_wheels(0.1, 0.1)
    assert odom.resets == 1 and odom.pose.x == pytest.approx(0.28)


def test_backward_motion_through_zero_is_motion():
    odom = Odometry(0.5)
    odom.add_wheels(0.01, 0.01)
    odom.add_wheels(-0.03, -0.03)
    assert odom.resets == 0 and odom.pose.x == pytest.approx(-0.04)
