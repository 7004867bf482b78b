"""Clamped NURBS fitting of an AGS path, with continuous collision checking (Section III.C).

The fit points are cells of the AGS path (its Douglas-Peucker vertices, or all
its turning points, and both ends, with the exact start and goal in place of
their cells' centres). They are the control
points of a clamped NURBS curve (``scipy.interpolate.BSpline`` on homogeneous
coordinates, chord-length knot averaging), so the curve stays in the convex hull of
nearby fit points and ends exactly at start and goal. The fit parameter of a fit
point is its Greville abscissa; every span between consecutive fit parameters is
checked against the configuration space by ``GridChecker``. Where a span collides,
the AGS path point halfway (by index) between its two fit points becomes a new fit
point and the curve is refitted (where the two fit points are adjacent path
points, they are repeated instead); with more fit points the curve follows the
collision-free AGS polyline ever closer. After ``max_rounds`` rounds the fit fails
with ``FitError``.

``fit_path`` returns a ``Curve`` sampled at <= ``sample_spacing_m`` with heading,
signed curvature and arc length.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, List, Optional, Sequence, Tuple

import cv2
import numpy as np
from scipy.interpolate import BSpline

from ..errors import FitError
from .config import FitConfig

# Samples closer than one cell cross at most one row and one column boundary per
# step, which the diagonal test below covers; keep a margin below 1.
MAX_GAP_CELLS = 0.9
WorldToCell = Callable[[np.ndarray, np.ndarray], Tuple[np.ndarray, np.ndarray]]


@dataclass(frozen=True)
class Curve:
    """A fitted curve, sampled.

    Attributes:
        xy: float (n, 2) points [m]; xy[0] is the start, xy[-1] the goal.
        yaw: float (n,) tangent heading [rad].
        curvature: float (n,) signed curvature [1/m] (positive = turning left).
        s: float (n,) arc length from the start [m].
        fit_points: number of fit (control) points of the final curve.
        rounds: fitting rounds used (1 = the first fit was collision-free).
    """

    xy: np.ndarray
    yaw: np.ndarray
    curvature: np.ndarray
    s: np.ndarray
    fit_points: int
    rounds: int

    @property
    def length_m(self) -> float:
        """Arc length of the whole curve [m]."""
        return float(self.s[-1])


class GridChecker:
    """Continuous collision test of densely sampled curves against a free-cell mask.

    Every sample's cell must be free, and where two consecutive samples lie in
    diagonal neighbours both cells between them must be free too: with samples
    closer than half a cell this visits every cell the curve crosses.

    Args:
        free: bool (height, width), True where the robot's centre may be.
        world_to_cell: maps x, y arrays [m] to row, col integer arrays.
        cell_m: cell edge length [m]; consecutive samples must be closer than
            ``MAX_GAP_CELLS`` of it.
    """

    def __init__(self, free: np.ndarray, world_to_cell: WorldToCell, cell_m: float) -> None:
        self.free = free
        self.world_to_cell = world_to_cell
        self.max_gap_m = MAX_GAP_CELLS * cell_m

    def _free_at(self, row: np.ndarray, col: np.ndarray) -> np.ndarray:
        h, w = self.free.shape
        inside = (row >= 0) & (row < h) & (col >= 0) & (col < w)
        out = np.zeros(row.shape, dtype=bool)
        out[inside] = self.free[row[inside], col[inside]]
        return out

    def hits(self, xy: np.ndarray) -> np.ndarray:
        """bool (m,): True where sample i, or the step from sample i-1 to i, meets a blocked cell."""
        row, col = self.world_to_cell(xy[:, 0], xy[:, 1])
        bad = ~self._free_at(row, col)
        if len(xy) > 1:
            corner = (row[1:] != row[:-1]) & (col[1:] != col[:-1])
            side = ~self._free_at(row[:-1], col[1:]) | ~self._free_at(row[1:], col[:-1])
            bad[1:] |= corner & side
        return bad

    def cell_of(self, point: np.ndarray) -> Tuple[int, int]:
        """The (row, col) cell of one point [m]."""
        row, col = self.world_to_cell(point[0:1], point[1:2])
        return int(row[0]), int(col[0])


def turning_indices(cells: np.ndarray) -> List[int]:
    """Indices of a cell path's endpoints and of the cells where the step direction changes."""
    n = len(cells)
    if n < 3:
        return list(range(n))
    steps = np.diff(cells, axis=0)
    turns = np.nonzero(np.any(steps[1:] != steps[:-1], axis=1))[0] + 1
    return [0] + turns.tolist() + [n - 1]


