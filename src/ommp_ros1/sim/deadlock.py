"""Deadlock and livelock detection: progress measured as geodesic distance to the goal.

A robot makes *progress* when its distance to its goal through the free
configuration space (not along its current path, which replanning changes)
drops below its best so far by ``progress_min_m``. Waiting in a queue, backing
off, or oscillating between two routes (the paper's Discussion admits robots
may "repeatedly oscillate between multiple intersections") all make none. When
no robot that has not arrived made progress for ``stall_time_s``, the fleet is
deadlocked (everyone still) or livelocked (moving without getting closer), and
the run stops, naming the robots and where they stand.

``ProgressField`` computes one distance field per goal with scipy's Dijkstra on a
coarse 8-connected grid of the free space (a coarse cell is free if any of its
fine cells is, so narrow passages stay connected).
"""
from __future__ import annotations

import math
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from ..gridmap import GridMap

_MAX_NODES = 60000  # the coarse grid is made coarser until it has at most this many cells


class ProgressField:
    """Geodesic distances [m] to each robot's goal.

    Args:
        grid: the map.
        radius_m: robot radius [m] (the configuration space).
        cell_m: wanted coarse cell [m] (grown for big maps).
        goals: robot id -> goal (x, y) [m].
    """

    def __init__(self, grid: GridMap, radius_m: float, cell_m: float,
                 goals: Dict[str, Tuple[float, float]]) -> None:
        self.grid = grid
        fine = ~grid.inflate(radius_m)
        k = max(1, int(round(cell_m / grid.resolution)))
        while (fine.shape[0] // k + 1) * (fine.shape[1] // k + 1) > _MAX_NODES:
            k += 1
        self.k = k
        self.cell_m = k * grid.resolution
        self.free = _coarsen_any(fine, k)
        self.fields: Dict[str, np.ndarray] = {}
        graph, index = _grid_graph(self.free, self.cell_m)
        self._index = index
        for rid, goal in goals.items():
            node = self._node(goal)
            if node is None:
                self.fields[rid] = None  # type: ignore[assignment]
                continue
            dist = dijkstra(graph, indices=node, directed=False)
            field = np.full(self.free.shape, np.inf, dtype=np.float32)
            field[self.free] = dist.astype(np.float32)
            self.fields[rid] = field
        self.goals = {rid: (float(g[0]), float(g[1])) for rid, g in goals.items()}

    def _cell(self, x: float, y: float) -> Tuple[int, int]:
        row, col = self.grid.world_to_cell(x, y)
        return int(row) // self.k, int(col) // self.k

    def _node(self, xy: Sequence[float]) -> Optional[int]:
        r, c = self._cell(xy[0], xy[1])
        h, w = self.free.shape
        for dr in (0, -1, 1):
            for dc in (0, -1, 1):
                rr, cc = r + dr, c + dc
                if 0 <= rr < h and 0 <= cc < w and self.free[rr, cc]:
                    return int(self._index[rr, cc])
        return None

    def distance(self, rid: str, x: float, y: float) -> float:
        """Geodesic distance [m] from (x, y) to ``rid``'s goal (straight line where unknown)."""
        gx, gy = self.goals[rid]
        straight = math.hypot(x - gx, y - gy)
        field = self.fields.get(rid)
        if field is None:
            return straight
        r, c = self._cell(x, y)
        h, w = field.shape
        window = field[max(r - 1, 0):min(r + 2, h), max(c - 1, 0):min(c + 2, w)]
        value = float(np.min(window)) if window.size else math.inf
        return max(value, straight) if math.isfinite(value) else straight


def _coarsen_any(fine: np.ndarray, k: int) -> np.ndarray:
    h, w = fine.shape
    pad = np.zeros(((h + k - 1) // k * k, (w + k - 1) // k * k), dtype=bool)
    pad[:h, :w] = fine
    return pad.reshape(pad.shape[0] // k, k, pad.shape[1] // k, k).any(axis=(1, 3))


def _grid_graph(free: np.ndarray, cell_m: float):
    """Sparse 8-connected graph of the free cells; returns (graph, index array)."""
    index = np.full(free.shape, -1, dtype=np.int64)
    index[free] = np.arange(int(free.sum()))
    padded = np.pad(index, 1, constant_values=-1)
    h, w = free.shape
    rows, cols, weights = [], [], []
    for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
        other = padded[1 + dr:1 + dr + h, 1 + dc:1 + dc + w]
        both = (index >= 0) & (other >= 0)
        rows.append(index[both])
        cols.append(other[both])
        weights.append(np.full(int(both.sum()), cell_m * math.hypot(dr, dc)))
    n = int(free.sum())
    graph = coo_matrix((np.concatenate(weights), (np.concatenate(rows), np.concatenate(cols))),
                       shape=(n, n)).tocsr()
    return graph, index


class StallMonitor:
    """Per-robot time of the last progress; decides when the fleet is stuck.

    Args:
        stall_time_s: how long without progress counts as stuck [s].
        progress_min_m: the drop in distance that counts as progress [m].
    """

    def __init__(self, stall_time_s: float, progress_min_m: float) -> None:
        self.stall_time_s, self.progress_min_m = stall_time_s, progress_min_m
        self._best: Dict[str, float] = {}
        self._since: Dict[str, float] = {}
        self._fleet_since = -math.inf  # when any robot last progressed or arrived [s]

    def update(self, now: float, rid: str, distance_m: float) -> None:
        """Record ``rid``'s distance to its goal [m] at ``now`` [s]."""
        best = self._best.get(rid)
        if best is None or distance_m < best - self.progress_min_m:
            self._best[rid], self._since[rid] = distance_m, now
            self._fleet_since = now

    def restart(self, now: float, rid: str) -> None:
        """``rid`` got a new task at ``now`` [s] (off its goal and back): its progress is measured
        afresh from where it stands, and it has not been idle."""
        self._best.pop(rid, None)
        self._since[rid] = now

    def arrived(self, now: float) -> None:
        """A robot arrived at ``now`` [s]: progress of the fleet's, whoever is left."""
        self._fleet_since = now

    def idle_s(self, now: float, rid: str) -> float:
        """How long [s] ``rid`` has made no progress."""
        return now - self._since.get(rid, now)

    def stuck(self, now: float, active: Sequence[str]) -> List[str]:
        """The robots of ``active`` without progress for ``stall_time_s``."""
        return [rid for rid in active if self.idle_s(now, rid) >= self.stall_time_s]

    def deadlocked(self, now: float, active: Sequence[str]) -> bool:
        """True if every robot of ``active`` (not yet arrived) is stuck and no robot at all
        progressed or arrived for ``stall_time_s``: a robot that waited for the last one to
        arrive (giving way to it) was idle for long, and was about to go on."""
        return (bool(active) and len(self.stuck(now, active)) == len(active)
                and now - self._fleet_since >= self.stall_time_s)
