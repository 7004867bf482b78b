"""Robots that block the others for good: unresponsive, or stopped for long (no ROS).

The paper's replanning avoids where the *moving* robots will be. A robot whose
local planner died (its ``state`` went stale) or that has been STOPPED or FAILED
for ``blocked_after_s`` will not move out of the way, so the global planner
closes a disc around it in every other robot's replan and, once it has held for
``blocked_after_s``, replans without waiting for their flags the robots whose
remaining path runs through it (``FleetService.set_blockers``).

Robots that ARRIVED are not blockers: their local planner still runs, their
weight is 0 (the lowest priority), so the paper's rule makes them yield. WAITING
robots yield to someone and move again. A robot that has never been MOVING is
not a blocker either: at start-up every local planner is IDLE, then STOPPED
while it prepares its NLP (minutes on a cold solver cache), and may fall silent
for a moment; closing it then would reroute the others round its start for good.
(A robot that dies before it ever moved is still published on
``unresponsive_robots``, so the local planners avoid it; so is one never heard
from at all, at its start pose (:meth:`BlockerTracker.expect`): a local planner
whose process froze before its first state was invisible to the robots driving
through its start.)

``BlockerTracker`` is fed by the node's callbacks (any thread) and queried by
its timer; time is the caller's clock [s], positions are map-frame [m].
"""
from __future__ import annotations

import threading
from dataclasses import dataclass
from typing import Dict, List, Optional, Tuple

XY = Tuple[float, float]
STOPPED_STATUSES = ("stopped", "failed")


@dataclass(frozen=True)
class Blocker:
    """A robot the others must plan around.

    Attributes:
        robot: robot id.
        xy: where it stands [m] (its odometry pose when unresponsive, else its state's).
        reason: ``unresponsive`` (no state for the timeout) or its status (``stopped``, ``failed``).
        since_s: when it became a blocker (its last state, or the start of the stop) [s].
    """

    robot: str
    xy: XY
    reason: str
    since_s: float


@dataclass
class _Seen:
    received_s: float
    xy: XY
    status: str
    status_since_s: float
    started: bool  # it has been MOVING at least once


class BlockerTracker:
    """Keeps each robot's latest state and odometry and tells which robots block.

    Args:
        state_timeout_s: a robot whose last state is older is unresponsive [s].
        blocked_after_s: a robot STOPPED or FAILED this long is a blocker [s].
    """

    def __init__(self, state_timeout_s: float, blocked_after_s: float) -> None:
        self.state_timeout_s = float(state_timeout_s)
        self.blocked_after_s = float(blocked_after_s)
        self._lock = threading.Lock()
        self._seen: Dict[str, _Seen] = {}
        self._odom: Dict[str, XY] = {}

    def observe_state(self, robot: str, xy: XY, status: str, now_s: float) -> None:
        """Record a robot's state: position [m], status name (lower case), receipt time [s]."""
        with self._lock:
            last = self._seen.get(robot)
            since = last.status_since_s if last is not None and last.status == status else now_s
            started = status == "moving" or (last is not None and last.started)
            self._seen[robot] = _Seen(now_s, (float(xy[0]), float(xy[1])), status, since, started)

    def expect(self, robot: str, start_xy: XY, now_s: float) -> None:
        """A robot of the fleet, standing at ``start_xy`` [m] until it says otherwise; unresponsive
        once ``state_timeout_s`` has passed after ``now_s`` [s] without its first state."""
        with self._lock:
            if robot not in self._seen:
                self._seen[robot] = _Seen(float(now_s), (float(start_xy[0]), float(start_xy[1])), "unheard",
                                          float(now_s), False)

    def observe_odometry(self, robot: str, xy: XY) -> None:
        """Record where a robot's base driver says it is, in the map frame [m]."""
        with self._lock:
            self._odom[robot] = (float(xy[0]), float(xy[1]))

    def forget_odometry(self, robot: str) -> None:
        """Drop a robot's odometry (no longer followed: its state speaks for it again)."""
        with self._lock:
            self._odom.pop(robot, None)

    def unresponsive(self, now_s: float) -> List[Blocker]:
        """Robots expected or heard from that have not published a state for ``state_timeout_s``, by id."""
        with self._lock:
            return [Blocker(rid, self._odom.get(rid, seen.xy), "unresponsive", seen.received_s)
                    for rid, seen in sorted(self._seen.items())
                    if now_s - seen.received_s > self.state_timeout_s]

    def blockers(self, now_s: float) -> List[Blocker]:
        """Robots that have moved and are now unresponsive, or STOPPED or FAILED for ``blocked_after_s``, by id."""
        with self._lock:
            started = {rid for rid, seen in self._seen.items() if seen.started}
        out = {b.robot: b for b in self.unresponsive(now_s) if b.robot in started}
        with self._lock:
            for rid, seen in sorted(self._seen.items()):
                if not seen.started:
                    continue
                if rid not in out and seen.status in STOPPED_STATUSES and \
                        now_s - seen.status_since_s >= self.blocked_after_s:
                    out[rid] = Blocker(rid, seen.xy, seen.status, seen.status_since_s)
        return [out[rid] for rid in sorted(out)]

    def status(self, robot: str) -> Optional[str]:
        """The robot's latest status name (None before its first state)."""
        with self._lock:
            seen = self._seen.get(robot)
            return None if seen is None else seen.status
