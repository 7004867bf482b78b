"""A relaxed retry that would end past the solve time limit is not started.

Over ROS, a failed solve's retries took 200-260 ms at a head-on encounter: both
robots drove their stale plans meanwhile and the late answers were dropped. Each
retry is assumed to take as long as the attempt before it (failed and converged
relaxed solves take a median 40 and 30 iterations).
"""
from __future__ import annotations

import math
import types
from dataclasses import replace

import numpy as np
import pytest

from ommp_ros1.local_planner import planner as planner_module
from ommp_ros1.local_planner.nlp import NlpResult
from ommp_ros1.local_planner.planner import LocalPlanner

N = 15


class FailingNlp:
    """Fails every solve after ``took_s`` on the fake clock ``clock``."""

    solver_name = "fatrop"

    def __init__(self, clock, took_s):
        self.clock, self.took_s, self.attempts = clock, took_s, []

    def solve(self, data, warm_x, warm_u):
        self.attempts.append(float(np.min(data.d0[data.hard], initial=np.inf)))
        self.clock.now += self.took_s
        return NlpResult(np.zeros((N + 1, 5)), np.zeros((N, 2)), False, "infeasible", self.took_s, 100)


@pytest.fixture
def clock(monkeypatch):
    fake = types.SimpleNamespace(now=0.0)
    fake.perf_counter = lambda: fake.now
    monkeypatch.setattr(planner_module, "time", fake)
    return fake


@pytest.mark.parametrize("limit_s, took_s, attempts", [
    (0.2, 0.08, 2),  # 0.16 s after two: a third would end at 0.24 s
    (0.2, 0.12, 1),  # a retry would end at 0.24 s
    (0.2, 0.05, 3),  # the whole chain fits
    (math.inf, 0.5, 3),  # the simulator's iteration budget: every retry
])
def test_a_retry_that_would_come_late_is_not_started(config, clock, limit_s, took_s, attempts):
    cfg = replace(config, horizon=replace(config.horizon, solve_time_limit_s=limit_s),
                  barrier=replace(config.barrier, relaxed_d0_factors=(0.5, 0.0)))
    planner = LocalPlanner(cfg, robot_id="r0")
    nlp = FailingNlp(clock, took_s)
    planner.solver = lambda slots, name: nlp
    data = types.SimpleNamespace(hard=np.array([True]), d0=np.array([0.75]), q0=np.zeros(5))
    planner._relaxed = lambda d, factor: types.SimpleNamespace(hard=d.hard, d0=d.d0 * factor)
    result, _, relaxed = planner._solve(data, None, None, 1)
    assert len(nlp.attempts) == attempts
    assert nlp.attempts == pytest.approx([0.75, 0.375, 0.0][:attempts])
    assert not result.success and not relaxed
    assert result.solve_time_s == pytest.approx(attempts * took_s)
