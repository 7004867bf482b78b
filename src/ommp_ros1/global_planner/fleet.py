"""The global planner's run-time loop for a fleet (Algorithm 1), without ROS.

``FleetService`` owns a ``GlobalPlanner``, every robot's current path, the
distance table and each robot's progress. Requests (plan everything, a new goal,
a replan) only enqueue work: one worker thread plans them in order and reports
each result through ``on_outcome``, so whoever feeds states and reads neighbour
sets (the node's timers) is never blocked by planning.

A failed request keeps the robot's previous path (or none) and reports the
error; other robots are unaffected. A replan is taken only when the travel-time
comparison (``replanning.choose_path``) prefers it; otherwise the outcome says
``rejected`` and the old path stays. For that comparison the service tracks, per
robot, the length travelled and the time taken since its current path began
(v̄). S_pred is the path ahead the local plan aims at (``replan.lookahead_m``, at
most what remains) and T_opti the time to cover it at the pace along the path
that the robot makes now: the progress of its latest local trajectory over that
trajectory's duration, or, without a fresh trajectory, its progress over the last
``replan.pace_window_s`` of states. A robot queueing behind another plans almost
no progress, so its T_opti grows as the paper's free-time local plan's does, and
a detour wins once it is faster (the simulator's ``_optimised_time`` alike).

Blockers (``set_blockers``: unresponsive robots, robots stopped for long, see
``blockers.py``) are closed discs in every other robot's replans and new-goal
plans. Once a blocker has held for ``replan.blocked_after_s``, a robot whose
remaining path runs through it is replanned without waiting for its own replan
flag (the flag rises only after the local planner's stall time, and only once
per path), and such a path is replaced without the travel-time comparison: a
path through a robot that will not move never arrives, whatever the estimate says.
"""
from __future__ import annotations

import logging
import math
import queue
import threading
import time
from collections import deque
from dataclasses import dataclass, field
from typing import Callable, Deque, Dict, Iterable, List, Optional, Sequence, Set, Tuple

import numpy as np

from ..errors import NoPathFound, PlannerError
from .distance_table import DistanceTable
from .planner import GlobalPath, GlobalPlanner
from .replanning import TravelTimeChoice, choose_path, optimised_time

log = logging.getLogger(__name__)
XY = Tuple[float, float]


@dataclass(frozen=True)
class Outcome:
    """What one request produced for one robot.

    Attributes:
        robot: robot id.
        kind: ``plan`` (initial or new goal) or ``replan``.
        path: the robot's current path after the request (the old one if it failed
            or was rejected; None if it never had one).
        revision: increases with every path the robot is given (0 = none yet).
        error: the PlannerError, when planning failed.
        rejected: True when a replan was found but was not faster.
        choice: the travel-time comparison of a replan (None when none was made).
        reason: why a replan was taken without the comparison (its old path ran
            through a blocker), '' otherwise.
    """

    robot: str
    kind: str
    path: Optional[GlobalPath]
    revision: int
    error: Optional[PlannerError] = None
    rejected: bool = False
    choice: Optional[TravelTimeChoice] = None
    reason: str = ""


@dataclass
class _Progress:
    """Length travelled [m] and time [s] since the robot's current path began, and its recent pace.

    ``history`` holds (stamp [s], x, y) of the last pace window of states; ``traj``
    the latest local trajectory as float (k, 3) rows of (t [s], x, y [m]), received
    at ``traj_s`` [s].
    """

    last_xy: Optional[XY] = None
    passed_m: float = 0.0
    since_s: Optional[float] = None
    last_s: Optional[float] = None
    history: Deque[Tuple[float, float, float]] = field(default_factory=deque)
    traj: Optional[np.ndarray] = None
    traj_s: Optional[float] = None


