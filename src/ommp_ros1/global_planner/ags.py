"""Augmented Graph Search (AGS, paper Section III.C) on a configuration-space grid.

``GridSearch`` wraps python-tcod's compiled A* (``tcod.path.Pathfinder`` on a
``CustomGraph``): 8-connected, octile step costs (29 straight, 41 diagonal, i.e.
1 : 1.4138), and no corner cutting (a diagonal step needs both cells it passes
between to be free, and open when the caller names cells its fit checks as closed),
so the polyline through the cell centres of a path stays in the cells the fit
accepts. A cell's node cost multiplies the step cost of entering it: 1 for a free
cell, 0 for an obstacle or a closed cell, more for penalised cells.

``augmented_search`` runs order 1 (plain A*) and then, for each higher order, A*
again with discs around the turning points of every lower order as virtual
obstacles (or, where walls would cut the way, as cells of raised cost): the
higher orders bend earlier and keep away from obstacle corners. An order whose
path would be longer than ``1 + max_detour`` times order 1's keeps the previous
order's path instead, so the safety corridor never turns into a long detour; so
does an order whose path comes closer to an obstacle than the previous order's, and,
when the caller's costs raise some cells (replanning's penalised regions), an order
whose search cost under those costs exceeds ``1 + max_detour`` times order 1's: where
the turning-point discs close the way round a region, the way through it is shorter
but not cheaper, and must not come back in a higher order. Every order's path is
returned; the corridor between order 1 and order N is part of the result.

Cells are ``(row, col)`` pairs of the grid (row 0 = lowest y).
"""
from __future__ import annotations

import copy
import math
import threading
from collections import OrderedDict
from typing import Callable, Dict, List, Optional, Sequence, Tuple

import cv2
import numpy as np
import tcod.path

from .config import AgsConfig

STRAIGHT = 29
DIAGONAL = 41
Cell = Tuple[int, int]
Window = Tuple[int, int, int, int]  # row0, row1, col0, col1 (half-open)
Conditions = Dict[Tuple[int, int], np.ndarray]  # per step (dr, dc): where it may be taken
_UNREACHED = np.iinfo(np.int32).max


def disc_kernel(radius_cells: float) -> np.ndarray:
    """uint8 square kernel, 1 where a cell centre lies within ``radius_cells`` of the middle."""
    reach = int(math.floor(radius_cells))
    offs = np.arange(-reach, reach + 1)
    return ((offs[:, None] ** 2 + offs[None, :] ** 2) <= radius_cells**2).astype(np.uint8)


