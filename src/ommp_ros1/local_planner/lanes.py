"""Keep right: the line a robot tracks runs beside its global path, on the path's right.

Beyond the paper. Global paths run down the middle of the aisles, so two robots
that meet head-on in an aisle track one line, and the NLP's lateral path error
(weight 100) holds each of them on it until its barrier says otherwise: in a
1.8 m aisle the two convoys of warehouse-16 met so, their solves failed, and
robots braked into one another. With both shifted to their right by half of d0
(``LanesConfig.offset_m``), robots met head-on already pass each other, as
traffic does. The shift is as large as the map allows with a gap to the walls,
smaller on the inside of tight turns (no loops), changes along the path at most
at ``slope`` and is 0 at both ends (the robot starts and stops where it was
told). Where an aisle is too narrow for a lane (the queuing scenario's 1 m
passage) the shift is 0 and the paper's behaviour is unchanged.
"""
from __future__ import annotations

from typing import Callable, Optional

import numpy as np
from scipy.ndimage import minimum_filter1d, uniform_filter1d

from .config import LanesConfig
from .reference import ReferencePath
from .static import StaticObstacles

# The line rejoins the path this far before its end [m]: the goal line lies across the last
# stretch, and coming in at an angle a robot overshot it and turned on the spot (warehouse-8).
_END_STRAIGHT_M = 0.5
Free = Callable[[np.ndarray], np.ndarray]  # (n, 2) points -> (n,) True where a disc there keeps the gap


class Lanes:
    """``keep_right`` on one map: what a robot tracks, and what its neighbours expect it to.

    Args:
        config: the lanes settings.
        static: the map's obstacles (None: open space).
    """

    def __init__(self, config: LanesConfig, static: Optional[StaticObstacles]) -> None:
        self.config = config
        self._free = None if static is None else (lambda p: static.keeps_gap(p, config.wall_gap_m))

    def of(self, reference: ReferencePath) -> ReferencePath:
        """The line tracked along ``reference``."""
        return keep_right(reference, self.config, self._free)

    def points(self, xy: np.ndarray) -> np.ndarray:
        """The tracked line's points for a path's points ``xy`` (n, 2), one for one."""
        if len(xy) < 3 or self.config.offset_m <= 0:
            return xy
        return self.of(ReferencePath.from_arrays(xy, what="neighbour path")).xy


def keep_right(reference: ReferencePath, config: LanesConfig, free: Optional[Free]) -> ReferencePath:
    """``reference`` shifted to its right (module doc); itself when off, too short, or a point."""
    xy, s = reference.xy, reference.s
    if config.offset_m <= 0 or len(xy) < 3 or reference.length <= 0:
        return reference
    tangent = np.gradient(xy, axis=0)
    norm = np.hypot(tangent[:, 0], tangent[:, 1])
    if np.any(norm <= 1e-12):
        return reference  # repeated points: no direction to shift across
    tangent /= norm[:, None]
    right = np.column_stack([tangent[:, 1], -tangent[:, 0]])
    shift = np.minimum(_free_shift(xy, right, config, free), _inside_of_turns(tangent, s))
    shift = _rate_limited(_smoothed(shift, s, config.smooth_m), s, config.slope)
    if not np.any(shift > 0):
        return reference
    shifted = xy + shift[:, None] * right
    chord = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(shifted, axis=0).T))])
    return ReferencePath(shifted, s[0] + chord)


def _free_shift(xy: np.ndarray, right: np.ndarray, config: LanesConfig, free: Optional[Free]) -> np.ndarray:
    """The largest shift at each point up to which every tried shift keeps the gap to the map."""
    levels = np.linspace(0.0, config.offset_m, config.levels + 1)[1:]
    if free is None:
        return np.full(len(xy), config.offset_m)
    tried = (xy[None] + levels[:, None, None] * right[None]).reshape(-1, 2)
    ok = np.asarray(free(tried), dtype=bool).reshape(len(levels), len(xy))
    reached = np.cumprod(ok, axis=0).sum(axis=0)  # free levels in a row from the path outwards
    return np.concatenate([[0.0], levels])[reached]


def _inside_of_turns(tangent: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Half the turning radius where the path turns right (towards the shift), inf elsewhere."""
    heading = np.unwrap(np.arctan2(tangent[:, 1], tangent[:, 0]))
    ds = np.gradient(s)
    curvature = np.gradient(heading) / np.where(ds > 1e-12, ds, 1e-12)
    return np.where(curvature < 0, 0.5 / np.maximum(-curvature, 1e-12), np.inf)


def _smoothed(shift: np.ndarray, s: np.ndarray, half_m: float) -> np.ndarray:
    """``shift`` without steps: the smallest within ``half_m`` of each point, averaged over as
    far, so never more than ``shift`` anywhere (a point's average takes only minima of windows
    that hold it)."""
    spacing = float(np.median(np.diff(s)))
    half = int(np.ceil(half_m / spacing)) if spacing > 0 else 0
    if half < 1:
        return shift
    finite = np.minimum(shift, np.max(shift[np.isfinite(shift)], initial=0.0))
    lowest = minimum_filter1d(finite, 2 * half + 1, mode="nearest")
    return np.minimum(uniform_filter1d(lowest, 2 * half + 1, mode="nearest"), finite)


def _rate_limited(shift: np.ndarray, s: np.ndarray, slope: float) -> np.ndarray:
    """``shift`` lowered so that it changes by at most ``slope`` per metre, is 0 at the start and
    over the last ``_END_STRAIGHT_M``."""
    out = np.minimum(shift, slope * np.minimum(s - s[0], np.maximum(s[-1] - s - _END_STRAIGHT_M, 0.0)))
    out = out.tolist()
    for i in range(1, len(out)):
        out[i] = min(out[i], out[i - 1] + slope * (s[i] - s[i - 1]))
    for i in range(len(out) - 2, -1, -1):
        out[i] = min(out[i], out[i + 1] + slope * (s[i + 1] - s[i]))
    return np.maximum(np.array(out), 0.0)
