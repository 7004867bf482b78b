"""A fleet that cannot move on stops as deadlocked, naming who is stuck and where."""
from __future__ import annotations

import pytest

from ommp_ros1.sim.config import SimConfig
from ommp_ros1.sim.fleet import Fleet
from ommp_ros1.sim.metrics import build_summary
from .simhelpers import parked_in_lane

pytestmark = pytest.mark.slow


def test_blocked_lane_is_reported_as_a_deadlock_long_before_max_time():
    result = Fleet(parked_in_lane(), SimConfig(stall_time_s=4.0, max_time_s=60.0)).run()
    assert result.stop_reason == "deadlock"
    assert result.end_time_s < 30.0
    stuck = {r["id"]: r for r in result.deadlock["robots"]}
    assert list(stuck) == ["low"]  # the parked robot arrived; only "low" is stuck
    assert 4.0 < stuck["low"]["x"] < 6.0 and abs(stuck["low"]["y"] - 0.7) < 0.2  # behind the parker
    assert stuck["low"]["idle_s"] >= 4.0
    assert not result.safety.collisions
    summary = build_summary(result)
    assert summary["deadlock"] == result.deadlock and summary["makespan_s"] is None
    assert [r["reached"] for r in summary["robots"]] == [False, True]
