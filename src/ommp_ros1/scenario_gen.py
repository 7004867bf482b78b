"""Generators of the shipped scenarios (the paper's Section V), deterministic.

``python -m ommp_ros1 scenario generate --out maps/`` rewrites the files in
``maps/``; a test regenerates them and compares, so the shipped maps and the
code that explains them never drift apart. Every map is drawn in metres on a
0.05 m grid (the paper's warehouse: 500 x 300 px for 25 m x 15 m).
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Callable, Dict, List, Sequence, Tuple

import cv2
import numpy as np
import yaml

from .geometry import Pose2D
from .gridmap import FREE, OCCUPIED, GridMap
from .mapfile import save_map
from .scenario import DEFAULT_ROBOT_RADIUS, RobotSpec, robots_to_yaml

RES = 0.05  # [m/px]
WALL = 0.2  # border wall thickness [m]
Rect = Tuple[float, float, float, float]  # x0, y0, x1, y1 [m]


def draw(width_m: float, height_m: float, rects: Sequence[Rect]) -> GridMap:
    """A walled map of the given size with the rectangles filled as obstacles."""
    h, w = int(round(height_m / RES)), int(round(width_m / RES))
    data = np.full((h, w), FREE, dtype=np.int8)
    border = int(round(WALL / RES))
    data[:border, :] = data[-border:, :] = OCCUPIED
    data[:, :border] = data[:, -border:] = OCCUPIED
    for x0, y0, x1, y1 in rects:
        data[int(round(y0 / RES)):int(round(y1 / RES)), int(round(x0 / RES)):int(round(x1 / RES))] = OCCUPIED
    return GridMap(data=data, resolution=RES)


def warehouse_layout(width_m: float, height_m: float, rows: int) -> List[Rect]:
    """Shelf rows between the two staging zones, split by cross aisles every ~6.5 m."""
    x0, x1, depth = 6.0, width_m - 6.0, 0.8
    aisle = (height_m - 2 * WALL - rows * depth) / (rows + 1)
    blocks = max(1, int(round((x1 - x0 + 2.0) / 7.5)))
    length = (x1 - x0 - 2.0 * (blocks - 1)) / blocks
    rects = []
    for r in range(rows):
        y = WALL + aisle * (r + 1) + depth * r
        for b in range(blocks):
            bx = x0 + b * (length + 2.0)
            rects.append((bx, y, bx + length, y + depth))
    return rects


def staging_points(x_range: Tuple[float, float], height_m: float, cols: int, rows: int) -> List[Tuple[float, float]]:
    """A cols x rows lattice of points inside a staging zone, column-major from the map edge."""
    xs = np.linspace(x_range[0], x_range[1], cols)
    margin = 0.9
    ys = np.linspace(margin, height_m - margin, rows)
    return [(float(x), float(y)) for x in xs for y in ys]


def warehouse(count: int, width_m: float, height_m: float, shelf_rows: int,
              cols: int, rows: int, seed: int) -> Tuple[GridMap, List[RobotSpec]]:
    """The warehouse: even robots go left to right, odd ones right to left."""
    grid = draw(width_m, height_m, warehouse_layout(width_m, height_m, shelf_rows))
    left = staging_points((0.8, 4.6), height_m, cols, rows)
    right = [(width_m - x, y) for x, y in left]
    rng = np.random.default_rng(seed)
    half = count // 2
    # Inner columns start, outer columns receive: arrivals do not cross the queue of departures.
    order = sorted(range(len(left)), key=lambda i: -left[i][0])
    starts_l, goals_l = order[:half], order[half:2 * half]
    goals_r = list(rng.permutation(starts_l))  # mirrored lattice: same indices on the right
    starts_r = list(rng.permutation(goals_l))
    robots = []
    for k in range(half):
        (sx, sy), (gx, gy) = left[starts_l[k]], right[goals_r[k]]
        robots.append(RobotSpec(f"r{2 * k}", Pose2D(sx, sy, 0.0), Pose2D(gx, gy, 0.0)))
        (sx, sy), (gx, gy) = right[starts_r[k]], left[goals_l[k]]
        robots.append(RobotSpec(f"r{2 * k + 1}", Pose2D(sx, sy, math.pi), Pose2D(gx, gy, math.pi)))
    return grid, robots


def random_scene(count: int = 16, seed: int = 7) -> Tuple[GridMap, List[RobotSpec]]:
    """Random rectangles on a 25 m x 15 m floor with random, mutually reachable starts and goals."""
    rng = np.random.default_rng(seed)
    rects = []
    for _ in range(22):
        w, h = rng.uniform(0.5, 2.2, size=2)
        x, y = rng.uniform(1.0, 24.0 - w), rng.uniform(1.0, 14.0 - h)
        rects.append((x, y, x + w, y + h))
    grid = draw(25.0, 15.0, rects)
    component = _largest_free_component(grid, DEFAULT_ROBOT_RADIUS + 0.1)
    points = _sample_points(grid, component, 2 * count, rng, spacing=1.0)
    robots = [RobotSpec(f"r{i}", _face(points[2 * i], points[2 * i + 1]),
                        _face(points[2 * i], points[2 * i + 1], at_goal=True)) for i in range(count)]
    return grid, robots


def queuing_scene() -> Tuple[GridMap, List[RobotSpec]]:
    """A 1.0 m wide, 4 m long passage that the robots on the left pass in single file.

    r1 is nearest the passage but has the shortest remaining path, so it must
    let r0 (farthest away, longest path) through first (the paper's Fig. queuing).
    """
    rects = [(8.0, 0.0, 12.0, 4.5), (8.0, 5.5, 12.0, 10.0)]
    grid = draw(20.0, 10.0, rects)
    tasks = [("r0", (3.0, 5.0), (18.5, 5.0)), ("r1", (7.0, 6.6), (13.5, 6.5)),
             ("r2", (5.5, 3.0), (16.0, 2.5)), ("r3", (4.0, 8.0), (17.5, 7.5))]
    return grid, [RobotSpec(i, _face(s, g), _face(s, g, at_goal=True)) for i, s, g in tasks]


def replan_scene() -> Tuple[GridMap, List[RobotSpec]]:
    """A narrow west-east corridor with a north branch, and a longer open route to the south.

    r3 has the shortest remaining path (lowest priority); queued behind r0, r1
    and r2 in the corridor it is faster to take the southern detour.
    """
    rects = [(7.0, 3.0, 13.0, 6.5), (7.0, 7.5, 9.5, 12.0), (10.5, 7.5, 13.0, 12.0),
             (9.5, 11.3, 10.5, 12.0)]
    grid = draw(20.0, 12.0, rects)
    tasks = [("r0", (2.0, 7.0), (18.0, 7.0)), ("r1", (3.0, 8.8), (18.5, 9.0)),
             ("r2", (10.0, 10.3), (18.0, 4.5)), ("r3", (5.8, 6.0), (15.0, 7.0))]
    return grid, [RobotSpec(i, _face(s, g), _face(s, g, at_goal=True)) for i, s, g in tasks]


def circle_swap_scene(count: int = 8, radius_m: float = 4.0) -> Tuple[GridMap, List[RobotSpec]]:
    """Robots evenly on a circle in an empty 12 m x 12 m room, each bound for its antipode.

    Every straight path crosses the centre at the same moment: the symmetric
    swap that multi-robot planners are most often reported to deadlock on.
    """
    grid = draw(12.0, 12.0, [])
    robots = []
    for i in range(count):
        a = 2 * math.pi * i / count
        start = (6.0 + radius_m * math.cos(a), 6.0 + radius_m * math.sin(a))
        goal = (6.0 - radius_m * math.cos(a), 6.0 - radius_m * math.sin(a))
        robots.append(RobotSpec(f"r{i}", _face(_round(start), _round(goal)),
                                _face(_round(start), _round(goal), at_goal=True)))
    return grid, robots


def single_lane_scene() -> Tuple[GridMap, List[RobotSpec]]:
    """A 14 m corridor 1 m wide (robots cannot pass in it) with one passing bay halfway.

    Two robots enter from each end (open rooms at both ends); the bay, 3 m x
    1.6 m on the north side, is the only place where two robots can pass.
    """
    rects = [(5.0, 0.0, 19.0, 3.0), (5.0, 4.0, 10.5, 7.0), (13.5, 5.6, 19.0, 7.0),
             (13.5, 4.0, 19.0, 5.6), (10.5, 5.6, 13.5, 7.0)]
    grid = draw(24.0, 7.0, rects)
    tasks = [("r0", (3.5, 3.5), (21.5, 2.3)), ("r1", (1.8, 5.2), (22.8, 4.7)),
             ("r2", (20.5, 3.5), (2.5, 2.3)), ("r3", (22.2, 5.2), (1.2, 4.7))]
    return grid, [RobotSpec(i, _face(s, g), _face(s, g, at_goal=True)) for i, s, g in tasks]


def junction_scene() -> Tuple[GridMap, List[RobotSpec]]:
    """A four-way junction of 1.2 m corridors (too narrow to pass) between four rooms.

    One robot per room crosses to the opposite room, so the two pairs meet
    head-on in the corridors and all four in the junction.
    """
    sw = [(0.0, 0.0, 8.5, 8.5), (5.0, 8.5, 10.4, 10.4), (8.5, 5.0, 10.4, 8.5)]
    rects = []
    for x0, y0, x1, y1 in sw:  # the four corners are mirror images of the south-west one
        for fx in (False, True):
            for fy in (False, True):
                xa, xb = (22.0 - x1, 22.0 - x0) if fx else (x0, x1)
                ya, yb = (22.0 - y1, 22.0 - y0) if fy else (y0, y1)
                rects.append((xa, ya, xb, yb))
    grid = draw(22.0, 22.0, rects)
    tasks = [("r0", (2.0, 12.2), (20.0, 9.8)), ("r1", (20.0, 12.2), (2.0, 9.8)),
             ("r2", (9.8, 2.0), (12.2, 20.0)), ("r3", (9.8, 20.0), (12.2, 2.0))]
    return grid, [RobotSpec(i, _face(s, g), _face(s, g, at_goal=True)) for i, s, g in tasks]


def _round(point: Tuple[float, float]) -> Tuple[float, float]:
    return round(point[0], 3), round(point[1], 3)


DESCRIPTIONS = {
    "warehouse": "25 m x 15 m warehouse, 5 shelf rows; 32 robots cross between the staging zones "
                 "both ways (even ids left to right)",
    "warehouse_64": "50 m x 20 m warehouse, 6 shelf rows; 64 robots, for scale tests",
    "random": "25 m x 15 m floor with 22 random rectangles (seed 7); 16 robots with random tasks",
    "queuing": "a 1 m x 4 m passage passed in single file; r1 is nearest it but has the shortest path",
    "replan": "a narrow corridor with a north branch and a longer open southern route; r3 has the "
              "lowest priority and gains by the detour",
    "circle_swap": "8 robots on a 4 m circle in an empty room, each bound for its antipode "
                   "(symmetric swap)",
    "single_lane": "a 14 m single-lane corridor with one passing bay; two robots enter from each end",
    "junction": "a four-way junction of 1.2 m corridors between four rooms; one robot per room "
                "crosses to the opposite room",
}

SCENES: Dict[str, Callable[[], Tuple[GridMap, List[RobotSpec]]]] = {
    "warehouse": lambda: warehouse(32, 25.0, 15.0, 5, 4, 8, seed=1),
    "warehouse_64": lambda: warehouse(64, 50.0, 20.0, 6, 5, 13, seed=2),
    "random": random_scene,
    "queuing": queuing_scene,
    "replan": replan_scene,
    "circle_swap": circle_swap_scene,
    "single_lane": single_lane_scene,
    "junction": junction_scene,
}


def generate(out_dir: str | Path, names: Sequence[str] = tuple(SCENES)) -> List[Path]:
    """Write NAME.yaml, NAME.png and NAME_robots.yaml for each scenario; returns the files."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for name in names:
        grid, robots = SCENES[name]()
        save_map(grid, out / f"{name}.yaml")
        doc = {"description": DESCRIPTIONS[name], **robots_to_yaml(robots, DEFAULT_ROBOT_RADIUS)}
        with open(out / f"{name}_robots.yaml", "w", encoding="utf-8") as stream:
            yaml.safe_dump(doc, stream, sort_keys=False, default_flow_style=None, width=100)
        written += [out / f"{name}.yaml", out / f"{name}.png", out / f"{name}_robots.yaml"]
    return written


def _face(start, goal, at_goal: bool = False) -> Pose2D:
    yaw = math.atan2(goal[1] - start[1], goal[0] - start[0])
    x, y = goal if at_goal else start
    return Pose2D(float(x), float(y), round(yaw, 4))


def _largest_free_component(grid: GridMap, radius: float) -> np.ndarray:
    free = (~grid.inflate(radius)).astype(np.uint8)
    count, labels, stats, _ = cv2.connectedComponentsWithStats(free, connectivity=8)
    best = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    return labels == best


def _sample_points(grid: GridMap, mask: np.ndarray, n: int, rng: np.random.Generator,
                   spacing: float) -> List[Tuple[float, float]]:
    rows, cols = np.nonzero(mask)
    points: List[Tuple[float, float]] = []
    while len(points) < n:
        k = int(rng.integers(rows.size))
        x, y = (float(v) for v in grid.cell_to_world(rows[k], cols[k]))
        x, y = round(x, 2), round(y, 2)
        if all(math.hypot(x - px, y - py) >= spacing for px, py in points):
            points.append((x, y))
    return points
