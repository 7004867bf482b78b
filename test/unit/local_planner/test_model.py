"""The model: the NLP's RK4 step agrees with the exact-arc plant."""
from __future__ import annotations

import numpy as np
import pytest

from ommp_ros1.local_planner.model import discrete_dynamics, simulate, wheel_angular


def test_rk4_matches_the_plant(config):
    F = discrete_dynamics(config.model, 0.1)
    q = np.array([1.0, 2.0, 1.2, 0.8, 0.3])
    a = np.array([0.5, -0.5])
    exact = q.copy()
    for i in range(100):  # wheel speeds linear in time: integrate arcs at the midpoints
        mid = q[2:4] + a * (i + 0.5) * 1e-3
        exact = simulate(exact, mid[0], mid[1], 1e-3, config.model)
    np.testing.assert_allclose(np.asarray(F(q, a)).ravel()[[0, 1, 4]], exact[[0, 1, 4]], atol=1e-5)


def test_spin_in_place_and_straight_line(config):
    spin = simulate(np.zeros(5), 0.45, -0.45, 1.0, config.model)
    assert spin[:2] == pytest.approx([0, 0], abs=1e-12) and spin[4] == pytest.approx(2.0)
    line = simulate(np.zeros(5), 1.0, 1.0, 2.0, config.model)
    assert line[:2] == pytest.approx([2.0, 0.0])


def test_wheel_angular_units(config):
    assert wheel_angular(1.5, config.model) == pytest.approx(1.5 / 0.0875)
