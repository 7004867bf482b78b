"""Fallback, braking and the 200 Hz wheel command source."""
from __future__ import annotations

import numpy as np
import pytest

from ommp_ros1.local_planner.controller import (WheelCommandSource, braking_plan, brake_speeds, solve_state,
                                                fallback_plan, plan_from_speeds)
from ommp_ros1.local_planner.plan import BRAKING, FALLBACK, SOLVED

DT = 1.0 / 200


def _commands(source, t0, t1):
    ts = np.arange(t0, t1, DT)
    return ts, np.array([source.command(t) for t in ts])


def _within_limits(v, config):
    lim = config.limits
    assert np.max(np.abs(v)) <= lim.wheel_speed_mps + 1e-9
    assert np.max(np.abs(np.diff(v, axis=0))) / DT <= lim.wheel_accel_mps2 + 1e-6


def test_brake_speeds_keep_the_turn_and_the_limit():
    v = brake_speeds(np.array([2.0, 1.0]), np.linspace(0, 2, 401), 1.5)
    np.testing.assert_allclose(v[:, 1] * 2.0, v[:, 0])  # same ratio: same turning radius
    assert np.all(v[-1] == 0) and np.max(-np.diff(v[:, 0])) / 0.005 <= 1.5 + 1e-9


def test_braking_plan_stops_within_limits(config):
    plan = braking_plan(0.0, np.array([0, 0, 1.8, 1.2, 0.0]), config)
    assert plan.status == BRAKING
    assert np.all(plan.states[-1, 2:4] == 0)
    assert np.max(np.abs(plan.controls)) <= config.limits.wheel_accel_mps2 + 1e-9


def test_fallback_follows_the_rest_then_brakes(config):
    times = np.arange(16) * 0.1
    speeds = np.column_stack([np.full(16, 1.5), np.full(16, 1.5)])
    prev = plan_from_speeds(times, np.zeros(5), speeds, config, SOLVED)
    fb = fallback_plan(prev, 0.5, prev.states[5], config, "test")
    assert fb.status == FALLBACK and fb.times[0] == 0.5
    assert fb.wheel_speeds(1.0) == pytest.approx((1.5, 1.5))  # still the previous plan
    assert fb.wheel_speeds(fb.end_time)[0] < 1.5  # braking after its end
    assert np.max(np.abs(fb.controls)) <= config.limits.wheel_accel_mps2 + 1e-9
    np.testing.assert_allclose(fb.states[0, :2], prev.states[5, :2])


def test_source_brakes_past_the_plan_and_limits_jumps(config):
    source = WheelCommandSource(config)
    times = np.arange(16) * 0.1
    plan = plan_from_speeds(times, np.zeros(5), np.full((16, 2), 2.0), config, SOLVED)
    source.set_plan(plan)
    _, v = _commands(source, 0.0, 4.0)  # the plan starts at 2 m/s: ramp, then brake after 1.5 s
    _within_limits(v, config)
    assert np.all(v[-1] == 0.0)


def test_stop_brakes_from_the_last_command(config):
    source = WheelCommandSource(config)
    plan = plan_from_speeds(np.arange(16) * 0.1, np.zeros(5),
                            np.column_stack([np.linspace(0, 1.5, 16)] * 2), config, SOLVED)
    source.set_plan(plan)
    _, v1 = _commands(source, 0.0, 1.0)
    source.stop(1.0, "odometry stale")
    _, v2 = _commands(source, 1.0, 3.0)
    _within_limits(np.vstack([v1, v2]), config)
    assert source.plan.reason == "odometry stale" and np.all(v2[-1] == 0)


def test_solve_state_starts_from_the_commanded_speeds_at_the_pose_reached_meanwhile(config):
    measured = np.array([1.0, 2.0, 2.0, 2.0, 0.0])  # odometry 0.05 s old, lagging a braking command
    q = solve_state(measured, 0.05, np.array([1.85, 1.85]), config)
    np.testing.assert_allclose(q, [1.1, 2.0, 1.85, 1.85, 0.0], atol=1e-9)


def test_solve_state_trusts_the_measurement_when_the_base_does_not_follow(config):
    stuck = np.array([1.0, 2.0, 0.0, 0.0, 0.0])  # commanded 1 m/s, the base stands (blocked, e-stop)
    np.testing.assert_allclose(solve_state(stuck, 0.0, np.array([1.0, 1.0]), config), stuck)
    np.testing.assert_allclose(solve_state(stuck, 5.0, None, config), stuck)  # a stale age moves nothing at rest
    moving = np.array([0.0, 0.0, 1.0, 1.0, 0.0])
    assert solve_state(moving, 5.0, None, config)[0] == pytest.approx(0.2)  # the age is clamped to 0.2 s


def test_plan_from_speeds_integrates_like_the_scalar_model(config):
    """The vectorised roll-out equals substep-by-substep ``model.simulate`` (what it replaced)."""
    from ommp_ros1.local_planner.controller import _SUBSTEPS
    from ommp_ros1.local_planner.model import simulate
    rng = np.random.default_rng(3)
    times = 0.1 * np.arange(16)
    for _ in range(50):
        speeds = rng.uniform(-2, 2, size=(16, 2))
        state = np.array([*rng.uniform(-5, 5, 2), 0.0, 0.0, rng.uniform(-3, 3)])
        plan = plan_from_speeds(times, state, speeds, config, FALLBACK)
        q = state.copy()
        for k in range(15):
            for i in range(_SUBSTEPS):
                mid = speeds[k] + (speeds[k + 1] - speeds[k]) * (i + 0.5) / _SUBSTEPS
                q = simulate(q, mid[0], mid[1], 0.1 / _SUBSTEPS, config.model)
            np.testing.assert_allclose(plan.states[k + 1, [0, 1, 4]], q[[0, 1, 4]], atol=1e-9)
