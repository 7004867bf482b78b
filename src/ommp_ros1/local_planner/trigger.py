"""The replan trigger of Algorithm 2 and the path choice of Algorithm 3.

The flag rises when either
* a higher-priority neighbour's global path over the horizon (the part it
  publishes, P_{g,t}) comes within d0 of this robot's local trajectory: the
  two share a "common set", so this robot would have to wait for it; or
* the robot has made no progress (its remaining path length has not dropped
  by ``progress_min_m``) for ``stall_time_s``.
It falls again once a new path has been accepted or rejected
(:meth:`ReplanTrigger.reset`). :func:`prefer_new_path` is the travel-time
comparison that decides which path to follow.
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


def prefer_new_path(passed_m: float, elapsed_s: float, new_length_m: float, remaining_m: float,
                    planned_m: float, planned_time_s: float) -> bool:
    """Algorithm 3's choice: True if the new path is expected to be faster.

    With the mean speed so far v = passed / elapsed, T_new = new_length / v and
    T_old = planned_time + (remaining - planned) / v, where ``planned_m`` is the
    distance the current local plan covers in ``planned_time_s`` (the time it
    would spend waiting is in there). A robot that has not moved yet compares
    lengths.
    """
    if passed_m <= 0.0 or elapsed_s <= 0.0:
        return new_length_m < remaining_m
    v = passed_m / elapsed_s
    return new_length_m / v < planned_time_s + max(remaining_m - planned_m, 0.0) / v
