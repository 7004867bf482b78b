"""The replan trigger of Algorithm 2 and the path choice of Algorithm 3.

The flag rises when either
* a higher-priority neighbour's global path over the horizon (the part it
  publishes, P_{g,t}) comes within d0 of this robot's local trajectory: the
  two share a "common set", so this robot would have to wait for it; or
* the robot has made no progress (its remaining path length has not dropped
  by ``progress_min_m``) for ``stall_time_s``.
It falls again once a new path has been accepted or rejected
(:meth:`ReplanTrigger.reset`). :func:`avoid_points` is what the robot then asks
the global planner to avoid; the travel-time comparison that decides which path
to follow is ``global_planner.replanning.choose_path``.
"""
from __future__ import annotations

import math
from typing import Iterable, Optional

import numpy as np

from .config import TriggerConfig
from .cylinders import segment_distance


def _polyline_gap(a: np.ndarray, b: np.ndarray) -> float:
    """Smallest distance [m] between the vertices of polyline ``a`` and the segments of ``b``."""
    if len(b) == 1:
        return float(np.min(np.hypot(*(a - b[0]).T)))
    start, end = b[:-1][None], b[1:][None]
    rel_a = start - a[:, None]
    rel_b = end - a[:, None]
    return float(np.min(segment_distance(rel_a, rel_b)))


def _boxes_apart(a: np.ndarray, b: np.ndarray, gap_m: float) -> bool:
    """True if the bounding boxes of points ``a`` and ``b`` (n, 2) lie ``gap_m`` [m] or more apart."""
    dx = max(float(a[:, 0].min() - b[:, 0].max()), float(b[:, 0].min() - a[:, 0].max()), 0.0)
    dy = max(float(a[:, 1].min() - b[:, 1].max()), float(b[:, 1].min() - a[:, 1].max()), 0.0)
    return math.hypot(dx, dy) >= gap_m + 1e-9  # the slack covers rounding where the two are equal


class ReplanTrigger:
    """Decides when to ask the global planner for a new path (Algorithm 2).

    Args:
        config: thresholds.
    """

    def __init__(self, config: TriggerConfig) -> None:
        self.config = config
        self.raised = False
        self.reason = ""
        # Raised by a stall: the robot's pace along its path was below this [m/s] however much
        # progress its plans showed (None otherwise); Algorithm 3's T_opti must not use more.
        self.max_pace_mps: Optional[float] = None
        self._best: Optional[float] = None  # smallest remaining length seen [m]
        self._since = 0.0  # time of the last progress [s]

    def reset(self, now: float) -> None:
        """Lower the flag (a new path was accepted or rejected) and restart the stall clock."""
        self.raised, self.reason, self._best, self._since = False, "", None, now
        self.max_pace_mps = None

    def pause(self, now: float, seconds: float) -> None:
        """Leave ``seconds`` [s] out of the stall clock: time in which this robot had no plan on
        time (its own solves late on an overloaded computer), which says nothing about its path.

        An 8-robot ROS demo on 2 cores, every robot slowed by its own late solves, asked for a
        new path every few seconds (81 replans for one robot in 700 s, driving 35 m of a 24 m
        path). The simulator's solves are never late, so it never pauses.
        """
        if seconds > 0.0:
            self._since = min(self._since + seconds, now)

    def update(self, now: float, remaining_m: float, local_xy: np.ndarray,
               higher_paths: Iterable[np.ndarray], d0_m: float) -> bool:
        """Feed one planning cycle; returns the (possibly newly raised) flag.

        Args:
            now: time [s].
            remaining_m: this robot's remaining path length [m].
            local_xy: (n, 2) this robot's planned local trajectory [m].
            higher_paths: higher-priority neighbours' global paths over the horizon, (m, 2) each.
            d0_m: safety distance [m].
        """
        if self._best is None or remaining_m < self._best - self.config.progress_min_m:
            self._best, self._since = remaining_m, now
        if remaining_m < self.config.progress_min_m:
            return self.raised  # at the goal: standing still is progress
        # A stall counts even while a common set holds the flag up: near its goal only a stall
        # gets a robot a new path (the simulator's replan_min_remaining_m), and T_opti its bound.
        if self.max_pace_mps is None and now - self._since >= self.config.stall_time_s:
            self.raised, self.reason = True, f"no progress for {now - self._since:.1f} s"
            self.max_pace_mps = self.config.progress_min_m / (now - self._since)
        local = np.asarray(local_xy, float)
        for path in higher_paths:
            if self.raised or path is None or len(path) == 0:
                break
            path = np.asarray(path, float)
            if _boxes_apart(local, path, d0_m):
                continue  # cheaper than the gap, which the boxes' distance bounds from below
            if _polyline_gap(local, path) < d0_m:
                self.raised, self.reason = True, "common set with a higher-priority neighbour's path"
        return self.raised


def avoid_points(here_xy, higher: Iterable, radius_m: float) -> Optional[np.ndarray]:
    """(k, 2) points [m] of the regions a replan request asks Algorithm 3 to avoid, or None.

    ``higher`` holds the neighbours that outrank the robot (``TrajectoryObstacle``s: ``xy``,
    the trajectory they published, and ``path_xy``, the part of their global path over the
    horizon or None); those whose trajectory never comes within ``radius_m`` of ``here_xy``
    are left out. Lower robots are not avoided, as in the paper: they get out of the way.
    Over 32 seeded runs (nineteenth session) avoiding every neighbour made random-8's
    median makespan 2.42 x its bound instead of 1.32 x. The simulator and the local
    planner node both ask with this, so a replan over ROS avoids what the simulator's do.
    """
    here = np.asarray(here_xy, dtype=float)
    parts = []
    for o in higher:
        if float(np.min(np.hypot(*(o.xy - here).T))) <= radius_m:
            parts.append(o.xy)
            if o.path_xy is not None:
                parts.append(o.path_xy)
    return np.concatenate(parts) if parts else None
