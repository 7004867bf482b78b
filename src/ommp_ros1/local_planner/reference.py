"""The reference path the local planner tracks, and projections onto it.

A :class:`ReferencePath` is the part of a global path the local planner uses:
``xy`` (n, 2) [m] and arc length ``s`` (n,) [m]; the global planner's
``GlobalPath`` (xy, yaw, curvature, s, weight) converts with
:meth:`ReferencePath.from_arrays`. A path of one point is a goal to stop at.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Optional, Tuple

import numpy as np
from scipy.spatial import cKDTree

from ..errors import InvalidState


@dataclass(frozen=True, eq=False)
class ReferencePath:
    """A polyline with arc length.

    Attributes:
        xy: (n, 2) points [m].
        s: (n,) arc length at each point [m], non-decreasing, s[0] may be > 0.
    """

    xy: np.ndarray
    s: np.ndarray

    @classmethod
    def from_arrays(cls, xy, s: Optional[np.ndarray] = None, what: str = "reference path") -> "ReferencePath":
        """Validate and build; ``s`` defaults to the cumulative chord length.

        Raises:
            InvalidState: wrong shape, non-finite values or decreasing ``s``; ``what`` names it.
        """
        xy = np.array(xy, dtype=float)
        if xy.ndim != 2 or xy.shape[1] != 2 or len(xy) == 0:
            raise InvalidState(f"{what}: xy must be (n, 2) with n >= 1, got shape {xy.shape}")
        if not np.all(np.isfinite(xy)):
            raise InvalidState(f"{what}: non-finite point at index {int(np.argmin(np.isfinite(xy).all(1)))}")
        chord = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])
        s = chord if s is None else np.array(s, dtype=float)
        if s.shape != (len(xy),) or not np.all(np.isfinite(s)) or np.any(np.diff(s) < -1e-9):
            raise InvalidState(f"{what}: s must be finite, non-decreasing and of length {len(xy)}")
        return cls(xy, s)

    @property
    def length(self) -> float:
        """Arc length from the first to the last point [m]."""
        return float(self.s[-1] - self.s[0])

    @property
    def end(self) -> np.ndarray:
        return self.xy[-1]

    @cached_property
    def _segments(self) -> tuple:
        """(start points, vectors, squared lengths, k-d tree of the points, half the longest segment)."""
        a, d = self.xy[:-1], np.diff(self.xy, axis=0)
        lengths2 = np.sum(d * d, axis=1)
        return a, d, np.maximum(lengths2, 1e-12), cKDTree(self.xy), 0.5 * float(np.sqrt(np.max(lengths2)))

    def project(self, points: np.ndarray) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Nearest points on the polyline to ``points`` (m, 2).

        Returns (s (m,), foot (m, 2), unit tangent (m, 2)). For a one-point path
        the tangent is (1, 0) and s is s[0]. Only segments that can be nearest are
        measured: the nearest segment is no farther than the nearest vertex (dv),
        so one of its ends lies within dv + half the longest segment; the answer
        is the brute-force one (ties too), at a fraction of the cost on a long path.
        """
        pts = np.atleast_2d(np.asarray(points, dtype=float))
        if len(self.xy) == 1:
            m = len(pts)
            return np.full(m, self.s[0]), np.repeat(self.xy, m, 0), np.tile([1.0, 0.0], (m, 1))
        if len(pts) == 1:
            return self._project_one(pts[0])
        a, d, dd, tree, half = self._segments
        vertex_dist, _ = tree.query(pts)
        near = np.unique(np.concatenate(tree.query_ball_point(pts, vertex_dist + half + 1e-9)).astype(int))
        seg = np.unique(np.clip(np.concatenate([near - 1, near]), 0, len(a) - 1))
        a, d, dd = a[seg], d[seg], dd[seg]
        rel = pts[:, None, :] - a[None]
        tau = np.clip(np.sum(rel * d[None], axis=2) / dd[None], 0.0, 1.0)
        foot = a[None] + tau[..., None] * d[None]
        best = np.argmin(np.sum((pts[:, None, :] - foot) ** 2, axis=2), axis=1)
        rows = np.arange(len(pts))
        index = seg[best]
        s = self.s[index] + tau[rows, best] * (self.s[index + 1] - self.s[index])
        tangent = d[best] / np.sqrt(dd[best])[:, None]
        return s, foot[rows, best], tangent

    def _project_one(self, point: np.ndarray) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`project` of one point, against every segment: for one point that is faster
        than the k-d tree's queries, with the same arithmetic (so the same answer)."""
        a, d, dd, _, _ = self._segments
        ax, ay, dx, dy = self._columns
        rx, ry = point[0] - ax, point[1] - ay
        tau = np.clip((rx * dx + ry * dy) / dd, 0.0, 1.0)
        fx, fy = ax + tau * dx, ay + tau * dy
        i = int(np.argmin((point[0] - fx) ** 2 + (point[1] - fy) ** 2))
        s = self.s[i] + tau[i] * (self.s[i + 1] - self.s[i])
        return np.array([s]), np.array([[fx[i], fy[i]]]), (d[i] / math.sqrt(dd[i]))[None]

    @cached_property
    def _columns(self) -> tuple:
        """The segments' start points and vectors as contiguous x and y columns."""
        a, d = self._segments[:2]
        return tuple(np.ascontiguousarray(c) for c in (a[:, 0], a[:, 1], d[:, 0], d[:, 1]))

    def point_at(self, s: float) -> np.ndarray:
        """Point (2,) at arc length ``s`` [m], clamped to the path's ends."""
        return np.array([np.interp(s, self.s, self.xy[:, 0]), np.interp(s, self.s, self.xy[:, 1])])

    def at(self, s: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """Points (m, 2) and unit tangents (m, 2) at arc lengths ``s`` (m,), clamped to the ends."""
        s = np.atleast_1d(np.asarray(s, dtype=float))
        if len(self.xy) == 1:
            return np.repeat(self.xy, len(s), 0), np.tile([1.0, 0.0], (len(s), 1))
        a, d, dd, _, _ = self._segments
        i = np.clip(np.searchsorted(self.s, s, "right") - 1, 0, len(a) - 1)
        span = self.s[i + 1] - self.s[i]
        tau = np.clip((s - self.s[i]) / np.where(span > 0, span, 1.0), 0.0, 1.0)
        return a[i] + tau[:, None] * d[i], d[i] / np.sqrt(dd[i])[:, None]

    def arc_length(self, point: np.ndarray) -> float:
        """Arc length [m] of the projection of ``point``."""
        return float(self.project(point)[0][0])

    def remaining(self, point: np.ndarray, s: Optional[float] = None) -> float:
        """Arc length [m] from the projection of ``point`` (or from ``s``, its :meth:`arc_length`
        if known) to the path's end."""
        return float(self.s[-1] - (self.arc_length(point) if s is None else s))
