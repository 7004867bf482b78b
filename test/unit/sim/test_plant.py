"""The simulated base follows commands within its wheel limits and counts what exceeds them."""
from __future__ import annotations

import math

import numpy as np
import pytest

from ommp_ros1.local_planner.config import LimitsConfig, ModelConfig
from ommp_ros1.sim.plant import Plant

DT = 0.005


def plant() -> Plant:
    return Plant(ModelConfig(), LimitsConfig(), np.zeros(5))


def test_wheels_ramp_at_the_acceleration_limit_and_saturate():
    base = plant()
    for _ in range(400):  # 2 s of "full speed now"
        base.step(5.0, 5.0, DT)
    assert base.state[2] == pytest.approx(2.0)  # saturated at the speed limit
    assert base.accel_excess > 0 and base.speed_excess > 0  # and the excess was counted
    # 1.5 m/s^2 for 4/3 s then 2 m/s: distance = 0.5 * 1.5 * (4/3)^2 + 2 * (2 - 4/3)
    assert base.state[0] == pytest.approx(0.5 * 1.5 * (4 / 3) ** 2 + 2 * (2 - 4 / 3), abs=0.01)
    assert base.odometer_m == pytest.approx(base.state[0])


def test_commands_within_the_limits_are_followed_and_not_counted():
    base = plant()
    for k in range(200):
        v = min(1.5 * (k + 1) * DT, 1.0)
        base.step(v, v, DT)
    assert base.accel_excess == 0 and base.speed_excess == 0
    assert base.state[2] == pytest.approx(1.0)


def test_turning_in_place_keeps_the_position():
    base = plant()
    for k in range(300):
        v = min(1.5 * (k + 1) * DT, 0.5)
        base.step(v, -v, DT)
    assert np.hypot(*base.state[:2]) < 1e-9
    assert base.state[4] > 0  # counter-clockwise when the right wheel runs forward


def test_non_finite_command_stops_the_base():
    base = plant()
    base.step(1.5 * DT, 1.5 * DT, DT)
    for _ in range(10):
        base.step(math.nan, 0.0, DT)
    assert base.state[2] == 0.0 and base.state[3] == 0.0