class FleetService:
    """Plans a fleet in a worker thread and keeps its paths and neighbour sets.

    Args:
        planner: the map's planner.
        robots: ``(id, start, goal)`` tuples or items with those attributes.
        on_outcome: called (from the worker thread) after every request.
        comm_radius_m: communication radius R of the neighbour sets [m].
        v_ref_mps: speed for the travel-time choice while a robot has not moved [m/s].
    """

    def __init__(self, planner: GlobalPlanner, robots: Sequence, on_outcome: Callable[[Outcome], None],
                 comm_radius_m: float = 1.5, v_ref_mps: float = 0.5) -> None:
        items = [(str(r.id), r.start, r.goal) if hasattr(r, "id") else (str(r[0]), r[1], r[2])
                 for r in robots]
        self.planner = planner
        self.on_outcome = on_outcome
        self.v_ref_mps = v_ref_mps
        self.robots = [rid for rid, _, _ in items]
        self._goal: Dict[str, XY] = {rid: (float(g[0]), float(g[1])) for rid, _, g in items}
        self._start: Dict[str, XY] = {rid: (float(s[0]), float(s[1])) for rid, s, _ in items}
        self._path: Dict[str, Optional[GlobalPath]] = {rid: None for rid in self.robots}
        self._revision: Dict[str, int] = {rid: 0 for rid in self.robots}
        self._progress: Dict[str, _Progress] = {rid: _Progress() for rid in self.robots}
        self.table = DistanceTable(self.robots, comm_radius_m)
        self.replan_config = planner.config.replan
        self._blockers: Dict[str, Tuple[XY, str]] = {}  # rid -> (position [m], reason)
        self._forced: Set[str] = set()  # robots with a blocker replan queued
        self._told: Dict[str, XY] = {}  # blockers whose paths-through were replanned, where
        self._warned: Set[Tuple[str, str]] = set()  # (robot, problem) already reported
        self._lock = threading.Lock()
        self._jobs: "queue.Queue[Optional[tuple]]" = queue.Queue()
        self._worker: Optional[threading.Thread] = None

    # -- requests (any thread; never block on planning) -------------------------
    def start(self) -> None:
        """Start the worker thread."""
        self._worker = threading.Thread(target=self._run, name="global_planner_worker", daemon=True)
        self._worker.start()

    def stop(self, timeout: float = 5.0) -> None:
        """Finish the current job, drop the rest, and end the worker."""
        self._jobs.put(None)
        if self._worker is not None:
            self._worker.join(timeout)

    def plan_all(self) -> None:
        """Plan every robot from its start to its goal."""
        for rid in self.robots:
            self._jobs.put(("plan", rid, self._start[rid], self._goal[rid]))

    def set_goal(self, robot: str, goal: XY) -> None:
        """Plan ``robot`` from where it is (its start if no state yet) to a new goal.

        The goal takes effect (for later replans too) only if it can be planned.
        """
        self._check(robot)
        with self._lock:
            here = self._progress[robot].last_xy or self._start[robot]
        self._jobs.put(("plan", robot, here, (float(goal[0]), float(goal[1]))))

    def replan(self, robot: str, position: XY, avoid_xy: np.ndarray, radius_m: Optional[float],
               max_pace_mps: Optional[float] = None) -> None:
        """Algorithm 3 for ``robot`` at ``position``, avoiding discs around ``avoid_xy``.

        The current blockers (other than ``robot``) are closed in the search too.
        ``max_pace_mps``: the robot's pace along its path was below this (it asks
        because it stalled), whatever its local trajectory shows; T_opti uses no more.
        """
        self._check(robot)
        self._jobs.put(("replan", robot, (float(position[0]), float(position[1])),
                        np.asarray(avoid_xy, dtype=float).reshape(-1, 2), radius_m, "", max_pace_mps))

    def set_blockers(self, blockers: Iterable, now_s: Optional[float] = None) -> List[str]:
        """Set the robots that will not move (items with ``robot``, ``xy``, ``reason``, ``since_s``).

        Every blocker is closed at once in the other robots' replans and new-goal
        plans. A blocker that is not a robot of the fleet, or stands off the map or
        at a non-finite position, is logged once (naming it) and left out; nothing
        else changes. Once a blocker has held for ``replan.blocked_after_s``
        (``now_s - since_s``; at once when ``now_s`` is None), every robot whose
        remaining path runs through it gets a replan, once per place it blocks:
        an unresponsive robot is told after 0.5 s, and a planner that pauses at
        start-up must not reroute the others for good.

        Returns:
            The robots given a replan by this call.
        """
        fresh = {}
        for b in blockers:
            usable = self._usable_blocker(str(b.robot), b.xy)
            if usable is not None:
                held = now_s is None or now_s - float(b.since_s) >= self.replan_config.blocked_after_s
                fresh[str(b.robot)] = (usable, str(b.reason), held)
        res = self.planner.map.resolution
        with self._lock:
            self._blockers = {rid: (xy, why) for rid, (xy, why, _) in fresh.items()}
            self._told = {rid: xy for rid, xy in self._told.items() if rid in fresh}
            new = {rid: xy for rid, (xy, _, held) in fresh.items() if held and (
                rid not in self._told or math.dist(xy, self._told[rid]) > res)}
            self._told.update(new)
            if not new:
                return []
            waiting = [(rid, self._path[rid], self._progress[rid].last_xy or self._start[rid])
                       for rid in self.robots if rid not in fresh and rid not in self._forced
                       and self._path[rid] is not None]
        sent = []
        for rid, path, here in waiting:
            through = self._through(path, here, new)
            if through:
                why = "its path runs through " + ", ".join(f"{b} ({fresh[b][1]})" for b in through)
                with self._lock:
                    self._forced.add(rid)
                self._jobs.put(("replan", rid, here, np.empty((0, 2)), None, why))
                sent.append(rid)
        return sent

    def blockers(self) -> Dict[str, XY]:
        """The blockers in use, by robot id: their positions [m]."""
        with self._lock:
            return {rid: xy for rid, (xy, _) in self._blockers.items()}

    def update_state(self, robot: str, x: float, y: float, stamp_s: float) -> None:
        """Record a robot's position [m] at time ``stamp_s`` [s] (distance table, progress)."""
        self._check(robot)
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(stamp_s)):
            raise ValueError(f"robot {robot}: non-finite state ({x}, {y}) at {stamp_s}")
        with self._lock:
            self.table.update(robot, x, y)
            p = self._progress[robot]
            if p.last_xy is not None:
                p.passed_m += math.hypot(x - p.last_xy[0], y - p.last_xy[1])
            if p.since_s is None:
                p.since_s = stamp_s
            p.last_xy, p.last_s = (x, y), stamp_s
            p.history.append((stamp_s, x, y))
            while p.history and stamp_s - p.history[0][0] > self.replan_config.pace_window_s:
                p.history.popleft()

    def update_local_trajectory(self, robot: str, txy: np.ndarray, received_s: float) -> None:
        """Record the robot's latest local trajectory: float (k, 3) rows of (t [s], x [m], y [m]).

        ``received_s`` [s] is on the clock of the states' stamps; a trajectory older
        than ``replan.trajectory_timeout_s`` against the latest state is not used.
        """
        self._check(robot)
        txy = np.asarray(txy, dtype=float).reshape(-1, 3)
        if not (np.isfinite(txy).all() and math.isfinite(received_s)):
            raise ValueError(f"robot {robot}: non-finite local trajectory")
        with self._lock:
            p = self._progress[robot]
            p.traj, p.traj_s = txy, float(received_s)

    # -- queries ---------------------------------------------------------------
    def neighbours(self) -> Dict[str, List[Tuple[str, float]]]:
        """Each robot's neighbours within R with distances [m], nearest first."""
        with self._lock:
            return self.table.neighbours_with_distance()

    def path(self, robot: str) -> Optional[GlobalPath]:
        """The robot's current path (None before its first successful plan)."""
        with self._lock:
            return self._path[robot]

    def revision(self, robot: str) -> int:
        """How many paths the robot has been given."""
        with self._lock:
            return self._revision[robot]

    def wait_idle(self, timeout: float = 30.0) -> bool:
        """Block until every queued job is done (for tests and start-up); False on timeout."""
        deadline = time.monotonic() + timeout
        while self._jobs.unfinished_tasks and time.monotonic() < deadline:
            time.sleep(0.01)
        return not self._jobs.unfinished_tasks

    # -- worker ----------------------------------------------------------------
    def _check(self, robot: str) -> None:
        if robot not in self._path:
            raise KeyError(f"unknown robot {robot!r}; fleet: {', '.join(self.robots)}")

    def _run(self) -> None:
        while True:
            job = self._jobs.get()
            try:
                if job is None:
                    return
                outcome = self._plan(*job[1:]) if job[0] == "plan" else self._replan(*job[1:])
                self.on_outcome(outcome)
            except Exception:  # a bug in a callback must not kill the planner for everyone
                log.exception("global planner: request %s failed", job[:2] if job else job)
            finally:
                self._jobs.task_done()

    def _failed(self, robot: str, kind: str, err: Exception) -> Outcome:
        if not isinstance(err, PlannerError):  # a non-finite pose or radius in a request
            err = PlannerError(f"robot {robot}: bad {kind} request: {err}", robot=robot)
        log.debug("%s", err)
        return Outcome(robot, kind, self.path(robot), self.revision(robot), error=err)

    def _usable_blocker(self, robot: str, xy) -> Optional[XY]:
        """``xy`` as a point on the map, or None (logged once per robot and problem) when it cannot be closed."""
        x, y = float(xy[0]), float(xy[1])
        if robot not in self._path:
            kind, problem = "unknown", f"blocker {robot!r} is not a robot of this fleet ({', '.join(self.robots)})"
        elif not (math.isfinite(x) and math.isfinite(y)):
            kind, problem = "non-finite", f"robot {robot}: blocked at a non-finite position ({x}, {y})"
        else:
            grid = self.planner.map
            row, col = (int(v) for v in grid.world_to_cell(x, y))
            kind, problem = ("", "") if grid.in_bounds(row, col) else (
                "off-map", f"robot {robot}: blocked at ({x:.2f}, {y:.2f}) m, cell ({row}, {col}), "
                           f"outside the map {grid.source}")
        if not problem:
            self._warned = {w for w in self._warned if w[0] != robot}  # a new problem is told again
            return x, y
        if (robot, kind) not in self._warned:
            self._warned.add((robot, kind))
            log.warning("global planner: %s; not closed in the others' replans", problem)
        return None

    def _through(self, path: GlobalPath, here: XY, blockers: Dict[str, XY]) -> List[str]:
        """The blockers whose disc (touching distance, two robot radii) the path ahead of ``here`` enters."""
        ahead = path.xy[_nearest(path, here):]
        touch = 2.0 * self.planner.config.robot_radius_m
        return sorted(rid for rid, (bx, by) in blockers.items()
                      if float(np.hypot(ahead[:, 0] - bx, ahead[:, 1] - by).min()) < touch)

    def _closed(self, robot: str) -> Dict[str, XY]:
        with self._lock:
            return {rid: xy for rid, (xy, _) in self._blockers.items() if rid != robot}

    def _plan(self, robot: str, start: XY, goal: XY) -> Outcome:
        closed = self._closed(robot)
        try:
            try:  # a new goal goes round the blockers where it can, else it waits behind them
                path = self.planner.replan(robot, start, goal, closed_xy=_points(closed)) if closed else \
                    self.planner.plan(robot, start, goal)
            except NoPathFound:
                path = self.planner.plan(robot, start, goal)
        except (PlannerError, ValueError) as err:
            return self._failed(robot, "plan", err)
        with self._lock:
            self._goal[robot] = goal  # a failed goal leaves the robot's old goal in force
        return self._adopt(robot, "plan", path)

    def _replan(self, robot: str, position: XY, avoid: np.ndarray, radius: Optional[float],
                reason: str = "", max_pace_mps: Optional[float] = None) -> Outcome:
        closed = self._closed(robot)
        try:
            with self._lock:
                goal = self._goal[robot]
            new = self.planner.replan(robot, position, goal, avoid, radius, closed_xy=_points(closed))
        except (PlannerError, ValueError) as err:
            return self._failed(robot, "replan", err)
        finally:
            with self._lock:
                self._forced.discard(robot)
        old = self.path(robot)
        if old is None:
            return self._adopt(robot, "replan", new)
        through = self._through(old, position, closed)
        if through:  # the old path never arrives: no comparison
            outcome = self._adopt(robot, "replan", new)
            why = reason or "its path runs through " + ", ".join(through)
            return Outcome(robot, "replan", outcome.path, outcome.revision, reason=why)
        choice = self._choose(robot, old, new, position, max_pace_mps)
        if not choice.use_new:
            return Outcome(robot, "replan", old, self.revision(robot), rejected=True, choice=choice)
        outcome = self._adopt(robot, "replan", new)
        return Outcome(robot, "replan", outcome.path, outcome.revision, choice=choice)

    def _choose(self, robot: str, old: GlobalPath, new: GlobalPath, position: XY,
                max_pace_mps: Optional[float] = None) -> TravelTimeChoice:
        cfg = self.replan_config
        with self._lock:
            p = self._progress[robot]
            passed = p.passed_m
            elapsed = (p.last_s - p.since_s) if p.since_s is not None and p.last_s is not None else 0.0
            fresh = p.traj is not None and (p.last_s is None or p.last_s - p.traj_s <= cfg.trajectory_timeout_s)
            track = p.traj if fresh else np.array(p.history, dtype=float).reshape(-1, 3)
        elapsed = max(elapsed, 0.0)
        remain = _remaining(old, position)
        pred = min(cfg.lookahead_m, remain)
        pace = _pace(old, track, 0.0 if fresh else 0.5 * cfg.pace_window_s)
        if pace is None:  # nothing to tell the pace: the mean speed (neither path favoured)
            pace = passed / elapsed if passed > 0 and elapsed > 0 else self.v_ref_mps
        t_opti = optimised_time(pred, pace, cfg.t_opti_cap_s, max_pace_mps)
        return choose_path(passed, elapsed, new.length_m, t_opti, remain, pred, v_ref_mps=self.v_ref_mps)

    def _adopt(self, robot: str, kind: str, path: GlobalPath) -> Outcome:
        with self._lock:
            self._path[robot] = path
            self._revision[robot] += 1
            self._progress[robot] = _Progress(last_xy=self._progress[robot].last_xy)
            return Outcome(robot, kind, path, self._revision[robot])