def key_indices(cells: np.ndarray, tolerance_cells: float) -> List[int]:
    """Initial fit points of a cell path: its Douglas-Peucker vertices (OpenCV's
    ``approxPolyDP``, within ``tolerance_cells``), or every turning point if the
    tolerance is 0. An 8-connected path approximating a slanted line turns at
    almost every step; fitting only the vertices that matter gives a smoother curve,
    and the refinement rounds add path points back wherever a span collides.
    """
    if tolerance_cells <= 0 or len(cells) < 3:
        return turning_indices(cells)
    pts = np.ascontiguousarray(cells[:, ::-1], dtype=np.int32).reshape(-1, 1, 2)
    approx = cv2.approxPolyDP(pts, float(tolerance_cells), False).reshape(-1, 2)[:, ::-1]
    index = {c: i for i, c in enumerate(map(tuple, cells.tolist()))}  # cells are never revisited
    return sorted({index[c] for c in map(tuple, approx.tolist())} | {0, len(cells) - 1})


def _ensure_count(keys: List[int], wanted: int) -> List[int]:
    """Bisect the widest index gaps until there are ``wanted`` keys (or no gap is left)."""
    keys = sorted(set(keys))
    while len(keys) < wanted:
        gaps = np.diff(keys)
        widest = int(np.argmax(gaps))
        if gaps[widest] < 2:
            break
        keys.insert(widest + 1, keys[widest] + int(gaps[widest]) // 2)
    return keys


def _build(ctrl: np.ndarray, weights: np.ndarray, degree: int) -> Tuple[BSpline, np.ndarray]:
    """Clamped NURBS through homogeneous coordinates; returns it and the Greville abscissae."""
    k = min(degree, len(ctrl) - 1)
    chord = np.linalg.norm(np.diff(ctrl, axis=0), axis=1)
    u = np.concatenate([[0.0], np.cumsum(np.maximum(chord, 1e-9))])
    u /= u[-1]
    inner = _window_means(u[1:-1], k)  # de Boor's knot averaging
    knots = np.concatenate([np.zeros(k + 1), inner, np.ones(k + 1)])
    homogeneous = np.column_stack([ctrl * weights[:, None], weights])
    spline = BSpline(knots, homogeneous, k)
    greville = _window_means(knots[1:-1], k)
    return spline, greville


def _window_means(values: np.ndarray, k: int) -> np.ndarray:
    """Means of every run of ``k`` consecutive values (empty if fewer than k)."""
    if len(values) < k:
        return np.empty(0)
    total = np.concatenate([[0.0], np.cumsum(values)])
    return (total[k:] - total[:-k]) / k


def _points(spline: BSpline, u: np.ndarray) -> np.ndarray:
    """Points of the rational curve at parameters ``u``."""
    a = spline(u)
    return a[:, :2] / a[:, 2:3]


def _evaluate(spline: BSpline, u: np.ndarray) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Points, first and second derivatives of the rational curve at parameters ``u``."""
    a, a1 = spline(u), spline(u, nu=1)
    a2 = spline(u, nu=2) if spline.k >= 2 else np.zeros_like(a)
    w, w1, w2 = a[:, 2:3], a1[:, 2:3], a2[:, 2:3]
    p = a[:, :2] / w
    d1 = (a1[:, :2] - w1 * p) / w
    d2 = (a2[:, :2] - 2.0 * w1 * d1 - w2 * p) / w
    return p, d1, d2


def _span_samples(spline: BSpline, ctrl: np.ndarray, greville: np.ndarray,
                  step: float, max_gap: float) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sample every span [g_i, g_i+1] with gaps of at most ``max_gap`` [m].

    A span starts with one sample per ``step`` [m] of its control-polygon edge; a
    span with a wider gap (uneven parameter speed) is resampled from its measured
    length until none is left. Returns parameters, points and span index of every
    sample.
    """
    chord = np.linalg.norm(np.diff(ctrl, axis=0), axis=1)
    counts = np.maximum(np.ceil(chord / step).astype(int), 1)
    for _ in range(12):
        span = np.repeat(np.arange(len(counts)), counts)
        first = np.cumsum(counts) - counts
        frac = (np.arange(len(span)) - first[span]) / counts[span]
        u = np.append(greville[span] + frac * np.diff(greville)[span], greville[-1])
        xy = _points(spline, u)
        gaps = np.linalg.norm(np.diff(xy, axis=0), axis=1)
        too_wide = np.bincount(span, weights=gaps > max_gap, minlength=len(counts)) > 0
        if not too_wide.any():
            break
        # resize each wide span from its measured length (at least doubling it)
        length = np.bincount(span, weights=gaps, minlength=len(counts))
        wanted = np.ceil(1.5 * length / step).astype(int)
        counts = np.where(too_wide, np.maximum(wanted, counts * 2), counts)
    return u, xy, np.append(span, len(counts) - 1)


def _refine(keys: List[int], bad_spans: Sequence[int], degree: int) -> List[int]:
    """New fit points for the colliding spans.

    A span with path points between its fit points gets the middle one. A span
    joining adjacent path points cannot be halved: its fit points are repeated
    instead (up to ``degree`` copies, so the curve interpolates them and falls
    back onto the free polyline), and the nearest span on each side within
    ``degree`` spans that can be halved is halved, since those fit points shape
    this span too.
    """
    new: List[int] = []

    def halve(j: int) -> bool:
        if 0 <= j < len(keys) - 1 and keys[j + 1] - keys[j] >= 2:
            new.append((keys[j] + keys[j + 1]) // 2)
            return True
        return False

    for i in bad_spans:
        if halve(i):
            continue
        for p in (keys[i], keys[i + 1]):
            if keys.count(p) + new.count(p) < degree:
                new.append(p)
        for side in (-1, 1):
            any(halve(i + side * d) for d in range(1, degree + 1))
    return sorted(keys + sorted(set(new) - set(keys)) + [p for p in new if p in keys])


def _resample(spline: BSpline, u_check: np.ndarray, spacing: float,
              fit_points: int, rounds: int) -> Curve:
    """Sample the curve uniformly in arc length at <= ``spacing`` [m].

    The arc-length table comes from the check samples refined fourfold; should a
    gap still exceed ``spacing`` the sample count grows until none does.
    """
    sub = np.linspace(0.0, 1.0, 4, endpoint=False)
    u_dense = np.append((u_check[:-1, None] + np.diff(u_check)[:, None] * sub).ravel(), u_check[-1])
    ds = np.linalg.norm(np.diff(_points(spline, u_dense), axis=0), axis=1)
    s_dense = np.concatenate([[0.0], np.cumsum(ds)])
    keep = np.concatenate([[True], ds > 1e-12])
    length = float(s_dense[-1])
    n = max(int(math.ceil(length / (0.95 * spacing))) + 1, 2)
    for _ in range(20):
        s = np.linspace(0.0, length, n)
        xy, d1, d2 = _evaluate(spline, np.interp(s, s_dense[keep], u_dense[keep]))
        if np.linalg.norm(np.diff(xy, axis=0), axis=1).max(initial=0.0) <= spacing:
            break
        n = int(n * 1.05) + 1
    speed = np.linalg.norm(d1, axis=1)
    yaw = np.arctan2(d1[:, 1], d1[:, 0])
    with np.errstate(divide="ignore", invalid="ignore"):
        curvature = (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / speed**3
    curvature = np.where(speed > 1e-9, curvature, 0.0)
    return Curve(xy=xy, yaw=yaw, curvature=curvature, s=s, fit_points=fit_points, rounds=rounds)


def fit_path(polyline: np.ndarray, keys: List[int], checker: GridChecker, cfg: FitConfig,
             check_step_m: float, robot: str = "", weights: Optional[np.ndarray] = None) -> Curve:
    """Fit a collision-free clamped NURBS to a collision-free polyline.

    Args:
        polyline: float (n, 2) AGS path [m], exact start first and exact goal last.
        keys: indices into ``polyline`` of the initial fit points (must include 0 and n-1).
        checker: the configuration-space test.
        cfg: degree, rounds, output spacing.
        check_step_m: first sampling step of the collision check [m]; spans are
            sampled finer until no gap exceeds ``checker.max_gap_m``.
        robot: robot id, for error messages.
        weights: optional NURBS weight per polyline point (default 1).

    Raises:
        FitError: still colliding after ``cfg.max_rounds`` rounds, naming robot and cell.
    """
    weights = np.ones(len(polyline)) if weights is None else np.asarray(weights, dtype=float)
    if len(polyline) == 1 or np.allclose(polyline[0], polyline[-1]) and len(polyline) == 2:
        polyline = np.array([polyline[0], polyline[-1] + 1e-9])
    keys = _ensure_count(list(keys), cfg.degree + 1)
    for rounds in range(1, cfg.max_rounds + 1):
        ctrl = polyline[keys]
        spline, greville = _build(ctrl, weights[keys], cfg.degree)
        u, xy, span = _span_samples(spline, ctrl, greville, check_step_m, checker.max_gap_m)
        hit = checker.hits(xy)
        if not hit.any():
            return _resample(spline, u, cfg.sample_spacing_m, len(keys), rounds)
        refined = _refine(keys, np.unique(span[hit]).tolist(), cfg.degree)
        if len(refined) == len(keys):
            break
        keys = refined
    first = xy[np.argmax(hit)]
    raise FitError(
        f"robot {robot}: curve fitting still collides at cell {checker.cell_of(first)} "
        f"after {rounds} round(s)", robot=robot, cell=checker.cell_of(first))
