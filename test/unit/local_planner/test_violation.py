"""How far a solution breaks the hard constraints: what decides whether the planner takes it."""
from __future__ import annotations

import numpy as np

from ommp_ros1.local_planner.cylinders import segment_distance
from ommp_ros1.local_planner.nlp import NlpResult, empty_input
from ommp_ros1.local_planner.planner import LocalPlanner


def _oracle(data, states) -> float:
    """The checks one obstacle, one matching point and one set of half-planes at a time."""
    p, worst = states[:, :2], 0.0
    for j in np.nonzero(data.hard)[0]:
        rel = p - data.obs[j]
        gap = data.d0[j] - segment_distance(rel[:-1], rel[1:])
        worst = max(worst, float(np.max(gap)) - max(0.0, -float(data.b_prev[j])))
    for k in range(1, len(p)):
        for rows in (data.planes[k - 1], data.planes[k]):
            worst = max(worst, float(np.max(rows[:, 2] - rows[:, :2] @ p[k])))
        worst = max(worst, float(data.goal_line[:2] @ p[k] - data.goal_line[2]))
    return worst


def _case(config, rng, slots=5, sectors=6):
    n = config.horizon.matching_points
    data = empty_input(config, slots, sectors)
    states = np.zeros((n + 1, 5))
    states[:, 0] = np.linspace(0.0, 2.0, n + 1) + rng.normal(0, 0.05, n + 1)
    states[:, 1] = rng.normal(0, 0.05, n + 1)
    data.hard = rng.random(slots) < 0.6
    data.obs = rng.uniform(-1.0, 3.0, (slots, n + 1, 2))
    data.d0 = np.full(slots, 0.75)
    data.b_prev = rng.uniform(-0.3, 1.0, slots)
    normal = rng.normal(size=(n + 1, sectors, 2))
    data.planes = np.concatenate([normal / np.linalg.norm(normal, axis=2, keepdims=True),
                                  rng.uniform(-3.0, 0.2, (n + 1, sectors, 1))], axis=2)
    data.goal_line = np.array([1.0, 0.0, rng.uniform(1.5, 3.0)])
    return data, NlpResult(states, np.zeros((n, 2)), True, "0", 0.0, 0)


def test_violation_is_the_worst_of_every_hard_constraint_to_the_last_bit(config):
    planner, rng = LocalPlanner(config), np.random.default_rng(11)
    for _ in range(300):
        data, result = _case(config, rng)
        assert planner._violation(data, result) == _oracle(data, result.states)


def test_a_plan_through_a_hard_obstacle_violates_it_by_its_depth_beyond_where_it_starts(config):
    planner = LocalPlanner(config)
    data, result = _case(config, np.random.default_rng(0), slots=1, sectors=0)
    data.goal_line = np.array([0.0, 0.0, 1.0])  # inactive
    data.hard[:] = True
    data.obs[:] = [1.0, 0.3]  # the plan runs along y = 0 through x = 1: 0.3 m from the centre
    result.states[:, 1] = 0.0
    data.b_prev[:] = 1.0  # started clear: the whole depth counts
    assert planner._violation(data, result) == np.float64(0.75 - 0.3)
    data.b_prev[:] = -0.2  # started 0.2 m inside d0: only what goes deeper counts
    assert abs(planner._violation(data, result) - (0.75 - 0.3 - 0.2)) < 1e-12
    data.hard[:] = False
    assert planner._violation(data, result) == 0.0