def _nearest(path: GlobalPath, xy: XY) -> int:
    """Index of the path's sample nearest to ``xy``."""
    return int(np.argmin(np.hypot(path.xy[:, 0] - xy[0], path.xy[:, 1] - xy[1])))


def _remaining(path: GlobalPath, xy: XY) -> float:
    """The path's remaining length [m] from its sample nearest to ``xy``."""
    return float(path.weight[_nearest(path, xy)])


def _pace(path: GlobalPath, track: np.ndarray, min_span_s: float) -> Optional[float]:
    """Progress along ``path`` per second [m/s] from the first to the last row of ``track``.

    ``track`` holds (t [s], x, y [m]) rows (a local trajectory, or a state history);
    None when it spans no time (or less than ``min_span_s``). Going backwards counts 0.
    """
    if len(track) < 2:
        return None
    span = float(track[-1, 0] - track[0, 0])
    if span <= 0 or span < min_span_s:
        return None
    progress = _remaining(path, tuple(track[0, 1:])) - _remaining(path, tuple(track[-1, 1:]))
    return max(progress, 0.0) / span


def _points(blockers: Dict[str, XY]) -> np.ndarray:
    """float (k, 2) positions [m] of the blockers."""
    return np.array(list(blockers.values()), dtype=float).reshape(-1, 2)
