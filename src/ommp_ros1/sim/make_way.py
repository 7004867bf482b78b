"""The make-way rule: a robot steps aside for a robot it shuts in (beyond the paper).

OM-MP parks a robot that arrived: in the simulator it is a fixed obstacle and a
closed disc in every replan (``fleet.py``). Parked in a corridor, it shuts in
the robots that need to pass: in MovingAI warehouse-10-20-10-2-1 with 100
robots, a36 parked in a 1 m aisle and four robots queued behind it for the
rest of the run, their replans finding 133 m ways round that the front one
could not turn back to. MAPF solvers let agents step off their goals; this
rule does, every solve period, when ``make_way`` is on:

1. **Who is shut in.** A driving robot that made no progress for
   ``make_way_after_s`` (checked at most that often) is planned to its goal
   as if nobody were parked (the global planner's plain search, one-way
   rules kept). The robots parked within two radii plus ``parked_margin_m``
   of that *open way* shut it in if the replans' way round them (every
   parked robot closed) is longer by more than ``make_way_detour_m``, or does
   not exist.
2. **Step aside.** Each of them is sent to a refuge (``refuge.py``): the
   nearest place reachable without driving through another robot, clear of
   the open way and of the other robots' goals (preferably of every driving
   robot's way too). Only if every one of them has a refuge do they go, and
   the shut-in robot then takes its open way. While away a robot is not
   arrived: its arrival is the time it is back at its goal.
3. **Wait, then go back.** At its refuge it parks again (a fixed obstacle).
   It drives back to its goal once no other driving robot's way, in the next
   ``AHEAD_M`` of it (all of it, for the robots it made way for), passes
   within the clearance of that goal (the queue has gone through) nor of the
   narrow parts of the way back (where two robots cannot pass: it would meet
   them head-on), or after ``make_way_max_s`` in any case.
4. **Head-on where two cannot pass.** The same robot, stalled for twice
   ``make_way_after_s``, with a lower-priority robot as long stalled on its
   way ahead whose own way runs back through it (each has to go through the
   other), both where the map's clearance is under the refuges' (two radii
   and a margin): the lower one steps aside to a refuge clear of the higher
   one's way, and goes back as in 3. MovingAI-100's a16 and a42 stood so in a
   1 m aisle for 112 s, each replanned every 2-3 s onto the same way through
   the other (a replan avoids only the higher-priority robots).

The ROS nodes do not run this rule: there an arrived robot's local planner
keeps solving with weight 0 and yields as the paper's rule makes it
(``global_planner/blockers.py``).
"""
from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from typing import Dict, Optional, Set, Tuple

import numpy as np
from scipy.spatial import cKDTree

from ..errors import PlannerError
from .refuge import RefugeFinder, remaining_way

LOG = logging.getLogger(__name__)
AHEAD_M = 15.0  # a robot whose way passes a goal within this much of its path is about to pass it [m]
RETRY_S = 0.5  # a way back that met someone is searched again after this long [s]


@dataclass
class Away:
    """A robot sent to a refuge: for whom, where to, since when [s], whether it waits there."""

    shut_in: Set[str]
    refuge: Tuple[float, float]
    since: float
    waiting: bool = False
    retry_at: float = -math.inf  # the way back is not searched again before this [s]


