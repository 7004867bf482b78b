"""Closed loop against the ROS-free plant: goals, limits, separation, priority, fallback."""
from __future__ import annotations

import numpy as np
import pytest

from ommp_ros1.errors import InvalidState
from ommp_ros1.gridmap import GridMap
from ommp_ros1.local_planner import nlp as nlp_module
from ommp_ros1.local_planner.config import LocalPlannerConfig
from ommp_ros1.local_planner.plan import BRAKING, FALLBACK, SOLVED
from ommp_ros1.local_planner.planner import LocalPlanner
from ommp_ros1.local_planner.priority import TrajectoryObstacle
from ommp_ros1.local_planner.reference import ReferencePath
from ommp_ros1.local_planner.sim import FleetSim

TICK = 1.0 / 200  # the log's resolution (finer than the 10 ms the issue asks for)


def d0(config):
    return 2 * config.model.robot_radius_m + config.barrier.margin_m


def assert_within_limits(trace, config):
    lim = config.limits
    speeds = trace[:, 3:5]
    assert np.max(np.abs(speeds)) <= lim.wheel_speed_mps + 1e-6
    assert np.max(np.abs(np.diff(speeds, axis=0))) / TICK <= lim.wheel_accel_mps2 + 1e-6


def separation(a, b):
    return np.hypot(a.trace[:, 1] - b.trace[:, 1], a.trace[:, 2] - b.trace[:, 2])


def test_single_robot_reaches_its_goal_within_limits(config):
    sim = FleetSim(config)
    arc = np.linspace(-np.pi / 2, 0, 20)  # a smoothed corner of radius 1 m, as the global planner gives
    path = np.vstack([[[0, 0]], np.column_stack([3 + np.cos(arc), 1 + np.sin(arc)]), [[4, 3]]])
    robot = sim.add("r0", [0, 0, 0, 0, 0], path)
    sim.run(9.0)
    trace = robot.trace
    assert np.hypot(*(trace[-1, 1:3] - [4, 3])) <= 0.1
    assert np.max(np.abs(trace[-1, 3:5])) <= 0.05  # at rest
    assert_within_limits(trace, config)
    _, foot, _ = robot.reference.project(trace[:, 1:3])
    assert np.max(np.hypot(*(trace[:, 1:3] - foot).T)) < 0.15  # it stays near its path
    assert all(p.status == SOLVED for p in robot.plans)


@pytest.mark.parametrize("case", ["crossing", "head_on"])
def test_two_robots_never_come_closer_than_d0(config, case):
    sim = FleetSim(config)
    if case == "crossing":
        a = sim.add("a", [0, 0, 0, 0, 0], [[0, 0], [8, 0]])
        b = sim.add("b", [4, -4, 0, 0, np.pi / 2], [[4, -4], [4, 4]])
    else:
        a = sim.add("a", [0, 0, 0, 0, 0], [[0, 0], [10, 0]])
        b = sim.add("b", [10, 0, 0, 0, np.pi], [[10, 0], [0, 0]])
    sim.run(10.0)
    assert np.min(separation(a, b)) >= d0(config) - 1e-3
    for r in (a, b):
        assert np.hypot(*(r.trace[-1, 1:3] - r.reference.end)) <= 0.1
        assert_within_limits(r.trace, config)


def test_higher_priority_plan_is_unchanged_and_the_lower_one_yields(config):
    def run(robots):
        sim = FleetSim(config)
        out = {}
        if "high" in robots:  # the longer path: the larger weight
            out["high"] = sim.add("high", [0, 0, 0, 0, 0], [[0, 0], [12, 0]])
        if "low" in robots:  # alone, it would reach the crossing (5, 0) together with "high"
            out["low"] = sim.add("low", [5, -5, 0, 0, np.pi / 2], [[5, -5], [5, 3]])
        sim.run(6.0)
        return out

    alone_high, alone_low = run(["high"])["high"], run(["low"])["low"]
    both = run(["high", "low"])
    assert np.min(separation(alone_high, alone_low)) < d0(config)  # a real conflict
    np.testing.assert_array_equal(both["high"].trace, alone_high.trace)
    assert np.min(separation(both["high"], both["low"])) >= d0(config) - 1e-3

    def reach(robot):
        return robot.trace[np.argmax(robot.trace[:, 2] >= 0.0), 0]

    assert reach(both["low"]) > reach(alone_low) + 0.2  # the lower robot waited


def test_a_person_is_avoided_whatever_the_weights(config):
    sim = FleetSim(config)
    robot = sim.add("r0", [0, 0, 0, 0, 0], [[0, 0], [8, 0]])
    times = np.linspace(0.0, 12.0, 121)
    person = np.column_stack([np.full_like(times, 4.0), -3.0 + 0.6 * times])  # walks across at 0.6 m/s
    sim.obstacles = [TrajectoryObstacle("person", times, person, 0.35)]
    sim.run(10.0)
    gap = np.hypot(robot.trace[:, 1] - 4.0, robot.trace[:, 2] - np.interp(robot.trace[:, 0], times, person[:, 1]))
    assert np.min(gap) >= config.model.robot_radius_m + 0.35 + config.barrier.margin_m - 1e-3
    assert np.hypot(*(robot.trace[-1, 1:3] - [8, 0])) <= 0.1


