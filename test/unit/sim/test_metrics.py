"""Lower bounds, solve-time quantiles and the safety monitor."""
from __future__ import annotations

import math

import numpy as np
import pytest

from ommp_ros1.scenario_gen import draw
from ommp_ros1.sim.metrics import SafetyMonitor, quantiles_ms, rest_to_rest_s


def test_rest_to_rest_trapezoid_and_triangle():
    # 10 m: 4/3 s ramp up, 4/3 s down (2.67 m), 7.33 m at 2 m/s
    assert rest_to_rest_s(10.0) == pytest.approx(10.0 / 2.0 + 2.0 / 1.5)
    # 1 m never reaches 2 m/s: two ramps of 0.5 m each
    assert rest_to_rest_s(1.0) == pytest.approx(2 * math.sqrt(0.5 * 2 / 1.5))
    assert rest_to_rest_s(0.0) == 0.0
    # continuous where the two cases meet
    edge = 2.0 ** 2 / 1.5
    assert rest_to_rest_s(edge - 1e-9) == pytest.approx(rest_to_rest_s(edge + 1e-9))


def test_quantiles():
    q = quantiles_ms([0.001 * k for k in range(1, 101)])
    assert q == {"median": 50.5, "p95": pytest.approx(95.05), "max": 100.0}
    assert quantiles_ms([]) == {"median": None, "p95": None, "max": None}


def test_one_contact_is_counted_once_and_obstacles_are_found():
    grid = draw(10.0, 4.0, [(6.0, 0.0, 7.0, 4.0)])
    mon = SafetyMonitor(["a", "b"], 0.35, grid)
    for k in range(10):  # b approaches a, touches for a few ticks, leaves
        gap = [1.0, 0.8, 0.69, 0.6, 0.65, 0.69, 0.8, 1.0, 1.2, 1.5][k]
        mon.tick(k * 0.005, np.array([[2.0, 2.0], [2.0 + gap, 2.0]]))
    assert len(mon.collisions) == 1 and mon.collisions[0].robots == ["a", "b"]
    assert mon.min_separation_m == pytest.approx(0.6)
    assert mon.collisions[0].depth_m == pytest.approx(0.1, abs=0.011)
    assert not mon.obstacle_contacts
    mon.tick(1.0, np.array([[5.8, 2.0], [2.0, 2.0]]))  # a's disc reaches into the block at x = 6
    assert [c.robots for c in mon.obstacle_contacts] == [["a"]]
    assert mon.obstacle_contacts[0].depth_m == pytest.approx(0.15, abs=1e-6)
