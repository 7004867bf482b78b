"""The yielding rule: beyond the paper, what resolves symmetric swaps, single lanes and junctions.

OM-MP as published lets the higher-priority robot ignore the lower one, which
must get out of the way by itself. In a corridor it cannot: both stop for good
(the local planners' guard keeps the higher robot off the lower one's braking
disc, so they no longer collide, but neither can pass), and with weights that
change as robots move, the order can flip back and forth (the oscillation the
paper's Discussion admits). The rule, applied by the fleet every solve period:

1. **A fixed resolution order.** Conflicts are settled by the paper's weights
   at t = 0 (the longest planned path first, ties by id; ``--priority id``: the
   robots file's order), fixed for the whole run, so no conflict can be
   undone by weights that changed meanwhile.
2. **Clear the leader's way.** When a robot (the *leader*) has made no
   progress for ``yield_after_s``, every lower-ranked robot that *obstructs*
   it is sent to a *refuge*. Obstructing means standing on the leader's path
   ahead (or within ``BLOCK_M`` of it) and heading back along that path
   towards the leader: a head-on robot obstructs, one driving the same way or
   crossing does not (it moves off by itself), and one waiting at a refuge on
   the leader's way does, whatever its heading (it does not move off by
   itself). Once the leader has made no progress for twice ``yield_after_s``,
   whoever stands on its way obstructs it, whatever its heading. A refuge is
   the nearest place, reachable without driving through the leader or any
   other robot (where it stands, or the refuge it waits at), that is clear of
   the leader's whole remaining path and of the other refuges by two radii
   plus a margin (preferably clear of every other robot's path too, else of
   the higher-ranked ones' paths). The obstructor
   drives there on a global path that avoids the leader's disc, and waits.
   The robots farthest from the leader choose first, so a queue backs off in
   order. A robot that gives way to one leader is handed to a higher-ranked
   leader it obstructs. While it gives way, the fleet answers none of its
   replan requests (Algorithm 3 would send it back to its goal).
3. **Lock until passed.** While a robot gives way, the order of the pair is
   fixed (the leader first) in both local planners. It returns to its goal
   only once the leader has gone past its refuge and on (the leader is nearer
   its own goal, through free space, than the refuge is and than it was itself
   when the robot was sent, by the clearance) or has arrived.

4. **Guard.** Within ``GUARD_M`` a robot also avoids a lower-priority
   neighbour's whole published trajectory (the fleet hands it over with no
   weight), not only where it would stop if it braked (the local planner's own
   guard, ``barrier.guard_radius_m``). Measured on ``single_lane`` seeds 0-4:
   with it 4 of 5 runs complete, 1 with a wall contact; without it 3 of 5, 3
   with wall contacts and 1 with a collision: a higher robot that drives up to
   a lower one's braking disc leaves it only evasive moves, and in a 1 m lane
   those end in the wall.

Why it resolves the three families: the top-ranked robot that has not arrived
never gives way. Whenever it stalls, every robot obstructing it moves to a
place off its remaining path and stays there until it has gone by, so its way
is clear and it progresses until it arrives; it then parks at its goal, and
the same argument applies to the rest (a fixed order makes this an
induction). It needs a refuge to exist and be reachable: a single lane with no
bay and robots on both sides has none, and there the rule reports a deadlock
like the paper's. It also assumes that robots which do not obstruct (crossing,
same direction) do move on, and that a leader's path does not run through a
parked robot (the global planner's replans handle that).
"""
from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from typing import Dict, FrozenSet, List, Optional, Sequence, Tuple

import numpy as np
from scipy.spatial import cKDTree

from ..errors import PlannerError
from .refuge import RefugeFinder, remaining_way

LOG = logging.getLogger(__name__)
GUARD_M = 3.5  # two braking distances at 2 m/s (2 x 1.33 m) plus the discs' overlap distance [m]
BLOCK_M = 2.0  # a robot this close to a stalled leader is a candidate obstructor even off its path [m]
AHEAD_M = 12.0  # how far along its own path an obstructor is checked for heading back to the leader [m]