class GridSearch:
    """A* on a fixed free-space mask; thread-safe (every search builds its own graph).

    Args:
        free: bool (height, width), True where the robot's centre may be.
        heuristic_weight: A* heuristic inflation (1 = optimal paths).
        allowed: per step (dr, dc), bool (height, width) where it may start (one-way
            corridors, ``one_way.OneWay.allowed``); default every step everywhere.
    """

    def __init__(self, free: np.ndarray, heuristic_weight: float = 1.0,
                 allowed: Optional[Conditions] = None) -> None:
        self.free = np.ascontiguousarray(free, dtype=bool)
        self.free.setflags(write=False)
        self.base_cost = self.free.astype(np.int32)
        self.base_cost.setflags(write=False)
        self.heuristic = (int(round(STRAIGHT * heuristic_weight)), int(round(DIAGONAL * heuristic_weight)))
        # A diagonal step from (r, c) to (r+dr, c+dc) passes between (r+dr, c) and
        # (r, c+dc); both must be free (np.roll wraps, but the wrapped edges lead
        # off the grid and tcod skips them).
        self._map_ok = {
            (dr, dc): np.roll(self.free, -dr, 0) & np.roll(self.free, -dc, 1)
            for dr in (-1, 1) for dc in (-1, 1)
        }
        self._step_ok = self._map_ok
        if allowed is not None:  # straight steps get conditions only where a rule needs them
            self._step_ok = {step: self._map_ok.get(step, True) & ok for step, ok in allowed.items()}
        self._lock = threading.Lock()
        self._crops: "OrderedDict[Window, Conditions]" = OrderedDict()
        # No corner cutting makes 8-connected reachability equal 4-connectivity.
        _, labels = cv2.connectedComponents(self.free.astype(np.uint8), connectivity=4)
        self.labels = labels
        self.labels.setflags(write=False)

    def without_rules(self) -> "GridSearch":
        """This grid without its step rules: shares the masks, costs and labels (no start-up
        work again), with a crop cache and lock of its own."""
        other = copy.copy(self)
        other._step_ok, other._crops, other._lock = self._map_ok, OrderedDict(), threading.Lock()
        return other

    @property
    def shape(self) -> Tuple[int, int]:
        """(height, width) of the grid."""
        return self.free.shape  # type: ignore[return-value]

    def connected(self, a: Cell, b: Cell) -> bool:
        """True if free cells ``a`` and ``b`` are joined by some path."""
        return bool(self.free[a] and self.free[b] and self.labels[a] == self.labels[b])

    def window_around(self, cells: np.ndarray, margin_cells: int) -> Window:
        """Bounding box of ``cells`` (k, 2) grown by ``margin_cells``, clipped to the grid."""
        lo = np.maximum(cells.min(axis=0) - margin_cells, 0)
        hi = np.minimum(cells.max(axis=0) + margin_cells + 1, self.shape)
        return int(lo[0]), int(hi[0]), int(lo[1]), int(hi[1])

    def _conditions(self, window: Window) -> Conditions:
        """The step conditions cropped to ``window`` (the orders of one robot share it)."""
        with self._lock:
            found = self._crops.get(window)
            if found is not None:
                self._crops.move_to_end(window)
                return found
        r0, r1, c0, c1 = window
        found = {k: np.ascontiguousarray(v[r0:r1, c0:c1]) for k, v in self._step_ok.items()}
        with self._lock:
            self._crops[window] = found
            while len(self._crops) > 8:
                self._crops.popitem(last=False)
        return found

    def search(self, start: Cell, goal: Cell, cost: Optional[np.ndarray] = None,
               window: Optional[Window] = None, open_: Optional[np.ndarray] = None) -> Optional[np.ndarray]:
        """Cheapest 8-connected path from ``start`` to ``goal``.

        Args:
            start, goal: free cells inside ``window``.
            cost: int32 node costs (0 = blocked), of the grid's shape or already cropped
                to ``window``; default ``base_cost``.
            window: restrict the search to this box; default the whole grid.
            open_: bool mask of the grid's shape; diagonal steps must not pass its False
                cells (cells the caller's fit checks as closed, e.g. a blocker's disc).

        Returns:
            int (n, 2) cells from start to goal inclusive, or None if none exists.
        """
        cost = self.base_cost if cost is None else cost
        r0, r1, c0, c1 = window if window is not None else (0, self.shape[0], 0, self.shape[1])
        # a cost array of the window's own shape is already cropped
        crop = np.ascontiguousarray(cost if cost.shape == (r1 - r0, c1 - c0) else cost[r0:r1, c0:c1])
        conditions = self._conditions((r0, r1, c0, c1))
        if open_ is not None:
            conditions = open_sides(conditions, open_[r0:r1, c0:c1])
        graph = tcod.path.CustomGraph(crop.shape)
        for dr in (-1, 0, 1):
            for dc in (-1, 0, 1):
                if dr and dc:
                    graph.add_edge((dr, dc), DIAGONAL, cost=crop, condition=conditions[dr, dc])
                elif dr or dc:
                    graph.add_edge((dr, dc), STRAIGHT, cost=crop, condition=conditions.get((dr, dc)))
        # An inflated heuristic pays only on unit costs: over raised costs tcod
        # re-opens nodes so often that it is slower than plain A*.
        unit = cost is self.base_cost or int(crop.max(initial=0)) <= 1
        straight, diagonal = self.heuristic if unit else (STRAIGHT, DIAGONAL)
        graph.set_heuristic(cardinal=straight, diagonal=diagonal)
        finder = tcod.path.Pathfinder(graph)
        finder.add_root((start[0] - r0, start[1] - c0))
        local_goal = (goal[0] - r0, goal[1] - c0)
        path = finder.path_to(local_goal)
        if finder.distance[local_goal] == _UNREACHED or len(path) == 0:
            return None
        return path.astype(np.int64) + np.array([r0, c0])


