"""Braking room from the first matching points (``barrier.braking_room_steps``, beyond the paper).

warehouse-16 seed 0 (README "Fleet safety"): a lower robot reversed at 1.7 m/s
0.8 m behind a higher one, counting on it to drive on; the higher one replanned,
failed a solve and braked, and the two stopped 0.42 m apart (0.28 m deep). With
the rows, a plan keeps, from its next matching point, the room to stop d0 short
of where a robot ahead would stop if it braked now.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from ommp_ros1.local_planner.controller import braking_plan
from ommp_ros1.local_planner.guard import braking_room
from ommp_ros1.local_planner.plan import SOLVED
from ommp_ros1.local_planner.planner import LocalPlanner
from ommp_ros1.local_planner.priority import TrajectoryObstacle
from ommp_ros1.local_planner.reference import ReferencePath

PATH = ReferencePath.from_arrays([[0.0, 0.0], [30.0, 0.0]])
ME = np.array([0.0, 0.0, 2.0, 2.0, 0.0])


def leader(config, gap, speed=1.5):
    """A higher robot ``gap`` m ahead on the path, driving on at ``speed`` m/s."""
    times = np.linspace(0.0, 1.5, 16)
    xy = np.column_stack([gap + speed * times, np.zeros_like(times)])
    state0 = np.array([gap, 0.0, speed, speed, 0.0])
    return TrajectoryObstacle("lead", times, xy, config.model.robot_radius_m, 100.0, state0=state0)


SLACK_M = 0.01 + 1e-4  # a row may lose 1 cm a period (``guard.ROOM_SLACK_M``)


def d0(config):
    return 2 * config.model.robot_radius_m + config.barrier.margin_m


def with_rows(config, steps):
    return replace(config, barrier=replace(config.barrier, braking_room_steps=steps),
                   horizon=replace(config.horizon, solve_time_limit_s=10.0))  # logic, not speed


def room_after_both_brake(config, plan, lead, k=1):
    """Distance [m] from where the leader stops braking now to the segment this robot covers
    braking from matching point k."""
    speed = lead.state0[2]
    them = lead.state0[:2] + [speed * speed / (2 * config.limits.wheel_accel_mps2), 0.0]
    return braking_room(config, plan.states[k], them)


@pytest.mark.parametrize("steps", [1, 0])
def test_a_follower_keeps_room_to_stop_if_the_robot_ahead_brakes_now(config, steps):
    config = with_rows(config, steps)
    lead = leader(config, gap=1.4)  # braking now, both would stop 0.82 m apart
    plan = LocalPlanner(config, None, robot_id="me").step(0.0, ME, PATH, [lead])
    assert plan.status == SOLVED
    if steps:
        assert room_after_both_brake(config, plan, lead) >= d0(config) - SLACK_M
    else:  # the CBF and the terminal room alone: it drives on at full speed, 0.62 m
        assert room_after_both_brake(config, plan, lead) < d0(config) - 0.02


def test_a_robot_already_too_close_brakes_and_loses_no_more_than_the_slack(config):
    config = with_rows(config, 1)
    lead = leader(config, gap=1.2)
    before = room_after_both_brake(config, braking_plan(0.0, ME, config), lead, k=0)
    plan = LocalPlanner(config, None, robot_id="me").step(0.0, ME, PATH, [lead])
    assert plan.status == SOLVED
    after = room_after_both_brake(config, plan, lead)
    assert before < d0(config) and after >= before - SLACK_M


def binds(config, speed, stops_after_s=np.inf):
    """Whether a higher robot 4 m ahead (0.8 m aside), driving at ``speed`` m/s along -x (head-on
    if > 0) and stopping after ``stops_after_s``, gets braking_room rows."""
    config = with_rows(config, 1)
    times = np.linspace(0.0, 1.5, 16)
    xy = np.column_stack([4.0 - speed * np.minimum(times, stops_after_s), np.full_like(times, 0.8)])
    other = TrajectoryObstacle("other", times, xy, config.model.robot_radius_m, 100.0,
                               state0=np.array([4.0, 0.8, abs(speed), abs(speed), np.pi if speed > 0 else 0.0]))
    planner = LocalPlanner(config, None, robot_id="me")
    chosen = planner._obstacles(0.0, ME, 30.0, [other], [])
    data, _, _ = planner._input(0.0, ME, PATH, chosen, 0.0)
    assert data.hard[0]
    return bool(data.brakes[0])


def test_rows_bind_for_robots_that_drive_away_or_are_about_to_stop_not_head_on_or_parked(config):
    assert binds(config, -1.0)  # ahead, driving away
    assert binds(config, 1.0, stops_after_s=1.0)  # head-on but braking to rest
    assert not binds(config, 1.0)  # head-on, driving on: its own guard keeps clear of this robot
    assert not binds(config, 0.0)  # parked: the CBF keeps clear of it



def test_braking_room_is_the_braking_plans_stopping_segment(config):
    """The rows' braking distance is the one the controller brakes in (straight, equal wheels;
    ``braking_plan``, sampled at the matching instants, stops up to 2 mm farther)."""
    for v in (0.5, 1.2, 2.0, -1.5):
        state = np.array([1.0, 2.0, v, v, 0.3])
        stop = braking_plan(0.0, state, config).states[-1, :2]
        assert braking_room(config, state, stop) == pytest.approx(0.0, abs=0.003)
        assert braking_room(config, state, state[:2]) == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("steps", [-1, 16])
def test_a_step_count_outside_the_horizon_is_refused(config, steps):
    with pytest.raises(ValueError, match="braking_room_steps"):
        replace(config, barrier=replace(config.barrier, braking_room_steps=steps)).validate()


def test_the_nlp_rows_are_the_numeric_braking_room(config):
    """``guard.braking_room`` (which sets room0) and the NLP's rows compute the same margin."""
    config = with_rows(config, 1)
    lead = leader(config, gap=1.4)
    planner = LocalPlanner(config, None, robot_id="me")
    chosen = planner._obstacles(0.0, ME, 30.0, [lead], [])
    data, warm_x, warm_u = planner._input(0.0, ME, PATH, chosen, 0.0)
    nlp = planner.solver(len(chosen), config.solver.name)
    rows = np.asarray(nlp._constraints(nlp._pack(warm_x, warm_u), nlp.params.pack(data))).ravel()[nlp._rows["room"]]
    expected = braking_room(config, warm_x[1], data.stop_xy[0]) - data.d0[0] - data.room0[0]
    assert data.brakes[0] and rows[0, 0] == pytest.approx(expected, abs=1e-6)
