"""The NLP on its own: the CBF holds in the paper's form and between matching points; solvers agree."""
from __future__ import annotations

import numpy as np
import pytest

from ommp_ros1.local_planner.cylinders import segment_distance
from ommp_ros1.local_planner.nlp import LocalNlp

from nlphelpers import crossing_input, warm


@pytest.fixture(scope="module")
def solutions(config):
    data = crossing_input(config)
    x, u = warm(config, data.q0)
    return data, {name: LocalNlp(config, 2, name, 0).solve(data, x, u) for name in ("fatrop", "ipopt")}


def test_both_solvers_converge_to_the_same_plan(solutions):
    _, res = solutions
    assert res["fatrop"].success and res["ipopt"].success
    np.testing.assert_allclose(res["fatrop"].states, res["ipopt"].states, atol=2e-3)


@pytest.mark.parametrize("name", ["fatrop", "ipopt"])
def test_cbf_holds_at_and_between_matching_points(config, solutions, name):
    data, res = solutions
    p, o, d0 = res[name].states[:, :2], data.obs[0], data.d0[0]
    gamma = config.barrier.gamma
    margin = np.hypot(*(p - o).T) - d0  # B(k) at the matching points
    assert np.all(margin[1:] - margin[:-1] + gamma * margin[:-1] >= -1e-5)  # the paper's discrete CBF
    rel = p - o
    between = segment_distance(rel[:-1], rel[1:]) - d0  # smallest margin over each interval
    assert np.all(between >= (1 - gamma) * margin[:-1] - 1e-5)
    assert np.min(between) >= -1e-5
    assert np.min(between) < 0.3  # the constraint is active: the plan passes close, it is not avoided trivially


@pytest.mark.parametrize("name", ["fatrop", "ipopt"])
def test_limits_hold(config, solutions, name):
    _, res = solutions
    lim = config.limits
    assert np.max(np.abs(res[name].states[:, 2:4])) <= lim.wheel_speed_mps + 1e-6
    assert np.max(np.abs(res[name].controls)) <= lim.wheel_accel_mps2 + 1e-6


def test_a_soft_slot_is_not_a_constraint(config):
    data = crossing_input(config)
    data.hard[0] = False  # beyond R_l: only the penalty, here switched off
    data.omega[0] = 0.0
    x, u = warm(config, data.q0)
    res = LocalNlp(config, 2, "ipopt", 0).solve(data, x, u)
    rel = res.states[:, :2] - data.obs[0]
    assert res.success and np.min(segment_distance(rel[:-1], rel[1:])) < data.d0[0]  # it drives through
