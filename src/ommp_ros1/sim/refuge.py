"""Refuges: the nearest places a robot can drive to that are clear of given ways (no ROS).

Both rules beyond the paper that send a robot out of another's way use this:
the yielding rule (``yielding.py``) for a robot that obstructs a stalled leader,
and the make-way rule (``make_way.py``) for a robot parked at its goal on a
stalled robot's way. A refuge is a point of a coarse cell of the progress
field (``deadlock.ProgressField``), clear of the given ways and walls by two
radii plus ``CLEAR_EXTRA_M``, and reachable through free space without driving
through a wall (a robot where it stands, a refuge another robot waits at). Of
the candidates, nearest first, the first that the global planner can plan a
path to wins.

The point is the coarse cell's centre, and only cells whose fine cells are all
free (in the global planner's configuration space) count, when ``strict``
(the yielding rule's refuges, measured so). Otherwise it is the free fine cell
nearest the centre: in a map of 1 m aisles (MovingAI's warehouses) the free
space of an aisle is 0.2 m wide, narrower than any coarse cell, and the only
refuges are the side passages of its junctions.
"""
from __future__ import annotations

import math
from typing import List, Optional, Sequence, Tuple

import numpy as np
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree

from ..errors import PlannerError
from .deadlock import _coarsen_any, _grid_graph

CLEAR_EXTRA_M = 0.3  # margin beyond two radii between a refuge and a path, or another refuge [m]
SEARCH_M = 15.0  # refuges farther than this (through free space) are not considered [m]
MAX_TRIES = 5  # refuge candidates handed to the global planner before giving up
SKIP_M = 0.6  # candidates this close to one the global planner could not reach are not tried [m]


def remaining_way(robot) -> np.ndarray:
    """``robot``'s position and the rest of the path it tracks, (n, 2) [m]."""
    ref = robot.reference
    pts = ref.xy[ref.s >= ref.project(robot.xy)[0][0]]
    return np.vstack([robot.xy[None, :], pts])


