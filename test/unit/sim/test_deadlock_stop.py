"""A fleet that cannot move on stops as deadlocked, naming who is stuck and where.

The stuck robot is made stuck on purpose (its local planner only ever brakes),
so the test checks the detection and the report, whatever the planners do.
"""
from __future__ import annotations

import pytest

from ommp_ros1.local_planner import LocalPlanner, braking_plan
from ommp_ros1.sim.config import SimConfig
from ommp_ros1.sim.fleet import Fleet
from ommp_ros1.sim.metrics import build_summary

from .simhelpers import open_pair

pytestmark = pytest.mark.slow


@pytest.fixture
def a_never_moves(monkeypatch):
    real = LocalPlanner.step

    def step(self, now, state, reference, neighbours=(), obstacles=()):
        if self.robot_id == "a":
            return braking_plan(now, state, self.config, "held by the test")
        return real(self, now, state, reference, neighbours, obstacles)
    monkeypatch.setattr(LocalPlanner, "step", step)


def test_stuck_robot_stops_the_run_long_before_max_time(a_never_moves):
    result = Fleet(open_pair(), SimConfig(stall_time_s=3.0, max_time_s=60.0)).run()
    assert result.stop_reason == "deadlock"
    b = next(r for r in result.robots if r.id == "b")
    assert b.arrived_at is not None  # b went on; the run stopped the stall time after it arrived,
    assert result.end_time_s == pytest.approx(b.arrived_at + 3.0, abs=0.1)  # the last progress
    (stuck,) = result.deadlock["robots"]
    assert stuck["id"] == "a" and (stuck["x"], stuck["y"]) == (1.0, 1.0)  # where it stands
    assert stuck["idle_s"] >= 3.0
    summary = build_summary(result)
    assert summary["deadlock"] == result.deadlock and summary["makespan_s"] is None
    assert [r["reached"] for r in summary["robots"]] == [False, True]
