"""The global planner facade (paper Algorithm 1): AGS + NURBS fitting for a whole fleet.

Build ``GlobalPlanner(grid_map, config)`` once per map: it computes the
configuration space (obstacles grown by the robot radius, the safety margin and
half a cell diagonal, so that *every point* of a free cell, not only its centre,
keeps the robot's disc off the obstacles) and the search graph's static parts.
The object is immutable afterwards, so several threads may plan with it at once.

- ``plan(robot, start, goal) -> GlobalPath`` plans one robot (raises a
  ``PlannerError`` naming the robot and the cell);
- ``plan_fleet(robots) -> {id: GlobalPath | PlannerError}`` plans every robot
  and never lets one robot's failure stop the others;
- ``replan(robot, position, goal, avoid_xy)`` is Algorithm 3's search and fit
  with the given regions penalised (or closed); pair it with
  ``replanning.choose_path`` for the travel-time choice.

Poses are ``Pose2D`` or ``(x, y[, yaw])`` in the map frame [m, rad]. A start
whose disc overlaps an obstacle (odometry drift, a disc left touching a wall) by
at most ``start_escape_depth_m`` is planned along an escape segment out of it
(``end_cell``, ``GlobalPath.escape_m``); a goal in collision is always an error.
"""
from __future__ import annotations

import math
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, replace
from typing import Dict, Iterable, Optional, Sequence, Tuple, Union

import numpy as np

from ..errors import GoalOccupied, NoPathFound, OutsideMap, PlannerError, StartOccupied
from ..gridmap import GridMap
from .ags import GridSearch, augmented_search, coarsen_cost, coarsen_min
from .config import GlobalPlannerConfig
from .nurbs import GridChecker, fit_path, key_indices
from .one_way import one_way_rules
from .replanning import avoid_cost, closed_discs

PoseLike = Union[Sequence[float], np.ndarray]
End = Tuple[Tuple[int, int], bool]  # an end's search cell (row, col) and whether the pose was moved
SNAP_CANDIDATES = 16  # nearest free cells tried for a disc-clear pose in the margin
ESCAPE_CANDIDATES = 48  # for an overlapping start: near corners the nearest ones may turn deeper
CLEARANCE_TOL_M = 1e-9  # clearance "decreases" only by more than rounding


@dataclass(frozen=True, eq=False)
class GlobalPath:
    """One robot's global path.

    Attributes:
        robot: robot id.
        xy: float (n, 2) points [m], spaced <= the configured sample spacing;
            xy[0] is the start, xy[-1] the goal.
        yaw: float (n,) tangent heading [rad].
        curvature: float (n,) signed curvature [1/m].
        s: float (n,) arc length from the start [m].
        weight: float (n,) remaining path length from each point [m] (the priority).
        orders: every AGS order's path as float (n_k, 2) cell centres [m], order 1 first.
        ags_s: time spent searching [s].
        fit_s: time spent fitting [s].
        fit_rounds: fitting rounds used.
        escape_m: length of the leading straight segment that takes a start whose
            disc overlapped an obstacle out of it [m] (0 = the start was disc-clear).
            Along it the clearance never decreases until the disc is clear, and the
            disc stays clear from there; the rest of the path is disc-clear. Whoever
            checks the path for collisions allows exactly this segment.
    """

    robot: str
    xy: np.ndarray
    yaw: np.ndarray
    curvature: np.ndarray
    s: np.ndarray
    weight: np.ndarray
    orders: Tuple[np.ndarray, ...]
    ags_s: float = 0.0
    fit_s: float = 0.0
    fit_rounds: int = 1
    escape_m: float = 0.0

    @property
    def length_m(self) -> float:
        """Length of the fitted path [m]."""
        return float(self.s[-1])


def _xy(pose: PoseLike) -> Tuple[float, float]:
    x, y = float(pose[0]), float(pose[1])
    if not (math.isfinite(x) and math.isfinite(y)):
        raise ValueError(f"pose must be finite, got ({x}, {y})")
    return x, y