@dataclass
class GiveWay:
    """A robot sent to a refuge: for whom (the leader), where, since when [s], and the
    leader's distance to its goal then [m]."""

    blocker: str
    refuge: Tuple[float, float]
    since: float
    leader_from_m: float


class Yielding:
    """The rule above (see module doc).

    Args:
        fleet: the ``fleet.Fleet`` (robots, global planner, progress field, stall monitor).
    """

    def __init__(self, fleet) -> None:
        self.fleet = fleet
        self.locks: Dict[FrozenSet[str], str] = {}  # pair -> the id that goes first
        self.giving_way: Dict[str, GiveWay] = {}
        self.refuges = RefugeFinder(fleet)
        self.clear_m = self.refuges.clear_m
        self._order: Optional[Dict[str, tuple]] = None
        self._no_refuge: Dict[Tuple[str, str], float] = {}  # (robot, leader) -> when none was found [s]
        self.events: list = []

    # ---- what the fleet asks ------------------------------------------------------
    def locked(self, a: str, b: str) -> bool:
        """True if the order of ``a`` and ``b`` is fixed."""
        return frozenset((a, b)) in self.locks

    def outranks(self, other: str, me: str) -> bool:
        """For a locked pair: True if ``other`` goes first."""
        return self.locks[frozenset((other, me))] == other

    def guards(self, distance_m: float) -> bool:
        """True if a lower-priority neighbour this close is avoided on its whole trajectory (module doc, 4)."""
        return distance_m < GUARD_M

    def rank(self, rid: str) -> tuple:
        """Sort key of the fixed resolution order: the smallest key goes first (module doc, 1)."""
        if self._order is None:
            by_id = self.fleet.config.priority == "id"
            self._order = {r.id: ((float(r.index),) if by_id else (-(r.path_length_m or 0.0),)) + (r.id,)
                           for r in self.fleet.robots}
        return self._order[rid]

    # ---- every solve period ---------------------------------------------------------
    def step(self, now: float) -> None:
        """Release robots whose leader went by, then clear the way of every stalled leader."""
        for rid in sorted(self.giving_way):
            self._maybe_release(now, rid)
        fleet = self.fleet
        stalled = [r for r in fleet.robots if r.active and r.id not in self.giving_way
                   and fleet.stall.idle_s(now, r.id) >= fleet.config.yield_after_s]
        for leader in sorted(stalled, key=lambda r: self.rank(r.id)):
            if leader.id in self.giving_way:
                continue  # sent away by a higher leader in this period
            for robot in self.obstructors(leader):
                self._send(now, robot, leader)

    def obstructors(self, leader) -> List:
        """The lower-ranked robots in ``leader``'s way (module doc, 2), farthest from it first."""
        ahead = remaining_way(leader)
        tree = cKDTree(ahead)
        fleet = self.fleet
        # stalled twice the time: whoever stands on its way, crossing or not (junction seed 0: two
        # robots crossing each other's way in the 1.2 m crossing stood there for good)
        long_stalled = fleet.stall.idle_s(fleet.now, leader.id) >= 2 * fleet.config.yield_after_s
        out = []
        for robot in fleet.robots:
            if robot is leader or not robot.active or self.rank(robot.id) < self.rank(leader.id):
                continue
            way = self.giving_way.get(robot.id)
            if way is not None and self.rank(way.blocker) <= self.rank(leader.id):
                continue  # already giving way to this leader or a higher one
            gap, foot = tree.query(robot.xy)
            near = math.hypot(*(robot.xy - leader.xy)) < BLOCK_M
            # on the way and not moving off by itself, whatever its heading: waiting at a refuge,
            # or in the way of a leader stalled that long
            stays = gap <= self.clear_m and (way is not None or long_stalled)
            if stays or ((gap <= self.clear_m or near) and self._heads_back(robot, ahead[:foot + 1])):
                out.append(robot)
        return sorted(out, key=lambda r: (-math.hypot(*(r.xy - leader.xy)), r.id))

    def _heads_back(self, robot, before: np.ndarray) -> bool:
        """True if ``robot``'s path ahead comes near ``before`` (the leader's way up to it).

        Its own first stretch (within two radii plus the margin of where it stands)
        does not count: there every path is near the leader's path it stands on.
        """
        ref = robot.reference
        s_now = ref.project(robot.xy)[0][0]
        pts = ref.xy[(ref.s >= s_now) & (ref.s <= s_now + AHEAD_M)]
        pts = pts[np.hypot(*(pts - robot.xy).T) > self.clear_m]
        if not len(pts):
            return False
        return bool(np.min(cKDTree(before).query(pts)[0]) <= self.clear_m)

    def _send(self, now: float, robot, leader) -> None:
        failed = self._no_refuge.get((robot.id, leader.id))
        if failed is not None and now - failed < self.fleet.config.yield_after_s:
            return  # searched in vain a moment ago: not again every period
        refuge = self._refuge(robot, leader)
        if refuge is None:
            self._no_refuge[(robot.id, leader.id)] = now
            LOG.info("t = %.2f s: %s obstructs %s but has no refuge", now, robot.id, leader.id)
            return
        path, xy = refuge
        old = self.giving_way.get(robot.id)
        if old is not None:
            self.locks.pop(frozenset((robot.id, old.blocker)), None)
        robot.follow(path)
        self.giving_way[robot.id] = GiveWay(leader.id, xy, now, self.fleet.progress.distance(leader.id, *leader.xy))
        self.locks[frozenset((robot.id, leader.id))] = leader.id
        robot.planner.trigger.reset(now)
        self.events.append((round(now, 3), robot.id, "gives way", leader.id))
        LOG.info("t = %.2f s: %s gives way to %s, waiting at (%.2f, %.2f)", now, robot.id, leader.id, *xy)

    def _maybe_release(self, now: float, rid: str) -> None:
        fleet, way = self.fleet, self.giving_way[rid]
        robot, leader = fleet.by_id[rid], fleet.by_id[way.blocker]
        if leader.active and not self.passed(leader, way):
            return
        goal = robot.spec.goal
        try:
            robot.follow(fleet.global_planner.plan(rid, robot.xy, (goal.x, goal.y)))
        except PlannerError as err:
            LOG.warning("%s: cannot return to its goal yet (%s)", rid, err)
            return
        del self.giving_way[rid]
        self.locks.pop(frozenset((rid, leader.id)), None)
        robot.planner.trigger.reset(now)
        self.events.append((round(now, 3), rid, "resumes", leader.id))

    def passed(self, leader, way: GiveWay) -> bool:
        """True if ``leader`` went past the refuge of ``way`` and on by the clearance.

        Measured as distances to the leader's goal through free space: the leader
        is nearer it than the refuge is, and nearer than it was when the robot was
        sent (a refuge behind the leader would count as passed at once, and the
        robot would come straight back into its way).
        """
        progress = self.fleet.progress
        here = progress.distance(leader.id, *leader.xy)
        return here <= min(progress.distance(leader.id, *way.refuge), way.leader_from_m) - self.clear_m

    # ---- refuges --------------------------------------------------------------------
    def _refuge(self, robot, leader) -> Optional[tuple]:
        """(global path, refuge xy) of the nearest refuge ``robot`` can reach, or None (module doc, 2)."""
        fleet = self.fleet
        # Nobody is driven through: not the leader, not the robots parked, not the others where
        # they stand, nor where those giving way will wait (single_lane seed 3 sent r3 round its
        # leader r1 through the bay where r0 waited, then r0 east past both in the 1 m lane).
        others = [r.xy for r in fleet.robots if r is not robot and r is not leader]
        walls = [leader.xy] + others + [w.refuge for r, w in self.giving_way.items() if r != robot.id]
        goals = [(r.spec.goal.x, r.spec.goal.y) for r in fleet.robots if r is not robot]
        # Preferably off everybody's way (a refuge in a corridor another robot needs is
        # a new obstruction: junction seed 0 sent three robots into one 1.2 m arm), else
        # off the higher-ranked robots' ways, else off the leader's alone.
        drivers = [r for r in fleet.robots if r.active and r is not robot and r is not leader]
        everyone = [remaining_way(r) for r in drivers]
        higher = [remaining_way(r) for r in drivers if self.rank(r.id) < self.rank(robot.id)]
        return self.refuges.find(robot, walls, [remaining_way(leader)] + goals, (everyone, higher))
