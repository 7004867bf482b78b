"""Scenarios built in code for the simulator tests (0.05 m cells, robot radius 0.35 m)."""
from __future__ import annotations

from typing import Sequence, Tuple

from ommp_ros1.geometry import Pose2D
from ommp_ros1.scenario import RobotSpec, Scenario, validate
from ommp_ros1.scenario_gen import draw

Task = Tuple[str, Tuple[float, float, float], Tuple[float, float, float]]


def scene(name: str, width_m: float, height_m: float, rects, tasks: Sequence[Task],
          radius: float = 0.35) -> Scenario:
    """A walled map with obstacle rectangles and robots (id, start pose, goal pose)."""
    grid = draw(width_m, height_m, rects)
    robots = tuple(RobotSpec(i, Pose2D(*s), Pose2D(*g)) for i, s, g in tasks)
    out = Scenario(name, grid, robots, radius, f"<{name} map>", f"<{name} robots>")
    validate(out)
    return out


def place(fleet, rid: str, x: float, y: float, yaw: float):
    """Put ``rid`` at (x, y) [m] at rest, tracking a fresh path to its goal; returns the robot."""
    robot = fleet.by_id[rid]
    robot.plant.state[:] = [x, y, 0.0, 0.0, yaw]
    robot.follow(fleet.global_planner.plan(rid, robot.xy, robot.spec.goal))
    return robot


def open_pair() -> Scenario:
    """Two robots in an empty 8 m x 4 m room, crossing paths."""
    return scene("open_pair", 8.0, 4.0, [], [("a", (1.0, 1.0, 0.0), (7.0, 3.0, 0.0)),
                                              ("b", (1.0, 3.0, 0.0), (7.0, 1.0, 0.0))])


def lane_swap() -> Scenario:
    """Two robots swapping ends of a 1 m wide corridor with no room to pass: a sure deadlock."""
    return scene("lane_swap", 10.0, 1.4, [], [("a", (1.2, 0.7, 0.0), (8.8, 0.7, 0.0)),
                                               ("b", (8.8, 0.7, 3.1416), (1.2, 0.7, 3.1416))])


def two_routes() -> Scenario:
    """Two 1 m corridors of about equal length round a block; a higher-priority robot comes
    head-on through the northern one, which is the low-priority robot's shorter way.

    ``low`` (10 m to go) can wait for ``high`` (12 m) to clear the northern
    corridor, or replan to the southern one, which is barely longer.
    """
    rects = [(4.0, 3.0, 10.0, 5.0), (4.0, 6.0, 10.0, 8.0), (4.0, 0.0, 10.0, 2.0)]
    return scene("two_routes", 14.0, 8.0, rects, [("high", (12.8, 5.5, 3.1416), (1.0, 7.0, 3.1416)),
                                                  ("low", (1.0, 4.3, 0.0), (11.0, 4.3, 0.0))])


def queue_pair() -> Scenario:
    """The shipped queuing passage (1 m x 4 m) with a robot nearer it but with a shorter path.

    ``near`` (3.4 m from the entrance, 9.7 m to go) would enter 0.3 s ahead of
    ``far`` (4 m from it, 14.5 m to go): too close, so one of them must queue.
    """
    rects = [(8.0, 0.0, 12.0, 4.5), (8.0, 5.5, 12.0, 10.0)]
    return scene("queue_pair", 20.0, 10.0, rects, [("far", (4.0, 5.0, 0.0), (18.5, 5.0, 0.0)),
                                                   ("near", (5.0, 6.6, -0.49), (13.5, 6.5, 0.0))])


def alone(scenario: Scenario, rid: str) -> Scenario:
    """The scenario with only robot ``rid``."""
    from dataclasses import replace
    return replace(scenario, robots=tuple(r for r in scenario.robots if r.id == rid))


def blocked_route() -> Scenario:
    """``low``'s shorter way (the northern 1 m corridor) is blocked by ``parker``, which is
    parked in it from the start (its goal is its start); the southern corridor is free and
    about as long. The global planner does not know about robots, so ``low`` is first
    sent north.
    """
    rects = [(4.0, 3.0, 10.0, 5.0), (4.0, 6.0, 10.0, 8.0), (4.0, 0.0, 10.0, 2.0)]
    return scene("blocked_route", 14.0, 8.0, rects, [("low", (1.0, 4.3, 0.0), (11.0, 4.3, 0.0)),
                                                     ("parker", (7.0, 5.5, 3.1416), (7.0, 5.5, 3.1416))])


def parked_in_lane() -> Scenario:
    """A 1 m lane with a robot parked in its middle: the other cannot get by, ever."""
    return scene("parked_in_lane", 12.0, 1.4, [], [("low", (1.2, 0.7, 0.0), (10.8, 0.7, 0.0)),
                                                    ("parker", (6.5, 0.7, 3.1416), (6.0, 0.7, 3.1416))])