def open_sides(conditions: Conditions, open_: np.ndarray) -> Conditions:
    """The diagonal-step conditions with both cells beside each step also ``open_``.

    The static conditions know only the map; a blocker's disc closes cells for the
    fit's collision check as well, and a step cutting one's corner gives a polyline
    that check rejects: the fit's refinement draws the curve onto it and cannot
    converge. (AGS's turning-point discs are left out: the fit never checks them.)
    ``np.roll`` wraps, but the wrapped edges lead off the window and tcod skips them.
    """
    return {(dr, dc): np.ascontiguousarray(ok & np.roll(open_, -dr, 0) & np.roll(open_, -dc, 1))
            if dr and dc else ok for (dr, dc), ok in conditions.items()}


def coarsen_min(values: np.ndarray, factor: int) -> np.ndarray:
    """Smallest value of each ``factor`` x ``factor`` block (padding counts as 0)."""
    h, w = values.shape
    padded = np.pad(values, ((0, -h % factor), (0, -w % factor)), constant_values=0)
    return padded.reshape(padded.shape[0] // factor, factor, padded.shape[1] // factor, factor).min(axis=(1, 3))


def coarsen_cost(cost: np.ndarray, factor: int) -> np.ndarray:
    """Node costs of ``factor`` x ``factor`` blocks: the block's largest cost, 0 if any cell is 0.

    The grid is padded with blocked cells to a multiple of ``factor``.
    """
    h, w = cost.shape
    ph, pw = -h % factor, -w % factor
    padded = np.pad(cost, ((0, ph), (0, pw)), constant_values=0)
    blocks = padded.reshape((h + ph) // factor, factor, (w + pw) // factor, factor)
    worst = blocks.max(axis=(1, 3))
    return np.where(blocks.min(axis=(1, 3)) > 0, worst, 0).astype(np.int32)


def turning_points(path: np.ndarray) -> np.ndarray:
    """Cells (k, 2) of ``path`` where the step direction changes (endpoints excluded)."""
    if len(path) < 3:
        return np.empty((0, 2), dtype=np.int64)
    steps = np.diff(path, axis=0)
    turns = np.any(steps[1:] != steps[:-1], axis=1)
    return path[1:-1][turns]


def octile_length(path: np.ndarray) -> float:
    """Length of a cell path in cells (straight step 1, diagonal sqrt 2)."""
    steps = np.abs(np.diff(path, axis=0)).sum(axis=1)
    return float(np.count_nonzero(steps == 1) + math.sqrt(2.0) * np.count_nonzero(steps == 2))


def path_cost(path: np.ndarray, cost: np.ndarray) -> int:
    """Search cost of a cell path: each step's octile cost times the node cost of the cell it enters."""
    steps = np.abs(np.diff(path, axis=0)).sum(axis=1)
    step = np.where(steps == 2, DIAGONAL, STRAIGHT).astype(np.int64)
    return int((step * cost[path[1:, 0], path[1:, 1]].astype(np.int64)).sum())


def penalty_mask(shape: Tuple[int, int], points: np.ndarray, kernel: np.ndarray,
                 window: Window, keep: Sequence[Cell] = ()) -> np.ndarray:
    """bool mask of ``window`` (its own shape): cells within the kernel around ``points``.

    Cells within the kernel around any ``keep`` cell (start, goal) are left out, so
    a virtual obstacle never walls in an endpoint.
    """
    r0, r1, c0, c1 = window

    def dilated(cells: np.ndarray) -> np.ndarray:
        img = np.zeros((r1 - r0, c1 - c0), dtype=np.uint8)
        cells = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
        inside = (cells[:, 0] >= r0) & (cells[:, 0] < r1) & (cells[:, 1] >= c0) & (cells[:, 1] < c1)
        img[cells[inside, 0] - r0, cells[inside, 1] - c0] = 1
        return cv2.dilate(img, kernel).astype(bool)

    mask = dilated(points)
    if len(keep):
        mask &= ~dilated(np.array(keep))
    return mask


def _penalised(base: np.ndarray, mask: np.ndarray, window: Window, value: int) -> np.ndarray:
    """``base`` cropped to ``window``, with the free cells of ``mask`` set to ``value`` (0 = closed)."""
    r0, r1, c0, c1 = window
    sub = base[r0:r1, c0:c1].copy()
    hit = mask & (sub > 0)
    sub[hit] = 0 if value == 0 else np.maximum(sub[hit], value)
    return sub


def _higher_order(grid: GridSearch, start: Cell, goal: Cell, base: np.ndarray, mask: np.ndarray,
                  window: Window, penalty: int, fits: Callable[[np.ndarray], bool],
                  open_: Optional[np.ndarray]) -> Optional[np.ndarray]:
    """One higher-order search, or None when its path does not ``fit`` (too long or too dear).

    The paper treats turning points as obstacles; where those walls would cut the
    start off the goal, or force a path that does not fit, the discs become soft
    (``penalty`` times the step cost) instead.
    """
    r0, r1, c0, c1 = window
    closed = _penalised(base, mask, window, 0)
    _, labels = cv2.connectedComponents((closed > 0).astype(np.uint8), connectivity=4)
    if labels[start[0] - r0, start[1] - c0] == labels[goal[0] - r0, goal[1] - c0]:
        path = grid.search(start, goal, closed, window, open_)
        if path is not None and fits(path):
            return path
    if penalty <= 1:
        return None
    path = grid.search(start, goal, _penalised(base, mask, window, penalty), window, open_)
    return path if path is not None and fits(path) else None


def _first_order(grid: GridSearch, start: Cell, goal: Cell, base: np.ndarray, margin: int,
                 raised: bool, open_: Optional[np.ndarray]) -> Optional[np.ndarray]:
    """Order 1: A* in the box around start and goal, the whole grid when the box has no path.

    With raised costs, a box path that enters a raised cell is checked against the
    whole grid too: the way round a penalised region may leave the box.
    """
    first = grid.search(start, goal, base, grid.window_around(np.array([start, goal]), margin), open_)
    if first is not None and raised and int(base[first[:, 0], first[:, 1]].max()) > 1:
        whole = grid.search(start, goal, base, open_=open_)
        if whole is not None and path_cost(whole, base) < path_cost(first, base):
            first = whole
    return first if first is not None else grid.search(start, goal, base, open_=open_)


def augmented_search(grid: GridSearch, start: Cell, goal: Cell, cfg: AgsConfig,
                     resolution: float, cost: Optional[np.ndarray] = None,
                     clearance: Optional[np.ndarray] = None,
                     open_: Optional[np.ndarray] = None) -> List[np.ndarray]:
    """Run AGS orders 1..``cfg.order`` from ``start`` to ``goal``.

    Args:
        grid: the search grid.
        start, goal: free, connected cells.
        cfg: order, penalty radius and cost, search window margin.
        resolution: cell size [m], to convert the radii.
        cost: node costs to start from (e.g. with replanning regions); default base cost.
        clearance: distance to obstacles [m] per cell of the grid; when given, an order
            whose path comes closer to obstacles than the previous order's keeps the
            previous path (bending away from one corner must not graze another).
        open_: cells besides the map's that the fit checks, for ``GridSearch.search``.

    Returns:
        One cell path (n_k, 2) per order, order 1 first; empty if no path exists.
    """
    base = grid.base_cost if cost is None else cost
    raised = cost is not None and int(base.max(initial=0)) > 1
    margin = int(math.ceil(cfg.window_margin_m / resolution))
    first = _first_order(grid, start, goal, base, margin, raised, open_)
    if first is None:
        return []
    paths = [first]
    window = grid.window_around(first, margin)
    kernel = disc_kernel(cfg.penalty_radius_m / resolution)
    longest = (1.0 + cfg.max_detour) * octile_length(first)
    dearest = (1.0 + cfg.max_detour) * path_cost(first, base) if raised else math.inf

    def fits(path: np.ndarray) -> bool:
        # length for the corridor; cost (with the caller's raised cells, without the
        # turning-point discs) so that a higher order never buys length with a region
        return octile_length(path) <= longest and (not raised or path_cost(path, base) <= dearest)
    turns = [turning_points(first)]
    for _ in range(2, cfg.order + 1):
        if len(paths) > 1 and paths[-1] is paths[-2]:
            # the previous order kept its predecessor: no new turning points, so the
            # same penalties would give the same outcome again
            paths.append(paths[-1])
            continue
        points = np.concatenate(turns)
        path = None
        if len(points):  # a straight line has nothing to bend away from
            mask = penalty_mask(grid.shape, points, kernel, window, keep=(start, goal))
            path = _higher_order(grid, start, goal, base, mask, window,
                                 int(round(cfg.penalty_cost)), fits, open_)
        if path is not None and clearance is not None and (
                clearance[path[:, 0], path[:, 1]].min() < clearance[paths[-1][:, 0], paths[-1][:, 1]].min()):
            path = None
        if path is None:  # this order adds nothing: keep the previous one
            path = paths[-1]
        paths.append(path)
        turns.append(turning_points(path))
    return paths
