"""A small NLP problem shared by the NLP tests: a neighbour crossing ahead, and a coasting warm start."""
from __future__ import annotations

import numpy as np

from ommp_ros1.local_planner.model import discrete_dynamics
from ommp_ros1.local_planner.nlp import empty_input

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
