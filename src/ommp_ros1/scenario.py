"""Scenarios: a map plus a set of robots with starts and goals.

A robots file is YAML::

    robot_radius: 0.35          # optional [m]; default 0.35
    robots:
      - {id: r0, start: [x, y, yaw], goal: [x, y, yaw]}   # [m, m, rad], map frame

Any robots file plus any map_server map is a scenario; so is a MovingAI
``.map`` plus ``.scen``. The shipped scenarios live in the package's ``maps/``
folder as ``NAME.yaml`` (map) and ``NAME_robots.yaml``. Loading validates
everything before returning, so a scenario is either whole or an error that
names the file, the robot and the cell.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

from .config import load_yaml
from .errors import ConfigError, ScenarioError
from .geometry import Pose2D
from .gridmap import GridMap
from .mapfile import load_map
from .movingai import load_movingai_map, load_movingai_scen

DEFAULT_ROBOT_RADIUS = 0.35  # [m]
SHIPPED = ("warehouse", "warehouse_64", "random", "queuing", "replan", "circle_swap", "single_lane",
           "junction")


@dataclass(frozen=True)
class RobotSpec:
    """One robot's task: its id and its start and goal poses in the map frame."""

    id: str
    start: Pose2D
    goal: Pose2D


@dataclass(frozen=True, eq=False)
class Scenario:
    """A validated map + robots pair.

    Attributes:
        name: the shipped name, or the robots file's stem.
        map: the occupancy grid.
        robots: the robots, in file order.
        robot_radius: radius of every robot's disc [m].
        map_path: the map file (map_server YAML or MovingAI .map).
        robots_path: the robots file (YAML or .scen).
    """

    name: str
    map: GridMap
    robots: Tuple[RobotSpec, ...]
    robot_radius: float
    map_path: str
    robots_path: str

    def first(self, count: Optional[int]) -> "Scenario":
        """The scenario with only its first ``count`` robots (all when None)."""
        if count is None:
            return self
        if not 1 <= count <= len(self.robots):
            raise ScenarioError(f"{self.robots_path}: asked for {count} robots, "
                                f"the scenario has {len(self.robots)}")
        return replace(self, robots=self.robots[:count])


def maps_dir() -> Path:
    """The folder holding the shipped maps (source tree, or an installed share/ommp_ros1)."""
    env = os.environ.get("OMMP_ROS1_MAPS")
    if env:
        return Path(env)
    here = Path(__file__).resolve().parents[2] / "maps"
    if here.is_dir():
        return here
    for prefix in os.environ.get("CMAKE_PREFIX_PATH", "").split(os.pathsep):
        candidate = Path(prefix) / "share" / "ommp_ros1" / "maps"
        if prefix and candidate.is_dir():
            return candidate
    raise ScenarioError("cannot find the shipped maps folder; set OMMP_ROS1_MAPS")


def shipped_paths(name: str) -> Tuple[Path, Path]:
    """(map YAML, robots YAML) of a shipped scenario."""
    if name not in SHIPPED:
        raise ScenarioError(f"unknown scenario {name!r}; shipped scenarios: {', '.join(SHIPPED)}")
    folder = maps_dir()
    return folder / f"{name}.yaml", folder / f"{name}_robots.yaml"


def load_named(name: str, robots_count: Optional[int] = None) -> Scenario:
    """Load a shipped scenario by name."""
    map_path, robots_path = shipped_paths(name)
    return load_scenario(map_path, robots_path, name=name, robots_count=robots_count)


def load_scenario(map_path: str | os.PathLike, robots_path: str | os.PathLike,
                  name: Optional[str] = None, robots_count: Optional[int] = None) -> Scenario:
    """Load and validate a map_server map with a robots YAML file."""
    grid = load_map(map_path)
    robots, radius = load_robots(robots_path)
    scenario = Scenario(name or Path(robots_path).stem, grid, tuple(robots), radius,
                        str(map_path), str(robots_path))
    scenario = scenario.first(robots_count)
    validate(scenario)
    return scenario


