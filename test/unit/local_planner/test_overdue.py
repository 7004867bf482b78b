"""An overdue plan: the 200 Hz command source slows the robot along its last plan (controller doc)."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from ommp_ros1.local_planner.controller import WheelCommandSource, fallback_plan, plan_from_speeds
from ommp_ros1.local_planner.model import simulate
from ommp_ros1.local_planner.plan import FALLBACK, OVERDUE, SOLVED

DT = 1.0 / 200


def _curve(config, t0=0.0, v=(2.0, 1.6), steps=16):
    """A plan at constant wheel speeds ``v`` (a circle arc), from the origin at rest speed v."""
    times = t0 + np.arange(steps) * 0.1
    return plan_from_speeds(times, np.array([0.0, 0.0, v[0], v[1], 0.0]), np.tile(v, (steps, 1)), config, SOLVED)


def _drive(source, state, t0, t1, config):
    """Commands from t0 to t1 applied to the model: (times, commands (n, 2), states (n + 1, 5))."""
    ts = np.arange(t0, t1, DT)
    cmds, states = [], [np.array(state, dtype=float)]
    for t in ts:
        cmd = source.command(t)
        cmds.append(cmd)
        states.append(simulate(states[-1], cmd[0], cmd[1], DT, config.model))
    return ts, np.array(cmds), np.array(states)


def _off_path(points, plan, config):
    """Largest distance [m] of ``points`` from the circle ``plan`` drives (its constant turn)."""
    v_r, v_l = plan.states[0, 2:4]
    radius = 0.5 * config.model.axle_track_m * (v_r + v_l) / (v_r - v_l)
    centre = np.array([0.0, radius])  # heading 0 at the origin, turning left
    return float(np.max(np.abs(np.hypot(*(points[:, :2] - centre).T) - radius)))


@pytest.fixture
def realtime(config):
    return WheelCommandSource(config, realtime=True)


def test_on_time_plans_are_followed_at_full_speed(realtime, config):
    plan = _curve(config)
    realtime.set_plan(plan)
    _, cmds, _ = _drive(realtime, plan.states[0], 0.0, 0.14, config)
    np.testing.assert_allclose(cmds, np.tile([2.0, 1.6], (len(cmds), 1)))
    assert not realtime.overdue(0.14)


def test_an_overdue_plan_slows_to_the_cap_along_its_path(realtime, config):
    plan = _curve(config)
    realtime.set_plan(plan)
    ts, cmds, states = _drive(realtime, plan.states[0], 0.0, 1.4, config)
    cap = config.overload.speed_mps
    assert realtime.overdue(0.2)
    assert np.max(np.abs(np.diff(cmds, axis=0))) / DT <= config.limits.wheel_accel_mps2 + 1e-6
    assert np.max(cmds[ts > 1.2]) == pytest.approx(cap, abs=1e-6)  # 2 -> 0.5 m/s at 1.5 m/s^2: 1 s
    np.testing.assert_allclose(cmds[:, 1] / cmds[:, 0], 0.8)  # both wheels scaled together
    assert _off_path(states, plan, config) < 1e-3  # the plan's own circle


def test_an_overdue_plan_is_not_followed_backwards(realtime, config):
    plan = _curve(config, v=(-1.0, -0.8))  # reversing on an arc
    realtime.set_plan(plan)
    ts, cmds, states = _drive(realtime, plan.states[0], 0.0, 1.4, config)
    assert np.max(np.abs(np.diff(cmds, axis=0))) / DT <= config.limits.wheel_accel_mps2 + 1e-6
    assert np.all(cmds[ts > 0.15 + 1.0 / 1.5 + 0.02] == pytest.approx(0.0, abs=1e-9))  # braked to rest
    assert np.all(cmds <= 0.0)  # never driven forwards either
    np.testing.assert_allclose(cmds[np.any(cmds != 0.0, axis=1), 1] / cmds[np.any(cmds != 0.0, axis=1), 0], 0.8)
    assert _off_path(states, plan, config) < 1e-3  # braking on the plan's own circle
    forecast = realtime.overdue_plan(1.4, states[-1])
    assert np.all(forecast.states[:, 2:4] == pytest.approx(0.0, abs=1e-9))  # what it says it does


def test_after_the_blind_time_an_overdue_plan_is_braked_on_its_path(realtime, config):
    plan = _curve(config)
    realtime.set_plan(plan)
    overdue_at = 0.05 + config.overload.stall_s
    brake_at = overdue_at + config.overload.blind_s
    ts, cmds, states = _drive(realtime, plan.states[0], 0.0, brake_at + 0.6, config)
    assert np.max(cmds[(ts > overdue_at + 1.05) & (ts < brake_at - 0.01)]) == pytest.approx(0.5, abs=1e-6)
    assert np.max(np.abs(np.diff(cmds, axis=0))) / DT <= config.limits.wheel_accel_mps2 + 1e-6
    stopped = ts > brake_at + 0.5 / config.limits.wheel_accel_mps2 + 0.02  # 0.5 m/s braked at 1.5 m/s^2
    assert np.all(cmds[stopped] == pytest.approx(0.0, abs=1e-9))
    moving = np.any(cmds != 0.0, axis=1)
    np.testing.assert_allclose(cmds[moving, 1] / cmds[moving, 0], 0.8)  # braking on the same turn
    assert _off_path(states, plan, config) < 1e-3
    # the plan (1.5 s at 2 m/s) had 2.7 m left when it became overdue; driven blind: about 1.6 m
    assert np.hypot(*(states[-1, :2] - states[int(overdue_at / DT), :2])) < 1.7
    forecast = realtime.overdue_plan(ts[-1], states[-1])
    assert np.all(forecast.states[:, 2:4] == pytest.approx(0.0, abs=1e-9))


def test_the_forecast_of_an_overdue_plan_brakes_when_the_blind_time_runs_out(realtime, config):
    plan = _curve(config)
    realtime.set_plan(plan)
    _, _, states = _drive(realtime, plan.states[0], 0.0, 1.4, config)
    forecast = realtime.overdue_plan(1.4, states[-1])
    speed = np.abs(forecast.states[:, 2:4]).max(axis=1)
    braking_from = 0.05 + config.overload.stall_s + config.overload.blind_s
    assert speed[forecast.times < braking_from - 0.05].min() == pytest.approx(0.5, abs=1e-3)
    assert speed[-1] < speed[0] and speed[-1] == pytest.approx(0.0, abs=1e-9)


def test_without_a_wall_clock_the_plan_is_driven_as_planned(config):
    source = WheelCommandSource(config)  # the simulator's
    plan = _curve(config)
    source.set_plan(plan)
    ts, cmds, _ = _drive(source, plan.states[0], 0.0, 1.4, config)
    np.testing.assert_allclose(cmds, np.tile([2.0, 1.6], (len(cmds), 1)))
    assert not source.overdue(1.0) and source.overdue_plan(1.0, plan.states[0]) is None


def test_the_cap_off_means_no_slowing(config):
    off = replace(config, overload=replace(config.overload, speed_mps=0.0))
    source = WheelCommandSource(off, realtime=True)
    source.set_plan(_curve(config))
    _, cmds, _ = _drive(source, np.zeros(5), 0.0, 1.0, off)
    np.testing.assert_allclose(cmds, np.tile([2.0, 1.6], (len(cmds), 1)))


def test_lateness_counts_from_the_plans_arrival(realtime, config):
    plan = _curve(config)
    realtime.set_plan(plan, at=0.3)  # a solve that started at 0 and answered at 0.3 s
    assert not realtime.overdue(0.4) and realtime.overdue(0.46)


def test_a_fallback_meanwhile_does_not_restart_the_plan(realtime, config):
    plan = _curve(config)
    realtime.set_plan(plan)
    _drive(realtime, plan.states[0], 0.0, 0.6, config)
    slowed = realtime.command(0.6)
    realtime.set_plan(fallback_plan(plan, 0.6, plan.states[6], config, "late"), at=0.6)
    assert realtime.plan is plan
    assert max(realtime.command(0.605)) <= max(slowed) + 1e-9  # still slowing, not back to 2 m/s


def test_a_solved_plan_ends_the_slowing(realtime, config):
    realtime.set_plan(_curve(config))
    _drive(realtime, np.zeros(5), 0.0, 0.6, config)
    fresh = _curve(config, t0=0.6, v=(1.2, 1.0))  # the slowed speeds at 0.6 s are (1.33, 1.06)
    realtime.set_plan(fresh, at=0.6)
    assert realtime.plan is fresh and not realtime.overdue(0.7)
    _, cmds, _ = _drive(realtime, np.zeros(5), 0.6, 0.74, config)  # (it is overdue from 0.75 s)
    assert cmds[-1] == pytest.approx((1.2, 1.0), abs=1e-6)  # the fresh plan, reached at the limit


def test_the_forecast_is_what_the_robot_then_does(realtime, config):
    plan = _curve(config)
    realtime.set_plan(plan)
    _, _, states = _drive(realtime, plan.states[0], 0.0, 0.4, config)
    assert realtime.overdue_plan(0.1, states[20]) is None  # not overdue yet
    forecast = realtime.overdue_plan(0.4, states[-1])
    assert forecast.status == OVERDUE and "slowing" in forecast.reason
    np.testing.assert_allclose(forecast.states[0, :2], states[-1, :2])
    ts, _, later = _drive(realtime, states[-1], 0.4, forecast.end_time, config)
    at_knots = later[np.searchsorted(ts, forecast.times[1:-1]), :2]
    assert float(np.max(np.hypot(*(at_knots - forecast.states[1:-1, :2]).T))) < 0.02
    assert np.max(np.abs(forecast.states[:, 2:4])) <= 2.0 + 1e-9
    assert np.max(np.abs(forecast.controls)) <= config.limits.wheel_accel_mps2 + 1e-6


def test_the_forecast_brakes_past_the_plans_end(realtime, config):
    plan = _curve(config, steps=4)  # 0.3 s long: overdue at 0.15 s, ends at 0.3 s
    realtime.set_plan(plan)
    _, _, states = _drive(realtime, plan.states[0], 0.0, 0.5, config)
    forecast = realtime.overdue_plan(0.5, states[-1])
    assert np.all(forecast.states[-1, 2:4] == pytest.approx(0.0, abs=1e-9))
    assert forecast.status == OVERDUE and realtime.plan.status == SOLVED != FALLBACK


def test_a_stop_is_never_overdue(realtime, config):
    """Stale inputs or a map still loading: the robot brakes on purpose, and no solve is awaited."""
    realtime.set_plan(_curve(config))
    realtime.command(0.0)
    realtime.stop(0.05, "odometry stale")
    _drive(realtime, np.zeros(5), 0.05, 3.0, config)
    assert not realtime.overdue(3.0) and realtime.overdue_plan(3.0, np.zeros(5)) is None
