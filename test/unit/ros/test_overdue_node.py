"""The local planner node while a solve is overdue: its neighbours are told how it slows (no master)."""
from __future__ import annotations

import importlib
import math
import threading
from types import SimpleNamespace

import numpy as np
import pytest

rospy = pytest.importorskip("rospy")


@pytest.fixture
def node(msgs, monkeypatch):
    """A LocalPlannerNode without a master: clock, publishers and odometry stubbed."""
    module = importlib.import_module("ommp_ros1.ros.local_planner_node")
    from ommp_ros1.local_planner import LocalPlannerConfig, WheelCommandSource
    from ommp_ros1.local_planner.controller import plan_from_speeds
    rospy.rostime.set_rostime_initialized(True)  # header stamps from the wall clock
    clock = SimpleNamespace(now=100.0)
    monkeypatch.setattr(module.rospy, "get_time", lambda: clock.now)
    node = object.__new__(module.LocalPlannerNode)
    config = LocalPlannerConfig()
    node.config, node.robot_id, node.frame_id, node.lock = config, "r0", "map", threading.Lock()
    node.source, node.clock = WheelCommandSource(config, realtime=True), module.PeriodClock(0.05)
    node.state, node.odom_stamp = np.array([0.0, 0.0, 2.0, 2.0, 0.0]), 100.0
    node.sent = []
    node.pub_traj = node.pub_state = SimpleNamespace(publish=node.sent.append)
    node.last_traj_at = node.last_state_at = -math.inf
    node.last_state = msgs.RobotState(robot_id="r0", weight=12.0, status=msgs.RobotState.MOVING)
    times = 100.0 + 0.1 * np.arange(16)
    node.source.set_plan(plan_from_speeds(times, node.state, np.full((16, 2), 2.0), config, "solved"), 100.0)
    node.clock_at = clock
    node.control_started, node.map_pending, node.stopped_reason, node.reference = True, "", "", None
    return node


def test_before_its_map_is_ready_the_heartbeat_says_why(node, msgs):
    node.control_started, node.map_pending = False, "preparing the local NLP for the map"
    node.heartbeat()
    (state,) = node.sent
    assert state.status == msgs.RobotState.IDLE and state.message == "preparing the local NLP for the map"


def test_on_time_the_heartbeat_repeats_the_state_only(node, msgs):
    node.clock_at.now = 100.1
    node.heartbeat()
    assert [type(m).__name__ for m in node.sent] == ["RobotState"]
    assert node.sent[0].status == msgs.RobotState.MOVING


def test_overdue_the_heartbeat_forecasts_the_slowed_plan_and_says_so(node, msgs):
    for t in np.arange(100.0, 100.4, 0.005):  # the 200 Hz command thread
        node.source.command(t)
    node.clock_at.now = 100.4
    node.heartbeat()
    traj, state = node.sent
    assert traj.status == msgs.LocalTrajectory.OVERDUE and traj.weight == 12.0
    assert traj.solve_time == 0.0 and traj.period == pytest.approx(0.05)
    speeds = [p.v_right for p in traj.points]
    assert speeds[0] < 2.0 and any(v == pytest.approx(0.5) for v in speeds)  # slowing to the cap ...
    assert speeds[-1] < 0.5  # ... and braking once it has been overdue for overload.blind_s
    assert state.status == msgs.RobotState.STOPPED and "overdue" in state.message