def load_movingai(map_path: str | os.PathLike, scen_path: str | os.PathLike, cell: float = 1.0,
                  robots_count: Optional[int] = None,
                  robot_radius: float = DEFAULT_ROBOT_RADIUS) -> Scenario:
    """Load a MovingAI ``.map`` + ``.scen`` pair as a scenario (first N agents)."""
    grid = load_movingai_map(map_path, cell)
    sub = round(cell / grid.resolution)
    agents = load_movingai_scen(scen_path, (grid.width // sub, grid.height // sub), cell)
    robots = tuple(RobotSpec(i, s, g) for i, s, g in agents)
    scenario = Scenario(Path(scen_path).stem, grid, robots, robot_radius, str(map_path), str(scen_path))
    scenario = scenario.first(robots_count)
    validate(scenario)
    return scenario


def from_args(args: Any) -> Scenario:
    """Build a scenario from the arguments of ``cli._common.add_scenario_arguments``."""
    count = getattr(args, "robots_count", None)
    if args.name:
        if args.map or args.robots or args.scen:
            raise ScenarioError("give either a scenario name or --map with --robots/--scen, not both")
        return load_named(args.name, count)
    if args.map and args.scen:
        return load_movingai(args.map, args.scen, args.cell, count)
    if args.map and args.robots:
        return load_scenario(args.map, args.robots, robots_count=count)
    raise ScenarioError("choose a scenario: NAME, --map M.yaml --robots R.yaml, "
                        "or --map X.map --scen X.scen")


def load_robots(path: str | os.PathLike) -> Tuple[List[RobotSpec], float]:
    """Read a robots YAML file; returns (robots, robot_radius [m]).

    Raises:
        ScenarioError: malformed YAML, missing or malformed fields, duplicate ids.
    """
    try:
        doc = load_yaml(path)
    except ConfigError as err:
        raise ScenarioError(str(err)) from err
    if not isinstance(doc, dict) or not isinstance(doc.get("robots"), list) or not doc["robots"]:
        raise ScenarioError(f"{path}: expected a mapping with a non-empty list 'robots'")
    unknown = sorted(set(doc) - {"robots", "robot_radius", "description"})
    if unknown:
        raise ScenarioError(f"{path}: unknown key(s) {', '.join(unknown)}")
    radius = doc.get("robot_radius", DEFAULT_ROBOT_RADIUS)
    if isinstance(radius, bool) or not isinstance(radius, (int, float)) or not radius > 0:
        raise ScenarioError(f"{path}: robot_radius must be a positive number, got {radius!r}")
    robots = [_robot(path, i, entry) for i, entry in enumerate(doc["robots"])]
    seen: Dict[str, int] = {}
    for i, robot in enumerate(robots):
        if robot.id in seen:
            raise ScenarioError(f"{path}: robot {robot.id!r} appears twice "
                                f"(entries {seen[robot.id]} and {i})")
        seen[robot.id] = i
    return robots, float(radius)


def _robot(path: Any, index: int, entry: Any) -> RobotSpec:
    if not isinstance(entry, dict) or set(entry) != {"id", "start", "goal"}:
        raise ScenarioError(f"{path}: robots[{index}] must have exactly the keys id, start, goal")
    rid = entry["id"]
    if not isinstance(rid, (str, int)) or isinstance(rid, bool) or str(rid) == "":
        raise ScenarioError(f"{path}: robots[{index}] has an invalid id {rid!r}")
    return RobotSpec(str(rid), _pose(path, str(rid), "start", entry["start"]),
                     _pose(path, str(rid), "goal", entry["goal"]))


def _pose(path: Any, rid: str, what: str, value: Any) -> Pose2D:
    ok = (isinstance(value, (list, tuple)) and len(value) in (2, 3)
          and all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
                  for v in value))
    if not ok:
        raise ScenarioError(f"{path}: robot {rid}: {what} must be [x, y, yaw] finite numbers, got {value!r}")
    return Pose2D(*(float(v) for v in value))


def validate(scenario: Scenario) -> None:
    """Check every start and goal against the map and each other.

    Raises:
        ScenarioError: a pose off the map, inside an obstacle, closer than the
            robot radius to one, or overlapping another robot's start (or goal).
    """
    grid, radius = scenario.map, scenario.robot_radius
    for robot in scenario.robots:
        for what, pose in (("start", robot.start), ("goal", robot.goal)):
            _check_pose(scenario, robot.id, what, pose, grid, radius)
    for what in ("start", "goal"):
        _check_overlaps(scenario, what, radius)


def _check_pose(scenario: Scenario, rid: str, what: str, pose: Pose2D,
                grid: GridMap, radius: float) -> None:
    where = f"{scenario.robots_path}: robot {rid}: {what} ({pose.x:.2f}, {pose.y:.2f})"
    row, col = (int(v) for v in grid.world_to_cell(pose.x, pose.y))
    if not grid.in_bounds(row, col):
        w, h = grid.size_m
        raise ScenarioError(f"{where} is off the map {scenario.map_path} "
                            f"(cell row {row}, col {col}; map is {w:.2f} m x {h:.2f} m)")
    if grid.blocked[row, col]:
        raise ScenarioError(f"{where} is inside an obstacle at cell (row {row}, col {col}) "
                            f"of {scenario.map_path}")
    dist, cell = grid.nearest_obstacle(pose.x, pose.y, radius)
    if cell is not None:
        raise ScenarioError(f"{where} is {dist:.3f} m from the obstacle at cell (row {cell[0]}, "
                            f"col {cell[1]}) of {scenario.map_path}, less than the robot radius "
                            f"{radius} m")


def _check_overlaps(scenario: Scenario, what: str, radius: float) -> None:
    if len(scenario.robots) < 2:
        return
    xy = np.array([getattr(r, what)[:2] for r in scenario.robots])
    d2 = ((xy[:, None, :] - xy[None, :, :]) ** 2).sum(axis=2)
    np.fill_diagonal(d2, np.inf)
    i, j = np.unravel_index(int(np.argmin(d2)), d2.shape)
    if d2[i, j] < (2 * radius) ** 2:
        a, b = sorted((int(i), int(j)))
        raise ScenarioError(f"{scenario.robots_path}: robots {scenario.robots[a].id} and "
                            f"{scenario.robots[b].id}: {what}s are {math.sqrt(d2[i, j]):.3f} m "
                            f"apart, less than two robot radii ({2 * radius} m)")


def describe(scenario: Scenario) -> Dict[str, Any]:
    """A summary of the scenario's map and robots (what ``scenario show`` prints)."""
    width_m, height_m = scenario.map.size_m
    return {
        "scenario": scenario.name,
        "map": scenario.map_path,
        "size_px": [scenario.map.width, scenario.map.height],
        "size_m": [round(width_m, 3), round(height_m, 3)],
        "resolution_m": scenario.map.resolution,
        "free_share": round(scenario.map.free_share, 4),
        "robots": len(scenario.robots),
        "robot_radius_m": scenario.robot_radius,
    }


def robots_to_yaml(robots: Sequence[RobotSpec], radius: float) -> Dict[str, Any]:
    """The robots-file document for ``robots`` (used by the scenario generators)."""
    def pose(p: Pose2D) -> List[float]:
        return [round(p.x, 3), round(p.y, 3), round(p.yaw, 4)]
    return {"robot_radius": radius,
            "robots": [{"id": r.id, "start": pose(r.start), "goal": pose(r.goal)} for r in robots]}