class MakeWay:
    """The rule above (see module doc).

    Args:
        fleet: the ``fleet.Fleet`` (robots, global planner, stall monitor, refuges).
    """

    def __init__(self, fleet) -> None:
        self.fleet = fleet
        self.refuges = RefugeFinder(fleet, strict=False)
        self.away: Dict[str, Away] = {}
        self._checked: Dict[str, float] = {}  # robot -> when its open way was last checked [s]
        self.events: list = []

    def step(self, now: float) -> None:
        """Park or send back the robots away, then clear the way of every robot shut in."""
        for rid in sorted(self.away):
            self._update(now, rid)
        fleet, after = self.fleet, self.fleet.config.make_way_after_s
        for robot in fleet.robots:
            if not robot.active or robot.id in self.away or fleet.stall.idle_s(now, robot.id) < after:
                continue
            if fleet.policy is not None and robot.id in fleet.policy.giving_way:
                continue
            if now - self._checked.get(robot.id, -math.inf) < after:
                continue
            self._checked[robot.id] = now
            if not self._clear_way(now, robot):
                self._clear_head_on(now, robot)

    # ---- 1 and 2: who is shut in, step aside -------------------------------------------
    def _clear_way(self, now: float, robot) -> bool:
        """Send the parked robots that shut ``robot`` in to refuges; True if it sent any."""
        fleet = self.fleet
        goal = (robot.spec.goal.x, robot.spec.goal.y)
        parked = [r for r in fleet.robots if r.arrived_at is not None]
        if not parked:
            return False
        try:
            way = fleet.global_planner.plan(robot.id, robot.xy, goal)
        except PlannerError:
            return False
        disc_m = fleet.parked_radius_m
        gaps = cKDTree(way.xy).query(np.array([r.xy for r in parked]))[0]
        blockers = [r for r, gap in zip(parked, gaps)
                    if gap < disc_m and math.hypot(r.xy[0] - goal[0], r.xy[1] - goal[1]) >= disc_m]
        if not blockers or not self._detour_too_long(robot, goal, way, parked):
            return False
        sent = self._refuges_for(blockers, robot, way.xy)
        if sent is None:
            LOG.info("t = %.2f s: %s is shut in by %s, who have no refuge", now, robot.id,
                     ", ".join(r.id for r in blockers))
            return False
        for blocker, (path, xy) in sent:
            self._send(now, blocker, robot, path, xy)
        robot.follow(way)
        robot.planner.trigger.reset(now)
        return True

    def _clear_head_on(self, now: float, robot) -> None:
        """A lower-priority robot standing head-on in ``robot``'s way where two cannot pass steps aside."""
        fleet = self.fleet
        # stalled twice as long: warehouse-32's r23 and r26 stood head-on for 4 s and would have passed
        # each other by themselves; sent back, r26 arrived 9.8 s later
        stalled_s = 2 * fleet.config.make_way_after_s
        if fleet.stall.idle_s(now, robot.id) < stalled_s:
            return
        ahead = _within_path(remaining_way(robot), AHEAD_M)
        for other in fleet.robots:
            if other is robot or not other.active or other.id in self.away or not fleet.ranks_above(robot, other):
                continue
            if fleet.stall.idle_s(now, other.id) < stalled_s or not self._head_on(ahead, other):
                continue
            if len(self._narrow(np.array([robot.xy, other.xy]))) < 2:
                continue  # where they can pass, their local planners take them past each other
            sent = self._refuges_for([other], robot, ahead)
            if sent is None:
                LOG.info("t = %.2f s: %s stands head-on in %s's way and has no refuge", now, other.id, robot.id)
                continue
            self._send(now, other, robot, *sent[0][1])

    def _head_on(self, ahead: np.ndarray, other) -> bool:
        """True if ``other`` stands on ``ahead`` (a robot's way) and its own way runs back through that robot.

        Its first stretch, within the clearance of where it stands, does not count: a
        robot queued behind it is that near whichever way it goes.
        """
        clear = self.refuges.clear_m
        if np.min(np.hypot(*(ahead - other.xy).T)) >= clear:
            return False
        back = _within_path(remaining_way(other), AHEAD_M)
        back = back[np.hypot(*(back - other.xy).T) > clear]
        return bool(len(back)) and float(np.min(np.hypot(*(back - ahead[0]).T))) < clear

    def _detour_too_long(self, robot, goal, way, parked) -> bool:
        """True if the way round every parked robot is ``make_way_detour_m`` longer than ``way``, or none."""
        fleet = self.fleet
        try:
            detour = fleet.global_planner.replan(robot.id, robot.xy, goal, None,
                                                 closed_xy=np.array([r.xy for r in parked]),
                                                 closed_radius_m=fleet.parked_radius_m)
        except PlannerError:
            return True
        return detour.length_m > way.length_m + fleet.config.make_way_detour_m

    def _refuges_for(self, blockers, robot, way: np.ndarray) -> Optional[list]:
        """[(blocker, (path, refuge xy))] for every blocker, farthest from ``robot`` first, or None."""
        fleet, chosen = self.fleet, []
        blockers = sorted(blockers, key=lambda r: (-math.hypot(*(r.xy - robot.xy)), r.id))
        for blocker in blockers:
            walls = [r.xy for r in fleet.robots if r is not blocker] + \
                [a.refuge for a in self.away.values()] + [xy for _, (_, xy) in chosen]
            goals = [(r.spec.goal.x, r.spec.goal.y) for r in fleet.robots if r is not blocker]
            drivers = [remaining_way(r) for r in fleet.robots if r.active and r is not robot and r is not blocker]
            found = self.refuges.find(blocker, walls, [way] + goals, (drivers,))
            if found is None:
                return None
            chosen.append((blocker, found))
        return chosen

    def _send(self, now: float, blocker, robot, path, refuge) -> None:
        blocker.follow(path)
        blocker.arrived_at = None
        self.away[blocker.id] = Away({robot.id}, refuge, now)
        self.fleet.stall.restart(now, blocker.id)
        blocker.planner.trigger.reset(now)
        self.events.append((round(now, 3), blocker.id, "makes way", robot.id))
        LOG.info("t = %.2f s: %s leaves its goal for %s, waiting at (%.2f, %.2f)", now, blocker.id, robot.id,
                 *refuge)

    # ---- 3: wait, then go back ------------------------------------------------------
    def _update(self, now: float, rid: str) -> None:
        fleet, away = self.fleet, self.away[rid]
        robot = fleet.by_id[rid]
        if not away.waiting and fleet.at_rest_near(robot, away.refuge):
            away.waiting = robot.waiting = True
            robot.source.stop(now, "waiting at its refuge")
        timed_out = now - away.since >= fleet.config.make_way_max_s
        goal = np.array([robot.spec.goal.x, robot.spec.goal.y])
        if now < away.retry_at or (not timed_out and self._someone_passes(robot, goal[None, :], away.shut_in)):
            return
        away.retry_at = now + RETRY_S
        parked = [r.xy for r in fleet.robots if r is not robot and not r.active]
        try:
            path = fleet.global_planner.replan(rid, robot.xy, tuple(goal), None,
                                               closed_xy=np.array(parked) if parked else None,
                                               closed_radius_m=fleet.parked_radius_m)
        except PlannerError as err:
            LOG.info("t = %.2f s: %s cannot go back to its goal yet (%s)", now, rid, err)
            return
        # the way back must not meet anyone head-on where two cannot pass (the 1 m aisle of the
        # test: it went back into the aisle while the robot it made way for was still coming out)
        if not timed_out and self._someone_passes(robot, self._narrow(path.xy), away.shut_in):
            return
        robot.follow(path)
        robot.waiting = False
        del self.away[rid]
        fleet.stall.restart(now, rid)
        robot.planner.trigger.reset(now)
        self.events.append((round(now, 3), rid, "goes back", ",".join(sorted(away.shut_in))))
        LOG.info("t = %.2f s: %s goes back to its goal", now, rid)

    def _narrow(self, xy: np.ndarray) -> np.ndarray:
        """The points of ``xy`` where two robots cannot pass (the map's clearance under the refuges')."""
        grid = self.fleet.scenario.map
        rows, cols = grid.world_to_cell(xy[:, 0], xy[:, 1])
        inside = grid.in_bounds(rows, cols)
        clearance = np.zeros(len(xy))
        clearance[inside] = grid.clearance[rows[inside], cols[inside]]
        return xy[clearance < self.refuges.clear_m]

    def _someone_passes(self, robot, points: np.ndarray, shut_in: Set[str]) -> bool:
        """True if another driving robot's way comes near ``points`` within ``AHEAD_M`` of its path, or
        anywhere on it for the robots in ``shut_in`` (a65's way reached a21's goal only after 15 m,
        and a21 went back at once)."""
        if not len(points):
            return False
        tree, clear = cKDTree(points), self.refuges.clear_m
        for other in self.fleet.robots:
            if other is robot or not other.active or other.id in self.away:
                continue
            way = remaining_way(other)
            if np.min(tree.query(way if other.id in shut_in else _within_path(way, AHEAD_M))[0]) < clear:
                return True
        return False


def _within_path(way: np.ndarray, length_m: float) -> np.ndarray:
    """The points of the polyline ``way`` within ``length_m`` of its start, along it."""
    steps = np.hypot(*np.diff(way, axis=0).T)
    return way[np.concatenate([[0.0], np.cumsum(steps)]) <= length_m]
