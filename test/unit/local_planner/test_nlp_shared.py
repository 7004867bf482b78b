"""Solvers shared by every LocalNlp of one configuration: built once, and a solve's answer
depends on its own input only (not on what other robots solved before), so a fleet can
share them and the simulator's parallel and serial runs agree."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from ommp_ros1.local_planner import nlp as nlpmod
from ommp_ros1.local_planner.model import discrete_dynamics
from ommp_ros1.local_planner.nlp import LocalNlp, empty_input

N = 15


def crossing_input(config):
    """The robot at 1 m/s heading +x along y = 0; a neighbour crosses x = 1.5 at 1 m/s."""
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
    """A coasting roll-out from q0 (zero accelerations)."""
    F = discrete_dynamics(config.model, config.horizon.step_s)
    x = [q0]
    for _ in range(N):
        x.append(np.asarray(F(x[-1], [0.0, 0.0])).ravel())
    return np.array(x), np.zeros((N, 2))


def _other_input(config):
    """A different problem: faster start, the neighbour crossing from the other side."""
    data = crossing_input(config)
    data.q0 = np.array([0.0, 0.0, 1.8, 1.6, 0.1])
    data.obs[0, :, 1] *= -1.0
    data.b_prev[0] = np.hypot(*data.obs[0, 0]) - data.d0[0]
    return data


def test_same_key_shares_one_built_solver(config):
    a, b = LocalNlp(config, 2, "fatrop", 0), LocalNlp(config, 2, "fatrop", 0)
    assert a.params is b.params and a.solver is b.solver  # built once
    assert LocalNlp(config, 2, "ipopt", 0).solver is LocalNlp(config, 2, "ipopt", 0).solver
    assert LocalNlp(config, 5, "fatrop", 0).params is not a.params
    other = dataclasses.replace(config, weights=dataclasses.replace(config.weights, path=50.0))
    assert LocalNlp(other, 2, "fatrop", 0).params is not a.params


def test_unused_solvers_are_freed(config):
    key_config = dataclasses.replace(config, weights=dataclasses.replace(config.weights, effort=0.07))
    nlp = LocalNlp(key_config, 0, "fatrop", 0)
    assert (key_config, 0, "fatrop", 0) in nlpmod._SHARED
    del nlp
    assert (key_config, 0, "fatrop", 0) not in nlpmod._SHARED


def soft_input(config):
    """The crossing with its neighbour as a soft slot: the CBF rows get two infinite bounds."""
    data = crossing_input(config)
    data.hard[0], data.omega[0] = False, 5.0
    return data


@pytest.mark.parametrize("name", ["fatrop", "ipopt"])
def test_a_solve_does_not_depend_on_earlier_solves_of_others(config, name):
    hard, soft, other = crossing_input(config), soft_input(config), _other_input(config)
    x, u = warm(config, hard.q0)
    xo, uo = warm(config, other.q0)
    alone = LocalNlp(config, 2, name, 0).solve(soft, x, u)
    robot_1, robot_2 = LocalNlp(config, 2, name, 0), LocalNlp(config, 2, name, 0)
    robot_2.solve(hard, x, u)  # other robots solve first, with the slot hard (its rows get multipliers:
    # with two infinite bounds on the soft rows, fatrop would keep them and answer differently)
    robot_2.solve(other, xo, uo)
    after = robot_1.solve(soft, x, u)
    assert alone.success and after.success
    assert after.iterations == alone.iterations
    np.testing.assert_array_equal(after.states, alone.states)
    np.testing.assert_array_equal(after.controls, alone.controls)


def test_infinite_limit_has_no_wall_time_stop(config):
    opts = nlpmod._solver_options("ipopt", [], config)
    assert opts["ipopt"]["max_wall_time"] == config.horizon.solve_time_limit_s
    free = dataclasses.replace(config, horizon=dataclasses.replace(config.horizon, solve_time_limit_s=math.inf))
    opts = nlpmod._solver_options("ipopt", [], free)
    assert "max_wall_time" not in opts["ipopt"]
    assert opts["ipopt"]["max_iter"] == config.solver.max_iter
