"""The local planner's solve figures on LocalTrajectory, and its period clock (no master)."""
from __future__ import annotations

import importlib

import numpy as np
import pytest

rospy = pytest.importorskip("rospy")

from ommp_ros1.local_planner.plan import LocalPlan  # noqa: E402

PERIOD = 0.05



@pytest.fixture(scope="module")
def conv(msgs):
    return importlib.import_module("ommp_ros1.ros.local_planner_conv")


@pytest.fixture(scope="module")
def node(msgs):
    return importlib.import_module("ommp_ros1.ros.local_planner_node")


def plan(status="solved", **extra):
    times = 10.0 + 0.1 * np.arange(4)
    states = np.column_stack([times - 10.0, np.zeros(4), np.ones(4), np.ones(4), np.zeros(4)])
    return LocalPlan(times, states, np.zeros((3, 2)), status, solve_time_s=0.0042, solver="fatrop",
                     weight=5.0, extra=extra)


def test_plan_to_msg_carries_the_solve_figures(msgs, conv):
    msg = conv.plan_to_msg(plan(cpu_s=0.0031), "r0", 0.35, "map")
    assert (msg.status, msg.solver, msg.solver_status) == (msgs.LocalTrajectory.SOLVED, "fatrop", "")
    assert msg.solve_time == pytest.approx(0.0042) and msg.cpu_time == pytest.approx(0.0031)
    assert msg.header.stamp.to_sec() == pytest.approx(10.0) and msg.points[-1].t == pytest.approx(0.3)
    assert (msg.cycle_time, msg.missed_periods, msg.period) == (0.0, 0, 0.0)  # the node's to set


def test_the_solvers_return_status_is_kept(msgs, conv):
    p = LocalPlan(np.array([0.0, 0.1]), np.zeros((2, 5)), np.zeros((1, 2)), "fallback", 0.3, "fatrop",
                  "solve late (300 ms)", extra={"status": "1", "cpu_s": 0.1})
    msg = conv.plan_to_msg(p, "r0", 0.35, "map")
    assert (msg.status, msg.solver_status, msg.cpu_time) == (msgs.LocalTrajectory.FALLBACK, "1", 0.1)


@pytest.mark.parametrize("status, name", [("fallback", "FALLBACK"), ("braking", "BRAKING"),
                                          ("evading", "EVADING")])
def test_each_plan_status_has_its_constant(msgs, conv, status, name):
    assert conv.plan_status(status) == getattr(msgs.LocalTrajectory, name)


def test_an_unknown_plan_status_is_named(conv):
    with pytest.raises(ValueError, match="local plan status 'dancing' unknown; known: solved"):
        conv.plan_status("dancing")


def test_on_time_periods_keep_their_grid(node):
    clock = node.PeriodClock(PERIOD)
    starts = [100.0, 100.051, 100.1005, 100.17]  # the last woke 20 ms late
    dues = [clock.start(t) for t in starts]
    assert dues == pytest.approx([100.0, 100.05, 100.1, 100.15])
    assert clock.take_missed() == 0


def test_a_callback_after_a_whole_period_counts_the_missed_ones_and_restarts_the_grid(node):
    clock = node.PeriodClock(PERIOD)
    clock.start(100.0)
    assert clock.start(100.16) == pytest.approx(100.16)  # due 100.05: 110 ms behind -> 2 periods missed
    assert clock.take_missed() == 2 and clock.take_missed() == 0
    assert clock.start(100.21) == pytest.approx(100.21)


def test_an_early_callback_moves_the_grid(node):
    clock = node.PeriodClock(PERIOD)
    clock.start(100.03)  # the first callback woke late; rospy's grid is at 100.0
    assert clock.start(100.05) == pytest.approx(100.05)
    assert clock.start(100.1) == pytest.approx(100.1) and clock.take_missed() == 0


def test_late_s_is_the_start_beyond_one_period(node):
    clock = node.PeriodClock(PERIOD)
    dues = [clock.start(t) for t in (100.0, 100.06, 100.26)]  # on the grid, then 160 ms late
    assert clock.late_s(None, dues[0]) == 0.0
    assert clock.late_s(dues[0], dues[1]) == 0.0
    assert clock.late_s(dues[1], dues[2]) == pytest.approx(0.16)
