"""A robot that is not on a solved plan is avoided by the robots that outrank it (beyond the paper).

The paper lets the higher robot ignore the lower one; if the lower one's solves
fail, it brakes and cannot get out of the way, so the higher one must go around
(or wait) instead of driving into it.
"""
from __future__ import annotations

from dataclasses import replace

import pytest

from ommp_ros1.local_planner import LocalPlannerConfig, controller
from ommp_ros1.local_planner.plan import LocalPlan
from ommp_ros1.sim.config import SimConfig
from ommp_ros1.sim.fleet import Fleet
from .simhelpers import scene

pytestmark = pytest.mark.slow


def braking_only(robot):
    """Replace ``robot``'s local planner by one whose every solve fails (it brakes where it is)."""
    config = robot.planner.config

    def step(now, state, reference, neighbours=(), obstacles=()):
        plan = controller.braking_plan(now, state, config, "injected failure")
        return LocalPlan(plan.times, plan.states, plan.controls, plan.status, reason=plan.reason,
                                    weight=reference.remaining(state[:2]))

    robot.planner.step = step


def test_a_braking_lower_robot_is_not_hit():
    # "high" (12 m to go) drives along y = 2 through where "low" (1 m to go, so lower) stands braking.
    scenario = scene("stalled", 14.0, 4.0, [], [("high", (1.0, 2.0, 0.0), (13.0, 2.0, 0.0)),
                                                 ("low", (6.0, 2.0, 0.0), (7.0, 2.0, 0.0))])
    lcfg = LocalPlannerConfig()
    lcfg = replace(lcfg, barrier=replace(lcfg.barrier, off_plan_outranks=True))
    fleet = Fleet(scenario, SimConfig(max_time_s=25.0, stall_time_s=10.0), local_config=lcfg)
    braking_only(fleet.by_id["low"])
    result = fleet.run()
    assert not result.safety.collisions, result.safety.collisions[:3]
    assert result.safety.min_separation_m >= 2 * scenario.robot_radius - 1e-3
    assert fleet.by_id["low"].fallbacks > 0  # it really was off a solved plan
    assert fleet.by_id["high"].arrived_at is not None  # it went round (the run then stops: low is stuck)