def test_static_obstacles_keep_the_disc_clear(config):
    data = np.zeros((60, 100), dtype=np.int8)  # 10 m x 6 m at 0.1 m
    data[:25, 40:60] = 100  # a block x in [4, 6], y in [0, 2.5]
    grid = GridMap(data, 0.1)
    sim = FleetSim(config, grid)
    # Around the block's corner (6, 2.5) with 0.4 m to spare: cutting the sharp turn would hit it.
    robot = sim.add("r0", [1, 2.9, 0, 0, 0], [[1, 2.9], [6.4, 2.9], [6.4, 0.5]])
    sim.run(9.0)
    clear = [grid.clearance_at(x, y, 1.0) for x, y in robot.trace[:, 1:3]]
    assert min(clear) >= config.model.robot_radius_m - 1e-3
    assert np.hypot(*(robot.trace[-1, 1:3] - [6.4, 0.5])) <= 0.1


def test_failed_solves_fall_back_then_stop_within_limits(config, monkeypatch):
    sim = FleetSim(config)
    robot = sim.add("r0", [0, 0, 0, 0, 0], [[0, 0], [20, 0]])
    sim.run(2.0)
    assert robot.trace[-1, 3] > 1.0  # at speed when the solver starts failing
    real = nlp_module.LocalNlp.solve

    def failing(self, data, warm_x, warm_u):
        result = real(self, data, warm_x, warm_u)
        result.success, result.status = False, "injected"
        return result

    monkeypatch.setattr(nlp_module.LocalNlp, "solve", failing)
    sim.run(4.0)
    after = [p for p in robot.plans if p.times[0] >= 2.0 - 1e-9]
    assert all(p.status == FALLBACK for p in after) and "injected" in after[0].reason
    assert robot.trace[-1, 3] == 0.0 and robot.trace[-1, 4] == 0.0  # stopped
    assert_within_limits(robot.trace, config)


def test_first_failed_solve_brakes(config, monkeypatch):
    planner = LocalPlanner(config, robot_id="r0")
    monkeypatch.setattr(planner, "_violation", lambda data, result: 1.0)  # every solution rejected
    plan = planner.step(0.0, np.array([0, 0, 1.0, 1.0, 0]), ReferencePath.from_arrays([[0, 0], [5, 0]]))
    assert plan.status == BRAKING and np.all(plan.states[-1, 2:4] == 0)


@pytest.mark.parametrize("bad, field", [(np.nan, "x"), (np.inf, "v_r")])
def test_non_finite_odometry_is_rejected(config, bad, field):
    planner = LocalPlanner(config, robot_id="robot_7")
    state = np.zeros(5)
    state[{"x": 0, "v_r": 2}[field]] = bad
    with pytest.raises(InvalidState, match=f"robot_7: odometry has non-finite {field}"):
        planner.step(0.0, state, ReferencePath.from_arrays([[0, 0], [5, 0]]))


def test_malformed_inputs_are_rejected(config):
    planner = LocalPlanner(config, robot_id="robot_7")
    with pytest.raises(InvalidState, match="robot_7: state must be"):
        planner.step(0.0, np.zeros(3), ReferencePath.from_arrays([[0, 0], [5, 0]]))
    with pytest.raises(InvalidState, match="path 3: xy must be"):
        ReferencePath.from_arrays([1.0, 2.0], what="path 3")
    with pytest.raises(InvalidState, match="obstacle robot_2: times must be strictly increasing"):
        TrajectoryObstacle("robot_2", np.array([0.0, 0.0]), np.zeros((2, 2)), 0.3, 5.0)
    with pytest.raises(InvalidState, match="obstacle robot_2: non-finite"):
        TrajectoryObstacle("robot_2", np.array([0.0, 1.0]), np.array([[0.0, 0.0], [np.nan, 0.0]]), 0.3, 5.0)


def test_blocked_robot_raises_the_replan_flag(config):
    """Algorithm 2: a robot that cannot make progress (a forklift parked in its corridor) asks for a new path."""
    data = np.full((40, 120), 100, dtype=np.int8)  # 12 m x 4 m at 0.1 m
    data[12:28, :] = 0  # a corridor y in [1.2, 2.8]
    sim = FleetSim(config, GridMap(data, 0.1))
    robot = sim.add("r0", [1, 2, 0, 0, 0], [[1, 2], [11, 2]])
    times = np.array([0.0, 100.0])
    sim.obstacles = [TrajectoryObstacle("forklift", times, np.array([[5.0, 2.0], [5.0, 2.0]]), 0.5)]
    sim.run(8.0)
    flags = [p.replan for p in robot.plans]
    assert not flags[0] and flags[-1]
    assert robot.planner.trigger.reason.startswith("no progress")
    gap = np.hypot(robot.trace[:, 1] - 5.0, robot.trace[:, 2] - 2.0)
    assert np.min(gap) >= config.model.robot_radius_m + 0.5 + config.barrier.margin_m - 1e-3


def test_common_set_with_a_higher_path_raises_the_replan_flag(config):
    sim = FleetSim(config)
    line = np.linspace(0.0, 1.0, 61)[:, None]
    sim.add("high", [0, 0, 0, 0, 0], [0, 0] + line * [12, 0])  # sampled densely, as global paths are
    low = sim.add("low", [5, -5, 0, 0, np.pi / 2], [5, -5] + line * [0, 8])
    sim.run(3.0)
    assert any(p.replan for p in low.plans)
    assert "common set" in low.planner.trigger.reason
