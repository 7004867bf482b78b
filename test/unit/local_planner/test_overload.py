"""Beyond the paper: a robot whose solves stall drives at most overload.speed_mps for a while.

A slow machine is simulated by adding to each solve's measured wall time, so the
tests do not depend on how fast this one is.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from ommp_ros1.local_planner.config import without_time_limit
from ommp_ros1.local_planner.plan import SOLVED
from ommp_ros1.local_planner.planner import LocalPlanner
from ommp_ros1.local_planner.reference import ReferencePath

PATH = ReferencePath.from_arrays([[0, 0], [40, 0]])
CRUISING = np.array([0.0, 0.0, 1.8, 1.8, 0.0])
AT_REST = np.array([0.0, 0.0, 0.0, 0.0, 0.0])


class SlowPlanner(LocalPlanner):
    """Every solve takes ``extra_s`` longer on the wall clock (a loaded computer)."""

    extra_s = 0.12  # a stall (over overload.stall_s) within the 200 ms limit: driven, but stalling

    def _solve(self, *args):
        result, used, relaxed = super()._solve(*args)
        result.solve_time_s += self.extra_s
        return result, used, relaxed


def drive(planner, state, steps, t0=0.0):
    """Plans of ``steps`` periods, the robot following each plan exactly for one period."""
    plans = []
    for k in range(steps):
        plan = planner.step(t0 + 0.05 * k, state, PATH)
        plans.append(plan)
        state = np.array([*plan.positions(np.array([plan.times[0] + 0.05]))[0],
                          *plan.wheel_speeds(plan.times[0] + 0.05), plan.states[0, 4]])
    return plans


def test_an_overloaded_robot_slows_to_the_cap_within_its_acceleration_limit(config):
    plans = drive(SlowPlanner(config, robot_id="r1"), CRUISING, 30)
    cap, accel = config.overload.speed_mps, config.limits.wheel_accel_mps2
    assert plans[0].reason == ""  # no solve had overrun yet
    for plan in plans[1:]:
        assert plan.status == SOLVED and plan.reason.startswith("overloaded")
        assert np.all(np.abs(np.diff(plan.states[:, 2:4], axis=0)) <= accel * config.horizon.step_s + 1e-6)
    assert np.max(np.abs(plans[-1].states[1:, 2:4])) <= cap + 1e-6  # [0] is the measured state


def test_an_overloaded_robot_at_rest_never_drives_faster_than_the_cap(config):
    plans = drive(SlowPlanner(config, robot_id="r1"), AT_REST, 20)
    assert max(np.max(np.abs(p.states[:, 2:4])) for p in plans[1:]) <= config.overload.speed_mps + 1e-6
    assert plans[-1].states[-1, 0] > plans[1].states[-1, 0]  # it still moves on


def test_a_robot_on_time_is_not_capped(config):
    plans = drive(LocalPlanner(config, robot_id="r1"), AT_REST, 20)
    assert all(p.reason == "" for p in plans)
    assert np.max(np.abs(plans[-1].states[:, 2:4])) > 1.5


def test_the_cap_lifts_hold_s_after_the_last_stall(config):
    planner = SlowPlanner(config, robot_id="r1")
    drive(planner, AT_REST, 10)  # the last stall at t = 0.45 s
    planner.extra_s = 0.0
    plans = drive(planner, AT_REST, 60, t0=0.5)
    capped = [p.times[0] for p in plans if p.reason.startswith("overloaded")]
    assert capped[0] == pytest.approx(0.5) and capped[-1] < 0.45 + config.overload.hold_s
    assert capped[-1] > 0.45 + config.overload.hold_s - 0.06  # held to the end, then lifted
    assert np.max(np.abs(plans[-1].states[:, 2:4])) > 1.0


def test_the_simulators_deterministic_budget_never_counts_overruns(config):
    sim = without_time_limit(config)
    plans = drive(SlowPlanner(sim, robot_id="r1"), AT_REST, 20)
    assert all(p.reason == "" for p in plans)


@pytest.mark.parametrize("speed", [0.0])
def test_a_zero_cap_turns_the_rule_off(config, speed):
    off = replace(config, overload=replace(config.overload, speed_mps=speed))
    plans = drive(SlowPlanner(off, robot_id="r1"), AT_REST, 20)
    assert all(p.reason == "" for p in plans) and np.max(np.abs(plans[-1].states[:, 2:4])) > 1.5
