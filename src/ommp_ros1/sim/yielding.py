"""The yielding rule: beyond the paper, what resolves symmetric swaps, single lanes and junctions.

OM-MP as published lets the higher-priority robot ignore the lower one, which
must get out of the way by itself. In a corridor it cannot: it either collides
(the higher robot drives into it) or both stop for good, and with weights that
change as robots move, the order can flip back and forth (the oscillation the
paper's Discussion admits). The rule has three parts:

1. **Guard.** A robot also avoids lower-priority neighbours closer than
   ``GUARD_M`` (their trajectories become obstacles of unknown priority), so
   nobody drives into a robot that cannot escape. Farther away the paper's
   rule is unchanged.
2. **Give way.** A robot that made no progress for ``yield_after_s`` next to a
   higher-priority neighbour that blocks it (closer than ``BLOCK_M``) is sent to
   a *refuge*: the nearest free place, reachable without passing the blocker,
   that is clear of the blocker's path ahead by two radii plus a margin. It
   drives there on a path from the global planner and waits.
3. **Lock.** While the two interact, their order is fixed (the blocker first),
   so the weights cannot flip it. The yielding robot returns to its goal once
   the blocker has gone by (moved on ``PASS_M`` towards its goal, arrived, or
   left the communication radius).

Why it resolves the three families: in a group of blocked robots the one
ranked first gives way to nobody, and every robot in its way leaves its path
for a refuge, so it progresses and eventually passes (the order is locked, so
it stays first); the rest is the same argument on a smaller group. It needs a
refuge to exist and be reachable: a single lane with no bay and robots on
both sides has none, and there the rule reports a deadlock like the paper's.
"""
from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from typing import Dict, FrozenSet, Optional, Tuple

import numpy as np
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree

from ..errors import PlannerError
from .deadlock import _coarsen_any, _grid_graph

LOG = logging.getLogger(__name__)
GUARD_M = 3.5  # two braking distances at 2 m/s (2 x 1.33 m) plus the discs' overlap distance [m]
BLOCK_M = 2.0  # a neighbour this close to a stalled robot blocks it [m]
PASS_M = 3.0  # the blocker has gone by once it got this much nearer its goal [m]
AHEAD_M = 12.0  # length of the blocker's path ahead a refuge must stay clear of [m]
CLEAR_EXTRA_M = 0.3  # margin beyond two radii between a refuge and that path [m]
SEARCH_M = 15.0  # refuges farther than this are not considered [m]
MAX_TRIES = 5  # refuge candidates handed to the global planner before giving up


@dataclass
class GiveWay:
    """A robot sent to a refuge: for whom, where, since when, and the blocker's distance then."""

    blocker: str
    refuge: Tuple[float, float]
    since: float
    blocker_distance_m: float


