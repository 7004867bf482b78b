"""Robots files and scenarios: validation errors name the file, robot and cell."""
from __future__ import annotations

import math

import pytest

from ommp_ros1 import scenario as sc
from ommp_ros1.errors import ScenarioError
from ommp_ros1.geometry import Pose2D

from maphelpers import write_robots

FREE_A, FREE_B = (0.6, 0.6, 0.0), (3.4, 1.4, math.pi)


def test_valid_scenario_loads(tmp_path, room):
    robots = write_robots(tmp_path, [("a", FREE_A, FREE_B), ("b", FREE_B, FREE_A)])
    scenario = sc.load_scenario(room, robots)
    assert [r.id for r in scenario.robots] == ["a", "b"]
    assert scenario.robots[0].start == Pose2D(0.6, 0.6, 0.0)
    assert scenario.robot_radius == sc.DEFAULT_ROBOT_RADIUS
    assert scenario.first(1).robots == scenario.robots[:1]


@pytest.mark.parametrize("start, match", [
    ((5.0, 1.0, 0.0), r"robot bad: start \(5.00, 1.00\) is off the map .*cell row 10, col 50"),
    ((2.1, 0.65, 0.0), r"robot bad: start \(2.10, 0.65\) is inside an obstacle at cell \(row 6, col 21\)"),
    ((1.8, 0.65, 0.0), r"robot bad: start \(1.80, 0.65\) is 0.200 m from the obstacle at cell "
                       r"\(row 6, col 20\).*less than the robot radius 0.35"),
    ((0.2, 1.0, 0.0), r"robot bad: start \(0.20, 1.00\) is 0.100 m from the obstacle"),
])
def test_bad_start_is_named(tmp_path, room, start, match):
    robots = write_robots(tmp_path, [("ok", FREE_A, FREE_B), ("bad", start, (3.4, 0.6, 0.0))])
    with pytest.raises(ScenarioError, match=match) as info:
        sc.load_scenario(room, robots)
    assert str(robots) in str(info.value)


def test_bad_goal_is_named(tmp_path, room):
    robots = write_robots(tmp_path, [("g", FREE_A, (2.15, 0.7, 0.0))])
    with pytest.raises(ScenarioError, match="robot g: goal .* inside an obstacle"):
        sc.load_scenario(room, robots)


def test_duplicate_ids(tmp_path, room):
    robots = write_robots(tmp_path, [("a", FREE_A, FREE_B), ("a", FREE_B, FREE_A)])
    with pytest.raises(ScenarioError, match="robot 'a' appears twice"):
        sc.load_scenario(room, robots)


def test_overlapping_starts(tmp_path, room):
    robots = write_robots(tmp_path, [("a", FREE_A, FREE_B), ("b", (1.0, 0.6, 0.0), (3.4, 0.6, 0.0))])
    with pytest.raises(ScenarioError, match="robots a and b: starts are 0.400 m apart"):
        sc.load_scenario(room, robots)


@pytest.mark.parametrize("text, match", [
    ("robots: [", "malformed YAML"),
    ("robots: []", "non-empty list 'robots'"),
    ("robots:\n  - {id: a, start: [0, 0]}", "exactly the keys id, start, goal"),
    ("robots:\n  - {id: a, start: [0, .nan, 0], goal: [1, 1, 0]}", "robot a: start must be"),
    ("robot_radius: -1\nrobots:\n  - {id: a, start: [1, 1, 0], goal: [1, 1, 0]}", "robot_radius"),
    ("speed: 3\nrobots:\n  - {id: a, start: [1, 1, 0], goal: [1, 1, 0]}", "unknown key"),
])
def test_malformed_robots_files(tmp_path, room, text, match):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ScenarioError, match=match):
        sc.load_scenario(room, path)


def test_too_many_robots_requested(tmp_path, room):
    robots = write_robots(tmp_path, [("a", FREE_A, FREE_B)])
    with pytest.raises(ScenarioError, match="asked for 3 robots, the scenario has 1"):
        sc.load_scenario(room, robots, robots_count=3)


def test_unknown_scenario_lists_shipped():
    with pytest.raises(ScenarioError, match="unknown scenario 'mall'.*warehouse"):
        sc.load_named("mall")


@pytest.mark.parametrize("name", sc.SHIPPED)
def test_shipped_scenarios_are_valid(name):
    scenario = sc.load_named(name)
    assert scenario.robots and scenario.robot_radius == 0.35


def test_warehouse_spec():
    """500 x 300 px at 0.05 m, >= 32 robots, starts/goals >= 0.8 m apart, both directions."""
    scenario = sc.load_named("warehouse")
    assert (scenario.map.width, scenario.map.height, scenario.map.resolution) == (500, 300, 0.05)
    assert len(scenario.robots) >= 32
    points = [p for r in scenario.robots for p in (r.start, r.goal)]
    gaps = [math.hypot(a.x - b.x, a.y - b.y) for i, a in enumerate(points) for b in points[i + 1:]]
    assert min(gaps) >= 0.8
    rightwards = sum(r.goal.x > r.start.x for r in scenario.robots)
    assert rightwards == len(scenario.robots) // 2
    for robot in scenario.robots:  # starts on one side, goals on the other
        assert min(robot.start.x, robot.goal.x) < 5.0 and max(robot.start.x, robot.goal.x) > 20.0
    assert len(sc.load_named("warehouse_64").robots) == 64


def test_queuing_nearest_robot_has_shortest_path():
    scenario = sc.load_named("queuing")
    entry = (8.0, 5.0)
    near = min(scenario.robots, key=lambda r: math.hypot(r.start.x - entry[0], r.start.y - entry[1]))
    lengths = {r.id: math.hypot(r.goal.x - r.start.x, r.goal.y - r.start.y) for r in scenario.robots}
    assert lengths[near.id] == min(lengths.values())
