"""Algorithm 3 in the simulator for a stalled robot: its plans are not taken at their word (T_opti),
and it asks for a new path however near its goal."""
from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from ommp_ros1.global_planner import GlobalPlannerConfig
from ommp_ros1.local_planner.config import LocalPlannerConfig
from ommp_ros1.local_planner.plan import SOLVED, LocalPlan
from ommp_ros1.local_planner.reference import ReferencePath
from ommp_ros1.sim.config import SimConfig
from ommp_ros1.sim.fleet import Fleet


def _robot(max_pace):
    """At x = 0 on a straight 20 m path, its last plan claiming 1.5 m in 1.5 s."""
    times = 0.1 * np.arange(16)
    states = np.column_stack([np.linspace(0, 1.5, 16), np.zeros(16), np.ones(16), np.ones(16), np.zeros(16)])
    plan = LocalPlan(times, states, np.zeros((15, 2)), SOLVED)
    trigger = SimpleNamespace(max_pace_mps=max_pace)
    path = ReferencePath.from_arrays([[0, 0], [20, 0]])
    return SimpleNamespace(last_plan=plan, reference=path, lane=path, xy=np.zeros(2),
                           planner=SimpleNamespace(trigger=trigger))


@pytest.mark.parametrize("bound, pace", [(None, 1.0), (0.2 / 3.0, 0.2 / 3.0)])
def test_t_opti_takes_the_plans_pace_unless_a_stall_bounds_it(bound, pace):
    fleet = SimpleNamespace(local_config=LocalPlannerConfig(), global_config=GlobalPlannerConfig())
    t_opti, pred = Fleet._optimised_time(fleet, _robot(bound), 20.0)
    assert pred == pytest.approx(4.5)  # the horizon's reach at 2 m/s + forward_search_m
    assert t_opti == pytest.approx(pred / pace)


@pytest.mark.parametrize("max_pace, asked", [(None, False), (0.05, True)])
def test_near_its_goal_only_a_stalled_robot_asks_for_a_new_path(max_pace, asked):
    """2 m from its goal (under replan_min_remaining_m): a common-set flag is not worth a detour, a
    stall is (behind a robot parked on its way, nothing else moves it)."""
    trigger = SimpleNamespace(max_pace_mps=max_pace, reason="why")
    robot = SimpleNamespace(id="r17", last_request=-math.inf, weight=lambda: 2.0,
                            planner=SimpleNamespace(trigger=trigger))
    fleet = SimpleNamespace(config=SimConfig(), _pending={}, now=10.0)
    assert SimConfig().replan_min_remaining_m > 2.0
    Fleet._request_replan(fleet, robot)
    assert ("r17" in fleet._pending) == asked
