"""Hierarchical priority (paper Section III.C/D, Algorithm 2).

A robot's weight is its remaining path length [m], updated at every solve.
Inside the communication radius R, a robot with a larger weight plans first;
a robot treats the local trajectories of every higher-priority neighbour as
moving obstacles and ignores lower ones. Equal weights are broken by id (the
smaller id, compared as strings, goes first), so any two robots agree on who
yields. Because both weights shrink as the robots move, the order of two
robots with nearly equal weights would flip back and forth exactly while one
is yielding to the other; :class:`PriorityMemory` keeps a pair's last order
until the weights differ by more than a hysteresis the other way (both robots
see the same published weights, so they flip together). The first decision
for a pair treats weights within the hysteresis as a tie, broken by id, so
two robots that see each other's weights a period apart still agree. People, forklifts and other robots outside the fleet are always of
higher priority.

Beyond the paper (the guard, ``guard.py``): a robot also keeps clear of where
a near lower-priority neighbour would stop if it braked now.

Beyond the paper: a fleet robot that is not on a solved plan (its solve failed
and it drives the fallback or brakes, it stopped, its planner died) outranks
everyone, on the trajectory it publishes. The paper's rule alone relies on the
lower robot getting out of the way; one that cannot solve cannot, and the
higher robot, ignoring it, drives into it. It keeps outranking for a hold
time after it was last seen off its plan: a robot in a conflict it cannot solve
alternates solved and failed periods, and a higher robot that ignored it in
every solved one would still drive into it.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from ..errors import InvalidState
from .cylinders import checked, interpolate


@dataclass(frozen=True, eq=False)
class TrajectoryObstacle:
    """A moving thing's predicted space-time trajectory.

    Attributes:
        id: robot or obstacle id (names the culprit in errors).
        times: (n,) absolute times [s], strictly increasing.
        xy: (n, 2) positions [m] at those times.
        radius_m: radius of the disc that covers it [m].
        weight: priority weight = remaining path length [m]; None for things
            outside the fleet, which are always higher priority.
        path_xy: (m, 2) the part of its global path it publishes over the
            horizon (for the replan trigger); None if unknown.
        committed: True if it follows a freshly solved plan. A robot that does
            not (its solve failed and it drives the fallback or brakes, it is
            stopped, its planner died) cannot get out of anybody's way, so it
            outranks everyone (``LocalPlanner`` keeps it whatever its weight).
        state0: (5,) its state [x, y, v_r, v_l, theta] at ``times[0]`` if it is a
            fleet robot; a higher-priority robot keeps clear of where it would
            stop if it braked now, from where its plan has it (``guard.py``).
    """

    id: str
    times: np.ndarray
    xy: np.ndarray
    radius_m: float
    weight: Optional[float] = None
    path_xy: Optional[np.ndarray] = None
    committed: bool = True
    state0: Optional[np.ndarray] = None

    def __post_init__(self) -> None:
        # checked once here: a neighbour's trajectory is looked up many times a period
        times, xy = checked(self.times, self.xy, f"obstacle {self.id}")
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "xy", xy)
        if not (np.isfinite(self.radius_m) and self.radius_m >= 0):
            raise InvalidState(f"obstacle {self.id}: radius must be finite and >= 0, got {self.radius_m}")
        if self.weight is not None and not np.isfinite(self.weight):
            raise InvalidState(f"obstacle {self.id}: non-finite weight {self.weight}")
        if self.state0 is not None and (np.shape(self.state0) != (5,) or not np.all(np.isfinite(self.state0))):
            raise InvalidState(f"obstacle {self.id}: state0 must be 5 finite numbers, got {self.state0!r}")

    def at(self, instants: np.ndarray) -> np.ndarray:
        """Positions (len(instants), 2) [m] at ``instants`` [s] (held before and after the trajectory)."""
        return interpolate(self.times, self.xy, instants)

    def segment(self, t: float) -> tuple:
        """(k, w): ``t`` [s] lies at fraction ``w`` of the segment from sample k to k + 1
        (``t`` inside the trajectory, which has at least two samples)."""
        times = self.times
        k = min(int(np.searchsorted(times, t, side="right")) - 1, len(times) - 2)
        return k, (t - times[k]) / (times[k + 1] - times[k])

    def position_at(self, t: float) -> np.ndarray:
        """Position (2,) [m] at one instant ``t`` [s]: :meth:`at` without its array overhead."""
        if t <= self.times[0]:
            return self.xy[0]
        if t >= self.times[-1]:
            return self.xy[-1]
        k, w = self.segment(t)
        return self.xy[k] + w * (self.xy[k + 1] - self.xy[k])


def outranks(other_id: str, other_weight: Optional[float], my_id: str, my_weight: float,
             tie_band_m: float = 0.0) -> bool:
    """True if ``other`` plans before this robot (and so is an obstacle to it).

    Larger weight first; weights within ``tie_band_m`` of each other are a tie,
    broken by id (the smaller string first); a ``None`` weight (not a fleet
    robot) always outranks.
    """
    if other_weight is None:
        return True
    if abs(other_weight - my_weight) > tie_band_m:
        return other_weight > my_weight
    if other_id == my_id:
        raise InvalidState(f"neighbour has this robot's own id {my_id!r}")
    return other_id < my_id


def planning_order(weights: dict) -> list:
    """Robot ids in the order they plan: descending weight, ties by ascending id."""
    return sorted(weights, key=lambda rid: (-weights[rid], rid))


class PriorityMemory:
    """Pairwise order with hysteresis (see module doc).

    Args:
        my_id: this robot's id.
        hysteresis_m: how much larger [m] the other side's weight must become to flip.
        off_plan_hold_s: how long [s] a neighbour last seen off a solved plan still outranks.
    """

    def __init__(self, my_id: str, hysteresis_m: float, off_plan_hold_s: float = 0.0) -> None:
        self.my_id, self.hysteresis_m, self.off_plan_hold_s = my_id, hysteresis_m, off_plan_hold_s
        self._order: dict = {}  # other id -> True if it outranks this robot
        self._off_plan: dict = {}  # other id -> last time [s] it was seen off a solved plan

    def outranks(self, other_id: str, other_weight: Optional[float], my_weight: float) -> bool:
        """Like :func:`outranks`, but a known pair keeps its order within the hysteresis."""
        if other_weight is None:
            return True
        known = self._order.get(other_id)
        if known is None or abs(other_weight - my_weight) > self.hysteresis_m:
            known = outranks(other_id, other_weight, self.my_id, my_weight, self.hysteresis_m)
        self._order[other_id] = known
        return known

    def off_plan(self, other_id: str, committed: bool, now: float) -> bool:
        """True if ``other`` is off a solved plan, or was within the hold before ``now`` [s]."""
        if not committed:
            self._off_plan[other_id] = now
        last = self._off_plan.get(other_id)
        return last is not None and now - last <= self.off_plan_hold_s + 1e-9

    def forget(self, other_id: str) -> None:
        """Drop a pair (the neighbour left the communication radius)."""
        self._order.pop(other_id, None)
        self._off_plan.pop(other_id, None)
