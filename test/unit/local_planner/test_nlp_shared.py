"""Solvers shared by every LocalNlp of one configuration: built once, and a solve's answer
depends on its own input only (not on what other robots solved before), so a fleet can
share them and the simulator's parallel and serial runs agree."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from ommp_ros1.local_planner import nlp as nlpmod
from ommp_ros1.local_planner.solvers import solver_options
from ommp_ros1.local_planner.nlp import LocalNlp

from nlphelpers import crossing_input, warm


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


def test_both_solvers_of_a_key_share_one_formulation(config):
    fatrop, ipopt = LocalNlp(config, 2, "fatrop", 0), LocalNlp(config, 2, "ipopt", 0)
    assert fatrop.params is ipopt.params and fatrop._constraints is ipopt._constraints
    assert fatrop.solver is not ipopt.solver
    assert LocalNlp(config, 5, "ipopt", 0).params is not fatrop.params


def test_unused_solvers_are_freed(config):
    key_config = dataclasses.replace(config, weights=dataclasses.replace(config.weights, effort=0.07))
    nlp = LocalNlp(key_config, 0, "fatrop", 0)
    assert (key_config, 0, "fatrop", 0) in nlpmod._SHARED
    assert (key_config, 0, 0) in nlpmod._PROBLEMS
    del nlp
    assert (key_config, 0, "fatrop", 0) not in nlpmod._SHARED
    assert (key_config, 0, 0) not in nlpmod._PROBLEMS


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
    opts = solver_options("ipopt", [], config)
    assert opts["ipopt"]["max_wall_time"] == config.horizon.solve_time_limit_s
    free = dataclasses.replace(config, horizon=dataclasses.replace(config.horizon, solve_time_limit_s=math.inf))
    opts = solver_options("ipopt", [], free)
    assert "max_wall_time" not in opts["ipopt"]
    assert opts["ipopt"]["max_iter"] == config.solver.max_iter