class RefugeFinder:
    """Refuge search on the fleet's progress grid (module doc).

    Args:
        fleet: the ``fleet.Fleet`` (progress field, global planner, robot radius).
        strict: only coarse cells free throughout, at their centres (module doc).
    """

    def __init__(self, fleet, strict: bool = True) -> None:
        self.fleet = fleet
        field = fleet.progress
        self.k, self.cell_m, self.grid = field.k, field.cell_m, field.grid
        self.free = field.free
        rows, cols = np.nonzero(self.free)
        self.cells = np.column_stack([rows, cols])
        fine = fleet.global_planner.free
        if strict:
            self.usable = (~_coarsen_any(~fine, self.k))[rows, cols]  # every fine cell free: a safe refuge
            frow, fcol = rows * self.k + (self.k - 1) / 2.0, cols * self.k + (self.k - 1) / 2.0
        else:
            frow, fcol, self.usable = _nearest_free(fine, self.k, rows, cols)
        xs, ys = self.grid.cell_to_world(frow, fcol)
        self.centres = np.column_stack([xs, ys])
        self.clear_m = 2 * fleet.scenario.robot_radius + CLEAR_EXTRA_M

    def find(self, robot, walls: Sequence, clear_of: Sequence, prefer: Sequence[Sequence] = ()) -> Optional[tuple]:
        """(global path, refuge xy) of the nearest refuge ``robot`` reaches, or None.

        Args:
            walls: (x, y) points [m] not to be driven through (closed discs, as in replans).
            clear_of: ways ((n, 2) arrays [m]) and points every refuge keeps clear of.
            prefer: lists of further ways, tried in order, each kept clear of if possible.
        """
        reach = self._reach(robot, walls)
        if reach is None:
            return None
        ok = self.usable & ~self.within(list(clear_of) + list(walls), self.clear_m)
        masks = [ok & ~self.within(ways, self.clear_m) for ways in prefer] + [ok]
        for mask in masks:
            found = self._first_reachable(robot, np.where(mask, reach, np.inf), np.array(walls).reshape(-1, 2))
            if found is not None:
                return found
        return None

    def _reach(self, robot, walls: Sequence) -> Optional[np.ndarray]:
        """Distance [m] through free space from ``robot`` to every free cell, not through ``walls``."""
        free = self.free.copy()
        # the discs the global planner closes, grown by half a coarse cell's diagonal (the
        # coarse grid is optimistic: a cell is free if any of its fine cells is)
        closed_m = self.fleet.global_planner.blocker_radius_m + self.cell_m * math.sqrt(0.5)
        blocked = self.within(walls, closed_m) & ~self.within([robot.xy], 1.5 * self.cell_m)
        free[self.cells[blocked, 0], self.cells[blocked, 1]] = False
        graph, index = _grid_graph(free, self.cell_m)
        start = self._node(index, robot.xy)
        if start is None:
            return None
        dist = dijkstra(graph, indices=start, directed=False, limit=SEARCH_M)
        node = index[self.cells[:, 0], self.cells[:, 1]]
        return np.where(node >= 0, dist[np.maximum(node, 0)], np.inf)

    def _first_reachable(self, robot, reach: np.ndarray, closed: np.ndarray) -> Optional[tuple]:
        """(path, xy) of the nearest candidate the global planner reaches, of ``MAX_TRIES``.

        Candidates near one it could not reach are skipped: they fail the same way
        (two closed discs leave no room for the curve between them).
        """
        failed: List[np.ndarray] = []
        for i in np.argsort(reach):
            if not math.isfinite(reach[i]) or len(failed) >= MAX_TRIES:
                return None
            xy = self.centres[i]
            if any(math.hypot(*(xy - f)) < SKIP_M for f in failed):
                continue
            goal = (float(xy[0]), float(xy[1]))
            try:
                return self.fleet.global_planner.replan(robot.id, robot.xy, goal, None,
                                                        closed_xy=closed if len(closed) else None), goal
            except PlannerError:
                failed.append(xy)
        return None

    def within(self, shapes: Sequence, distance_m: float) -> np.ndarray:
        """Mask over the free cells: centre closer than ``distance_m`` to any point of ``shapes``."""
        pts = [np.asarray(s, dtype=float).reshape(-1, 2) for s in shapes]
        pts = [p for p in pts if len(p)]
        if not pts:
            return np.zeros(len(self.centres), dtype=bool)
        return cKDTree(np.vstack(pts)).query(self.centres, distance_upper_bound=distance_m)[0] < distance_m

    def _node(self, index: np.ndarray, xy) -> Optional[int]:
        row, col = self.grid.world_to_cell(xy[0], xy[1])
        r, c = int(row) // self.k, int(col) // self.k
        h, w = index.shape
        for dr in (0, -1, 1):
            for dc in (0, -1, 1):
                if 0 <= r + dr < h and 0 <= c + dc < w and index[r + dr, c + dc] >= 0:
                    return int(index[r + dr, c + dc])
        return None


def _nearest_free(fine: np.ndarray, k: int, rows: np.ndarray, cols: np.ndarray):
    """(fine row, fine col, found) of the free fine cell nearest the centre of each coarse cell (rows, cols)."""
    h, w = fine.shape
    pad = np.zeros(((h + k - 1) // k * k, (w + k - 1) // k * k), dtype=bool)
    pad[:h, :w] = fine
    blocks = pad.reshape(pad.shape[0] // k, k, pad.shape[1] // k, k)[rows, :, cols, :]  # (n, k, k)
    offs = np.arange(k) - (k - 1) / 2.0
    far = np.where(blocks, offs[None, :, None] ** 2 + offs[None, None, :] ** 2, np.inf).reshape(len(rows), -1)
    best = np.argmin(far, axis=1)
    found = np.isfinite(far[np.arange(len(rows)), best])
    return rows * k + best // k, cols * k + best % k, found
