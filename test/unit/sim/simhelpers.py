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