class Yielding:
    """The rule above, applied by the fleet every solve period (see module doc).

    Args:
        fleet: the ``fleet.Fleet`` (robots, global planner, progress field, stall monitor).
    """

    def __init__(self, fleet) -> None:
        self.fleet = fleet
        self.locks: Dict[FrozenSet[str], str] = {}  # pair -> the id that goes first
        self.giving_way: Dict[str, GiveWay] = {}
        field = fleet.progress
        self.k, self.cell_m, self.grid = field.k, field.cell_m, field.grid
        fine_free = fleet.global_planner.free
        self.strict = ~_coarsen_any(~fine_free, self.k)  # every fine cell free: a safe refuge
        self.free = field.free
        rows, cols = np.nonzero(self.free)
        xs, ys = self.grid.cell_to_world(rows * self.k + (self.k - 1) / 2.0, cols * self.k + (self.k - 1) / 2.0)
        self.centres = np.column_stack([xs, ys])
        self.cells = np.column_stack([rows, cols])
        self.events: list = []

    # ---- what the fleet asks ------------------------------------------------------
    def locked(self, a: str, b: str) -> bool:
        """True if the order of ``a`` and ``b`` is fixed."""
        return frozenset((a, b)) in self.locks

    def outranks(self, other: str, me: str) -> bool:
        """For a locked pair: True if ``other`` goes first."""
        return self.locks[frozenset((other, me))] == other

    def guards(self, distance_m: float) -> bool:
        """True if a lower-priority neighbour this close is avoided anyway (part 1)."""
        return distance_m < GUARD_M

    # ---- every solve period ---------------------------------------------------------
    def step(self, now: float) -> None:
        """Release robots whose blocker went by, send newly blocked ones to refuges."""
        for rid in sorted(self.giving_way):
            self._maybe_release(now, rid)
        stall = self.fleet.stall
        for robot in self.fleet.robots:
            if robot.active and robot.id not in self.giving_way \
                    and stall.idle_s(now, robot.id) >= self.fleet.config.yield_after_s:
                self._maybe_give_way(now, robot)

    def _maybe_release(self, now: float, rid: str) -> None:
        fleet, way = self.fleet, self.giving_way[rid]
        robot, blocker = fleet.by_id[rid], fleet.by_id[way.blocker]
        gone = blocker.arrived_at is not None or not blocker.active
        passed = fleet.progress.distance(blocker.id, *blocker.xy) <= way.blocker_distance_m - PASS_M
        far = math.hypot(*(blocker.xy - robot.xy)) > fleet.table.radius
        if not (gone or passed or far):
            return
        goal = robot.spec.goal
        try:
            robot.follow(fleet.global_planner.plan(rid, robot.xy, (goal.x, goal.y)))
        except PlannerError as err:
            LOG.warning("%s: cannot return to its goal yet (%s)", rid, err)
            return
        del self.giving_way[rid]
        self.locks.pop(frozenset((rid, blocker.id)), None)
        robot.planner.trigger.reset(now)
        self.events.append((round(now, 3), rid, "resumes", blocker.id))

    def _maybe_give_way(self, now: float, robot) -> None:
        fleet = self.fleet
        blockers = [o for o in fleet.robots if o is not robot and o.active
                    and math.hypot(*(o.xy - robot.xy)) < BLOCK_M]
        if not blockers:
            return
        first = min([robot] + blockers, key=lambda r: self._rank(r, robot))
        if first is robot:
            return  # the others give way to this one
        refuge = self._refuge(robot, first)
        if refuge is None:
            return
        path, xy = refuge
        robot.follow(path)
        self.giving_way[robot.id] = GiveWay(first.id, xy, now, fleet.progress.distance(first.id, *first.xy))
        self.locks[frozenset((robot.id, first.id))] = first.id
        robot.planner.trigger.reset(now)
        self.events.append((round(now, 3), robot.id, "gives way", first.id))
        LOG.info("t = %.2f s: %s gives way to %s, waiting at (%.2f, %.2f)", now, robot.id, first.id, *xy)

    def _rank(self, other, robot):
        """Sort key: the robot that goes first has the smallest key (locks, then weight, then id)."""
        if other is not robot and self.locked(other.id, robot.id):
            return (0 if self.outranks(other.id, robot.id) else 2, 0.0, other.id)
        if self.fleet.config.priority == "id":
            return (1, float(other.index), other.id)
        return (1, -other.weight(), other.id)

    # ---- refuges --------------------------------------------------------------------
    def _refuge(self, robot, blocker) -> Optional[tuple]:
        """(global path, refuge xy) of the nearest refuge ``robot`` can reach, or None."""
        d0 = 2 * self.fleet.scenario.robot_radius
        free = self.free.copy()
        near_blocker = np.hypot(*(self.centres - blocker.xy).T) < d0
        free[self.cells[near_blocker, 0], self.cells[near_blocker, 1]] = False
        graph, index = _grid_graph(free, self.cell_m)
        start = self._node(index, robot.xy)
        if start is None:
            return None
        dist = dijkstra(graph, indices=start, directed=False, limit=SEARCH_M)
        ahead = self._path_ahead(blocker)
        clear = cKDTree(ahead).query(self.centres)[0] >= d0 + CLEAR_EXTRA_M
        ok = clear & self.strict[self.cells[:, 0], self.cells[:, 1]] & ~near_blocker
        node = index[self.cells[:, 0], self.cells[:, 1]]
        reach = np.where((node >= 0) & ok, dist[np.maximum(node, 0)], np.inf)
        for i in np.argsort(reach)[:MAX_TRIES]:
            if not math.isfinite(reach[i]):
                break
            xy = (float(self.centres[i, 0]), float(self.centres[i, 1]))
            try:
                return self.fleet.global_planner.plan(robot.id, robot.xy, xy), xy
            except PlannerError:
                continue
        return None

    def _path_ahead(self, blocker) -> np.ndarray:
        ref = blocker.reference
        s_now = ref.project(blocker.xy)[0][0]
        keep = (ref.s >= s_now) & (ref.s <= s_now + AHEAD_M)
        pts = ref.xy[keep]
        return np.vstack([blocker.xy[None, :], pts]) if len(pts) else blocker.xy[None, :]

    def _node(self, index: np.ndarray, xy) -> Optional[int]:
        row, col = self.grid.world_to_cell(xy[0], xy[1])
        r, c = int(row) // self.k, int(col) // self.k
        h, w = index.shape
        for dr in (0, -1, 1):
            for dc in (0, -1, 1):
                if 0 <= r + dr < h and 0 <= c + dc < w and index[r + dr, c + dc] >= 0:
                    return int(index[r + dr, c + dc])
        return None