def _join(curve, head: Optional[Tuple[float, float]], tail: Optional[Tuple[float, float]],
          spacing: float) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The curve's xy, yaw, curvature and s, with straight segments from ``head`` and
    to ``tail`` [m] added (each sampled at <= ``spacing`` [m], curvature 0)."""
    if head is None and tail is None:
        return curve.xy, curve.yaw, curve.curvature, curve.s

    def segment(a, b, drop_first: bool) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        a, b = np.asarray(a, float), np.asarray(b, float)
        n = max(int(math.ceil(np.linalg.norm(b - a) / spacing)) + 1, 2)
        xy = np.linspace(a, b, n)
        xy = xy[1:] if drop_first else xy[:-1]  # the shared point belongs to the curve
        return xy, np.full(len(xy), math.atan2(b[1] - a[1], b[0] - a[0])), np.zeros(len(xy))

    parts = [(curve.xy, curve.yaw, curve.curvature)]
    if head is not None:
        parts.insert(0, segment(head, curve.xy[0], drop_first=False))
    if tail is not None:
        parts.append(segment(curve.xy[-1], tail, drop_first=True))
    xy = np.vstack([p[0] for p in parts])
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xy, axis=0), axis=1))])
    return xy, np.concatenate([p[1] for p in parts]), np.concatenate([p[2] for p in parts]), s


class GlobalPlanner:
    """Plans collision-free, smooth global paths on one map.

    Args:
        grid_map: the occupancy grid.
        config: planner parameters (defaults = the paper's).
    """

    def __init__(self, grid_map: GridMap, config: Optional[GlobalPlannerConfig] = None) -> None:
        self.map = grid_map
        self.config = config or GlobalPlannerConfig()
        res = grid_map.resolution
        self.inflation_m = self.config.robot_radius_m + self.config.safety_margin_m + res * math.sqrt(0.5)
        self.free = ~grid_map.inflate(self.inflation_m)
        weight = self.config.ags.heuristic_weight
        self.one_way = one_way_rules(~grid_map.blocked, self.free, res, self.config.one_way) \
            if self.config.one_way.enabled else None
        self.grid = GridSearch(self.free, weight, self.one_way.allowed() if self.one_way else None)
        factor = self.config.ags.coarsen
        self.coarse = GridSearch(coarsen_cost(self.grid.base_cost, factor) > 0, weight,
                                 self.one_way.coarsened(factor).allowed() if self.one_way else None) \
            if factor > 1 else None
        # replans with no way under the rules (a robot parked at its goal in a one-way aisle
        # shuts the robots behind it in) search again without them, so those can back out
        self._two_way = (self.grid.without_rules(), self.coarse.without_rules() if self.coarse is not None
                         else None) if self.one_way else None
        self.clearance = grid_map.clearance
        self.coarse_clearance = coarsen_min(self.clearance, factor) if factor > 1 else None
        self.checker = GridChecker(self.free, grid_map.world_to_cell, res)

    def cell_of(self, robot: str, what: str, pose: PoseLike) -> Tuple[int, int]:
        """The free cell of a start or goal.

        Raises:
            OutsideMap: the point lies off the map.
            StartOccupied, GoalOccupied: its cell is an obstacle of the configuration space.
        """
        x, y = _xy(pose)
        row, col = (int(v) for v in self.map.world_to_cell(x, y))
        if not self.map.in_bounds(row, col):
            raise OutsideMap(f"robot {robot}: {what} ({x:.3f}, {y:.3f}) m, cell ({row}, {col}), "
                             f"is outside the map {self.map.source}", robot=robot, cell=(row, col))
        if not self.free[row, col]:
            kind = StartOccupied if what == "start" else GoalOccupied
            raise kind(f"robot {robot}: {what} ({x:.3f}, {y:.3f}) m, cell ({row}, {col}), is in "
                       f"collision (robot radius {self.config.robot_radius_m} m, inflated "
                       f"{self.inflation_m:.3f} m)", robot=robot, cell=(row, col))
        return row, col

    def end_cell(self, robot: str, what: str, pose: PoseLike) -> Tuple[Tuple[int, int], bool]:
        """The cell a start or goal is searched from, and whether it had to be moved.

        A pose whose own cell is blocked only by the configuration space's half-cell
        margin, while the robot's disc there is clear, is joined by a straight,
        disc-clear segment to the nearest free cell (a robot that drifted a few
        centimetres towards a wall can still be planned from where it stands).
        A *start* whose disc overlaps an obstacle by at most
        ``start_escape_depth_m``, its centre off the obstacle, is joined instead by
        an escape segment: straight, its clearance never decreasing while the disc
        overlaps, the disc clear from there on, ending on a free cell (the robot
        backs out of the obstacle, never deeper, never into another one). Goals
        never escape.

        Raises:
            OutsideMap, GoalOccupied: as ``cell_of``, when no such cell exists.
            StartOccupied: as ``cell_of``; for an overlapping start, naming the
                overlap depth [m] and why it cannot escape.
        """
        try:
            return self.cell_of(robot, what, pose), False
        except (StartOccupied, GoalOccupied) as err:
            xy = _xy(pose)
            clearance = self._clearance_at(xy)
            if clearance >= self.disc_radius_m:
                cell = self._snap(xy, escape=False)
            elif what == "start":
                cell = self._escape(robot, xy, clearance, err)
            else:
                raise
            if cell is None:
                raise
            return cell, True

    @property
    def disc_radius_m(self) -> float:
        """Radius that must stay off the obstacles: robot radius plus safety margin [m]."""
        return self.config.robot_radius_m + self.config.safety_margin_m

    def escape_length_m(self, start: PoseLike, start_cell: Tuple[int, int]) -> float:
        """Length of the escape segment from an overlapping ``start`` to its cell [m] (0 if none)."""
        xy = _xy(start)
        if self._clearance_at(xy) >= self.disc_radius_m:
            return 0.0
        centre = self._centre(start_cell)
        return math.hypot(centre[0] - xy[0], centre[1] - xy[1])

    def _clearance_at(self, xy: Tuple[float, float]) -> float:
        """Exact clearance of the point [m], capped one cell beyond the inflation."""
        return self.map.clearance_at(xy[0], xy[1], self.inflation_m + self.map.resolution)

    def _escape(self, robot: str, xy: Tuple[float, float], clearance: float,
                err: PlannerError) -> Tuple[int, int]:
        """The free cell an overlapping start escapes to, or StartOccupied naming the depth."""
        depth = self.disc_radius_m - clearance
        bound = self.config.start_escape_depth_m
        cell = None
        if clearance <= 0.0:
            why = f"its centre is on an obstacle (overlap >= {depth:.3f} m)"
        elif depth > bound:
            why = (f"its disc overlaps an obstacle by {depth:.3f} m, deeper than "
                   f"start_escape_depth_m {bound:.3f} m")
        else:
            cell = self._snap(xy, escape=True)
            why = (f"its disc overlaps an obstacle by {depth:.3f} m and no straight segment of "
                   f"non-decreasing clearance leads to a free cell")
        if cell is None:
            raise StartOccupied(f"{err}; {why}", robot=robot, cell=err.cell) from None
        return cell

    def _snap(self, xy: Tuple[float, float], escape: bool) -> Optional[Tuple[int, int]]:
        """Nearest free cell joined to ``xy`` by an acceptable straight segment, if any.

        The segment (sampled every quarter cell, as the fit's check samples curves)
        must keep the disc clear, or with ``escape`` satisfy ``_segment_ok``'s escape rule.
        An escape looks one ``start_escape_depth_m`` further and at more candidates.
        """
        res = self.map.resolution
        row, col = (int(v) for v in self.map.world_to_cell(*xy))
        extra = self.config.start_escape_depth_m if escape else 0.0
        reach = int(math.ceil((self.inflation_m + extra) / res)) + 1
        r0, c0 = max(row - reach, 0), max(col - reach, 0)
        rows, cols = np.nonzero(self.free[r0:row + reach + 1, c0:col + reach + 1])
        cx, cy = self.map.cell_to_world(rows + r0, cols + c0)
        order = np.argsort(np.hypot(cx - xy[0], cy - xy[1]))
        for k in order[:ESCAPE_CANDIDATES if escape else SNAP_CANDIDATES]:
            n = int(math.ceil(math.hypot(cx[k] - xy[0], cy[k] - xy[1]) / (0.25 * res))) + 1
            if self._segment_ok(np.linspace(xy, (cx[k], cy[k]), n), escape):
                return int(rows[k] + r0), int(cols[k] + c0)
        return None

    def _segment_ok(self, seg: np.ndarray, escape: bool) -> bool:
        """Whether the sampled segment keeps the disc clear, or, escaping, whether its
        clearance never decreases while the disc overlaps and the disc stays clear
        once it is (it leaves the obstacle, never deeper, never into another one)."""
        radius, previous, clearance = self.disc_radius_m, -math.inf, 0.0
        for px, py in seg:
            clearance = self._clearance_at((float(px), float(py)))
            overlapping = escape and previous < radius
            if clearance < (previous - CLEARANCE_TOL_M if overlapping else radius):
                return False
            previous = clearance
        return clearance >= radius

    def plan(self, robot: str, start: PoseLike, goal: PoseLike) -> GlobalPath:
        """Plan one robot with AGS and fit its curve.

        Raises:
            OutsideMap, StartOccupied, GoalOccupied, NoPathFound, FitError.
        """
        return self._plan(robot, start, goal, None)

    def replan(self, robot: str, position: PoseLike, goal: PoseLike,
               avoid_xy: Optional[np.ndarray] = None,
               region_radius_m: Optional[float] = None,
               closed_xy: Optional[np.ndarray] = None,
               closed_radius_m: Optional[float] = None) -> GlobalPath:
        """Algorithm 3's search: plan from ``position`` with the regions around ``avoid_xy`` avoided.

        Args:
            avoid_xy: float (k, 2) points [m] other robots will occupy in the coming
                horizon; cells within ``replan.region_radius_m`` of them cost
                ``replan.region_cost`` (or are closed). The map is never changed:
                the costs are a per-search copy, so nothing needs restoring.
            region_radius_m: radius of each region [m] (default ``replan.region_radius_m``).
            closed_xy: float (k, 2) positions [m] of robots that will not move (blockers):
                discs of ``closed_radius_m`` around them are closed in any mode, for the
                search and the fit (``replanning.closed_discs``).
            closed_radius_m: their radius [m] (default two robot radii plus
                ``replan.blocker_margin_m``).

        Raises:
            The errors of ``plan``; NoPathFound when closed regions cut the robot off
            its goal (with one-way corridors: also when it goes against their directions).
        """
        ends = self.end_cell(robot, "start", position), self.end_cell(robot, "goal", goal)
        start_cell, goal_cell = ends[0][0], ends[1][0]
        cfg = self.config.replan
        if region_radius_m is not None:
            if not (math.isfinite(region_radius_m) and region_radius_m >= 0):
                raise ValueError(f"region_radius_m must be finite and >= 0, got {region_radius_m}")
            cfg = replace(cfg, region_radius_m=float(region_radius_m))
        cost = avoid_cost(self.map, self.grid.base_cost, avoid_xy, cfg, keep=(start_cell, goal_cell))
        checker, open_ = self.checker, None
        if closed_xy is not None and len(closed_xy):
            closed_xy = np.asarray(closed_xy, dtype=float).reshape(-1, 2)
            if not np.isfinite(closed_xy).all():
                raise ValueError("closed_xy must be finite")
            radius = self.blocker_radius_m if closed_radius_m is None else float(closed_radius_m)
            mask = closed_discs(self.map, closed_xy, radius, _xy(position), _xy(goal))
            cost[mask] = 0
            checker, open_ = GridChecker(self.free & ~mask, self.map.world_to_cell, self.map.resolution), ~mask
        try:
            return self._plan(robot, position, goal, cost, checker, ends, open_)
        except NoPathFound:
            if self._two_way is None:
                raise
            return self._plan(robot, position, goal, cost, checker, ends, open_, self._two_way)

    @property
    def blocker_radius_m(self) -> float:
        """Radius of the closed disc around a robot that will not move [m]."""
        return 2.0 * self.config.robot_radius_m + self.config.replan.blocker_margin_m

    def plan_fleet(self, robots: Iterable) -> Dict[str, Union[GlobalPath, PlannerError]]:
        """Plan every robot; a robot that cannot be planned maps to its PlannerError.

        Args:
            robots: items with ``id``, ``start``, ``goal`` attributes (``scenario.RobotSpec``)
                or ``(id, start, goal)`` tuples.
        """
        items = [(r.id, r.start, r.goal) if hasattr(r, "id") else tuple(r) for r in robots]
        ids = [str(item[0]) for item in items]
        if len(set(ids)) != len(ids):
            raise ValueError(f"robot ids must be unique, got {ids}")

        def one(item: tuple) -> Union[GlobalPath, PlannerError]:
            try:
                return self.plan(str(item[0]), item[1], item[2])
            except PlannerError as err:
                return err

        workers = min(self.config.workers, max(len(items), 1))
        if workers <= 1:
            results = [one(item) for item in items]
        else:
            with ThreadPoolExecutor(workers) as pool:
                results = list(pool.map(one, items))
        return dict(zip(ids, results))

    def _plan(self, robot: str, start: PoseLike, goal: PoseLike,
              cost: Optional[np.ndarray], checker: Optional[GridChecker] = None,
              ends: Optional[Tuple[End, End]] = None, open_: Optional[np.ndarray] = None,
              grids: Optional[Tuple[GridSearch, Optional[GridSearch]]] = None) -> GlobalPath:
        t0 = time.perf_counter()
        if ends is None:
            ends = self.end_cell(robot, "start", start), self.end_cell(robot, "goal", goal)
        (start_cell, start_moved), (goal_cell, goal_moved) = ends
        if not self.grid.connected(start_cell, goal_cell):  # the map alone cuts them apart
            raise NoPathFound(f"robot {robot}: goal cell {goal_cell} cannot be reached from start "
                              f"cell {start_cell}", robot=robot, cell=goal_cell)
        paths, orders = self._search(start_cell, goal_cell, cost, open_, grids)
        if not paths:
            raise NoPathFound(f"robot {robot}: no path from start cell {start_cell} to goal cell "
                              f"{goal_cell} avoiding the given regions", robot=robot, cell=goal_cell)
        t1 = time.perf_counter()
        # the curve runs between the exact poses, or between the cells a moved pose
        # was joined to (the joining segments are added afterwards): the fit's
        # collision check never sees a start's escape segment, only free cells
        first = self._centre(start_cell) if start_moved else _xy(start)
        last = self._centre(goal_cell) if goal_moved else _xy(goal)
        polyline = orders[-1].copy()
        polyline[0], polyline[-1] = first, last
        if len(polyline) == 1:
            polyline = np.array([first, last])
        keys = key_indices(paths[-1], self.config.fit.key_tolerance_cells) if len(paths[-1]) > 1 else [0, 1]
        curve = fit_path(polyline, keys, checker or self.checker, self.config.fit,
                         self.config.fit.check_step_cells * self.map.resolution, robot)
        xy, yaw, curvature, s = _join(curve, _xy(start) if start_moved else None,
                                      _xy(goal) if goal_moved else None, self.config.fit.sample_spacing_m)
        t2 = time.perf_counter()
        return GlobalPath(robot=robot, xy=xy, yaw=yaw, curvature=curvature, s=s, weight=s[-1] - s,
                          orders=orders, ags_s=t1 - t0, fit_s=t2 - t1, fit_rounds=curve.rounds,
                          escape_m=self.escape_length_m(start, start_cell) if start_moved else 0.0)

    def _centre(self, cell: Tuple[int, int]) -> Tuple[float, float]:
        x, y = self.map.cell_to_world(cell[0], cell[1])
        return float(x), float(y)

    def _search(self, start: Tuple[int, int], goal: Tuple[int, int], cost: Optional[np.ndarray],
                open_: Optional[np.ndarray] = None,
                grids: Optional[Tuple[GridSearch, Optional[GridSearch]]] = None):
        """AGS on the coarse grid where both ends' blocks allow it, else on the full grid.

        ``open_`` (False: cells the fit checks as closed besides the map) keeps diagonal
        steps off the corners of those cells (``GridSearch.search``).

        ``grids`` (full, coarse) replaces the planner's own (the two-way ones).

        Returns the cell paths and, per order, their centres [m].
        """
        k = self.config.ags.coarsen
        grid, coarse = grids or (self.grid, self.coarse)
        if coarse is not None:
            cs, cg = (start[0] // k, start[1] // k), (goal[0] // k, goal[1] // k)
            if coarse.connected(cs, cg):
                ccost = None if cost is None else coarsen_cost(cost, k)
                copen = None if open_ is None else coarsen_min(open_.astype(np.int32), k) > 0
                paths = augmented_search(coarse, cs, cg, self.config.ags,
                                         self.map.resolution * k, ccost, self.coarse_clearance, copen)
                if paths:
                    centre = (k - 1) / 2.0  # block centre in full-grid cell units
                    return paths, tuple(np.column_stack(self.map.cell_to_world(
                        p[:, 0] * k + centre, p[:, 1] * k + centre)) for p in paths)
        paths = augmented_search(grid, start, goal, self.config.ags, self.map.resolution, cost,
                                 self.clearance, open_)
        return paths, tuple(np.column_stack(self.map.cell_to_world(p[:, 0], p[:, 1])) for p in paths)
