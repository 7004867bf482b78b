"""The NLP on its own: the CBF holds in the paper's form and between matching points; solvers agree."""
from __future__ import annotations

import numpy as np
import pytest

from ommp_ros1.local_planner.cylinders import segment_distance
from ommp_ros1.local_planner.model import discrete_dynamics
from ommp_ros1.local_planner.nlp import LocalNlp, empty_input

N = 15


def crossing_input(config):
    """The robot at rest heading +x along y = 0; a neighbour crosses x = 1.5 at 1 m/s."""
    data = empty_input(config, 2, 0)
    data.q0 = np.array([0.0, 0.0, 1.0, 1.0, 0.0])
    data.goal = np.array([6.0, 0.0])
    data.ref = np.column_stack([np.linspace(0.1, 3.0, N), np.zeros(N)])
    data.normal = np.tile([0.0, 1.0], (N, 1))
    t = np.arange(N + 1) * config.horizon.step_s
    data.obs[0] = np.column_stack([np.full_like(t, 1.5), -1.0 + 1.0 * t])
    data.d0[0] = 2 * config.model.robot_radius_m + config.barrier.margin_m
    data.hard[0] = True
    data.b_prev[0] = np.hypot(*data.obs[0, 0]) - data.d0[0]
    return data


def warm(config, q0):
    F = discrete_dynamics(config.model, config.horizon.step_s)
    x = [q0]
    for _ in range(N):
        x.append(np.asarray(F(x[-1], [0.0, 0.0])).ravel())
    return np.array(x), np.zeros((N, 2))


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
