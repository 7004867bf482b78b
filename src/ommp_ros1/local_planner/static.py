"""Static obstacles from the map, as half-planes around the horizon.

For every warm-start matching point p_k, the nearest obstacle cell of each of
S angular sectors around it (within ``search_radius_m``) gives a half-plane
``n . p >= n . o + d_s`` with n the unit vector from the cell centre o to p_k
and ``d_s = robot radius + half a cell diagonal + margin``: a disc centred in
the half-plane cannot touch that cell's square. The NLP keeps p_k in the
half-planes of points k-1 and k, so the chord between matching points stays
clear too. Cells off the map count as obstacles (robots stay on the map).

Only obstacle cells that touch free space are kept (in a k-d tree), so the
query costs a few hundred microseconds per solve on warehouse-sized maps.
"""
from __future__ import annotations

import math

import cv2
import numpy as np
from scipy.spatial import cKDTree

from ..gridmap import GridMap
from .config import LocalPlannerConfig

_QUERY = 48  # nearest boundary cells looked at per matching point


class StaticObstacles:
    """Half-plane constraints from a :class:`GridMap` (built once per map)."""

    def __init__(self, gridmap: GridMap, config: LocalPlannerConfig) -> None:
        self.config = config
        self.sectors = config.static.sectors
        blocked = np.pad(gridmap.blocked, 1, constant_values=True).astype(np.uint8)
        inner = cv2.erode(blocked, np.ones((3, 3), np.uint8), borderValue=1)
        rows, cols = np.nonzero(blocked & (1 - inner))
        x, y = gridmap.cell_to_world(rows - 1, cols - 1)
        self.points = np.column_stack([np.ravel(x), np.ravel(y)]) if rows.size else np.zeros((0, 2))
        self.tree = cKDTree(self.points) if len(self.points) else None
        self.clear_m = (config.model.robot_radius_m + 0.5 * math.sqrt(2.0) * gridmap.resolution
                        + config.static.margin_m)
        self._touch_m = config.model.robot_radius_m + 0.5 * gridmap.resolution

    def recovering(self, planes: np.ndarray, p0: np.ndarray) -> np.ndarray:
        """``planes`` that a robot already too near an obstacle cell can satisfy.

        A robot inside a cell's clearance (pushed there while evading, by
        braking on a curve, or by tracking error) would make the NLP infeasible
        at every solve and stand there for good. Each plane it violates by less
        than the clearance is moved back to where the robot is, for the first half
        of the horizon, and the slack then shrinks linearly to zero: it may not
        get closer, and it must be clear by the horizon's end (like the moving
        obstacles' B(-1) < 0).
        """
        if not planes.shape[1]:
            return planes
        inside = planes[..., 2] - planes[..., :2] @ p0  # > 0: p0 violates the plane
        slack = np.where((inside > 0) & (inside <= self.clear_m), inside, 0.0)
        if not np.any(slack):
            return planes
        n = len(planes) - 1
        out = planes.copy()
        hold = np.minimum(1.0, 2.0 * (1.0 - np.arange(n + 1) / n))  # a robot at rest needs time to start
        out[..., 2] -= slack * hold[:, None] + 1e-6 * (slack > 0)
        return out

    def depth(self, points: np.ndarray) -> np.ndarray:
        """How deep [m] a robot's disc at each of ``points`` (n, 2) reaches into the map's obstacles.

        Measured to the nearest boundary cell's centre less half a cell: exact beside a
        straight wall level with a row of cells, up to a few millimetres shallow between
        rows and 0.2 cell at a corner (this scores plans, it does not constrain them; the
        half-planes do, conservatively).
        """
        if self.tree is None:
            return np.zeros(len(points))
        dist, _ = self.tree.query(points, k=1, distance_upper_bound=self._touch_m)
        return np.maximum(self._touch_m - np.minimum(dist, self._touch_m), 0.0)

    def keeps_gap(self, points: np.ndarray, gap_m: float) -> np.ndarray:
        """(n,) True where a robot's disc at ``points`` (n, 2) keeps ``gap_m`` [m] more than the
        half-planes' clearance from every obstacle cell (conservative: measured to cell centres)."""
        if self.tree is None:
            return np.ones(len(points), dtype=bool)
        dist, _ = self.tree.query(points, k=1, distance_upper_bound=self.clear_m + gap_m + 1e-9)
        return dist >= self.clear_m + gap_m

    def half_planes(self, points: np.ndarray) -> np.ndarray:
        """(len(points), S, 3) half-planes (nx, ny, b); unused ones are (0, 0, -1).

        Each sector's plane comes from its nearest cell, all points and sectors at
        once (a loop per point cost a millisecond a solve).
        """
        m, sectors = len(points), self.sectors
        out = np.zeros((m, sectors, 3))
        out[..., 2] = -1.0
        if self.tree is None or m == 0:
            return out
        k = min(_QUERY, len(self.points))
        dist, idx = self.tree.query(points, k=k, distance_upper_bound=self.config.static.search_radius_m)
        dist, idx = np.reshape(dist, (m, k)), np.reshape(idx, (m, k))
        ok = np.isfinite(dist) & (dist > 1e-9)
        obs = self.points[np.where(ok, idx, 0)]  # (m, k, 2); missing neighbours masked by ok
        away = np.asarray(points, dtype=float)[:, None, :] - obs
        angle = np.arctan2(-away[..., 1], -away[..., 0])  # direction from the point to the cell
        sector = ((angle + math.pi) / (2 * math.pi) * sectors).astype(int) % sectors
        rank = self._rank(dist, ok)
        hit = ok[:, None, :] & (sector[:, None, :] == np.arange(sectors)[None, :, None])  # (m, S, k)
        first = np.argmin(np.where(hit, rank[:, None, :], k), axis=2)
        found = np.take_along_axis(hit, first[..., None], axis=2)[..., 0]
        rows = np.arange(m)[:, None]
        a, o = away[rows, first][found], obs[rows, first][found]
        # batched matmul rounds as the 1-D dot products always did (a sum of products does not)
        n = a / np.sqrt((a[:, None, :] @ a[:, :, None])[:, 0])
        out[found] = np.column_stack([n, (n[:, None, :] @ o[:, :, None])[:, 0, 0] + self.clear_m])
        return out

    @staticmethod
    def _rank(dist: np.ndarray, ok: np.ndarray) -> np.ndarray:
        """(m, k) order of each usable neighbour by distance (k for unusable ones).

        Equidistant cells (common on a grid) are ordered as ``np.argsort`` orders the
        usable distances of each point, as the planner always has: another of two
        equally near cells is an equally valid plane, but it changes the solution in
        the last digits, and a fleet's run from there on.
        """
        rank = np.full(dist.shape, dist.shape[1])
        for i in range(len(dist)):
            usable = np.flatnonzero(ok[i])
            rank[i, usable[np.argsort(dist[i, usable])]] = np.arange(len(usable))
        return rank
