"""The occupancy grid every layer plans on.

``GridMap`` follows ``nav_msgs/OccupancyGrid``: ``data[row, col]`` holds -1
(unknown), 0 (free) or 1..100 (occupied), row 0 is the row of lowest y, and
``origin`` is the pose of the lower-left corner of cell (0, 0). Planning treats
every non-free cell, unknown included, as an obstacle.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import Tuple

import cv2
import numpy as np

from .errors import MapError

FREE = 0
OCCUPIED = 100
UNKNOWN = -1


@dataclass(frozen=True, eq=False)
class GridMap:
    """An occupancy grid with its metric frame.

    Attributes:
        data: int8 array (height, width) of OccupancyGrid values; row 0 = lowest y.
        resolution: cell edge length [m].
        origin: (x [m], y [m], yaw [rad]) of the lower-left corner of cell (0, 0).
        source: where the grid came from, for error messages.
    """

    data: np.ndarray
    resolution: float
    origin: Tuple[float, float, float] = (0.0, 0.0, 0.0)
    source: str = field(default="<memory>")

    def __post_init__(self) -> None:
        if self.data.ndim != 2 or self.data.size == 0:
            raise MapError(f"{self.source}: map data must be a non-empty 2-D array")
        if not (math.isfinite(self.resolution) and self.resolution > 0):
            raise MapError(f"{self.source}: resolution must be positive, got {self.resolution}")
        self.data.setflags(write=False)

    @property
    def height(self) -> int:
        """Number of rows (cells along y)."""
        return int(self.data.shape[0])

    @property
    def width(self) -> int:
        """Number of columns (cells along x)."""
        return int(self.data.shape[1])

    @property
    def size_m(self) -> Tuple[float, float]:
        """(width, height) of the map [m]."""
        return self.width * self.resolution, self.height * self.resolution

    @cached_property
    def blocked(self) -> np.ndarray:
        """Boolean (height, width): True where a cell is occupied or unknown."""
        out = self.data != FREE
        out.setflags(write=False)
        return out

    @property
    def free_share(self) -> float:
        """Share of cells that are known free, in [0, 1]."""
        return float(np.count_nonzero(~self.blocked)) / self.blocked.size

    def world_to_cell(self, x, y):
        """Map-frame points [m] to (row, col) integer indices (may lie outside the grid)."""
        ox, oy, yaw = self.origin
        dx, dy = np.asarray(x, dtype=float) - ox, np.asarray(y, dtype=float) - oy
        c, s = math.cos(yaw), math.sin(yaw)
        u, v = c * dx + s * dy, -s * dx + c * dy
        col = np.floor(u / self.resolution).astype(np.int64)
        row = np.floor(v / self.resolution).astype(np.int64)
        return row, col

    def cell_to_world(self, row, col):
        """(row, col) indices to the map-frame coordinates [m] of the cell centres."""
        ox, oy, yaw = self.origin
        u = (np.asarray(col, dtype=float) + 0.5) * self.resolution
        v = (np.asarray(row, dtype=float) + 0.5) * self.resolution
        c, s = math.cos(yaw), math.sin(yaw)
        return ox + c * u - s * v, oy + s * u + c * v

    def in_bounds(self, row, col):
        """True where (row, col) indexes a cell of the grid."""
        row, col = np.asarray(row), np.asarray(col)
        return (row >= 0) & (row < self.height) & (col >= 0) & (col < self.width)

    def contains(self, x, y):
        """True where map-frame points [m] lie on the grid."""
        return self.in_bounds(*self.world_to_cell(x, y))

    @cached_property
    def clearance(self) -> np.ndarray:
        """float32 (height, width): distance [m] from each cell centre to the nearest blocked cell.

        The distance is measured to the blocked cell's square, not its centre, so a
        disc of radius r centred on a cell touches no obstacle iff clearance > r
        (exact for the grid model). Blocked cells have clearance 0; the map border
        counts as blocked, since robots must not leave the map.
        """
        padded = np.pad(self.blocked, 1, constant_values=True)
        dist = cv2.distanceTransform((~padded).astype(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
        # Centre-to-centre distance d to the nearest blocked centre; the square's
        # boundary is at least d - 0.5*sqrt(2) and at most d - 0.5 away. Use the
        # exact point-to-square distance through a dilation test is costlier, so
        # take the conservative bound (never over-states the clearance).
        out = np.maximum(dist[1:-1, 1:-1] - 0.5 * math.sqrt(2.0), 0.0) * self.resolution
        out = out.astype(np.float32)
        out[self.blocked] = 0.0
        out.setflags(write=False)
        return out

    def inflate(self, radius: float) -> np.ndarray:
        """Configuration-space obstacles for a disc robot of ``radius`` [m].

        Returns a boolean (height, width) array, True where a disc centred on the
        cell centre would overlap a blocked cell square or leave the map.
        """
        if radius < 0:
            raise ValueError(f"radius must be >= 0, got {radius}")
        reach = int(math.ceil(radius / self.resolution + 0.5))
        offs = np.arange(-reach, reach + 1, dtype=float)
        gap = np.maximum(np.abs(offs) - 0.5, 0.0)
        kernel = ((gap[:, None] ** 2 + gap[None, :] ** 2) * self.resolution**2 < radius**2)
        kernel[reach, reach] = True
        padded = np.pad(self.blocked, reach, constant_values=True).astype(np.uint8)
        grown = cv2.dilate(padded, kernel.astype(np.uint8))
        return grown[reach:-reach, reach:-reach].astype(bool)

    def clearance_at(self, x: float, y: float, limit: float) -> float:
        """Exact distance [m] from the point (x, y) to the nearest blocked cell square.

        Only cells within ``limit`` [m] are examined, so the result is capped at
        ``limit``; points off the map give 0. Use it to check single poses
        (starts, goals, test samples); ``clearance`` is the field for planners.
        """
        return self.nearest_obstacle(x, y, limit)[0]

    def nearest_obstacle(self, x: float, y: float, limit: float):
        """(distance [m], (row, col) or None) of the nearest blocked cell to (x, y).

        Cells off the grid count as blocked (the cell returned is then outside
        the index range). The distance is exact to the cell's square and capped
        at ``limit``; None means nothing blocked lies within ``limit``.
        """
        ox, oy, yaw = self.origin
        c, s = math.cos(yaw), math.sin(yaw)
        u = (c * (x - ox) + s * (y - oy)) / self.resolution
        v = (-s * (x - ox) + c * (y - oy)) / self.resolution
        if not (0 <= u < self.width and 0 <= v < self.height):
            return 0.0, (int(math.floor(v)), int(math.floor(u)))
        reach = int(math.ceil(limit / self.resolution)) + 1
        r0, c0 = int(v) - reach, int(u) - reach
        pad = reach + 1
        window = np.pad(self.blocked, pad, constant_values=True)[
            r0 + pad: r0 + pad + 2 * reach + 1, c0 + pad: c0 + pad + 2 * reach + 1
        ]
        rows, cols = np.nonzero(window)
        if rows.size == 0:
            return float(limit), None
        gx = np.maximum(np.abs(cols + c0 + 0.5 - u) - 0.5, 0.0)
        gy = np.maximum(np.abs(rows + r0 + 0.5 - v) - 0.5, 0.0)
        dist = np.sqrt(gx**2 + gy**2)
        best = int(np.argmin(dist))
        cell = (int(rows[best] + r0), int(cols[best] + c0))
        if dist[best] * self.resolution >= limit:
            return float(limit), None
        return float(dist[best] * self.resolution), cell
