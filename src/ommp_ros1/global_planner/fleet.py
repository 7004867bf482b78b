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
(v̄), and the latest local trajectory's duration (T_opti) and end point (S_pred
is the old path's remaining length at the robot minus that at the end point).
"""
from __future__ import annotations

import logging
import math
import queue
import threading
import time
from dataclasses import dataclass
from typing import Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np

from ..errors import PlannerError
from .distance_table import DistanceTable
from .planner import GlobalPath, GlobalPlanner
from .replanning import TravelTimeChoice, choose_path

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
        choice: the travel-time comparison of a replan.
    """

    robot: str
    kind: str
    path: Optional[GlobalPath]
    revision: int
    error: Optional[PlannerError] = None
    rejected: bool = False
    choice: Optional[TravelTimeChoice] = None


@dataclass
class _Progress:
    """Length travelled [m] and time [s] since the robot's current path began."""

    last_xy: Optional[XY] = None
    passed_m: float = 0.0
    since_s: Optional[float] = None
    last_s: Optional[float] = None
    traj_end: Optional[XY] = None
    traj_duration_s: float = 0.0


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

    def replan(self, robot: str, position: XY, avoid_xy: np.ndarray, radius_m: Optional[float]) -> None:
        """Algorithm 3 for ``robot`` at ``position``, avoiding discs around ``avoid_xy``."""
        self._check(robot)
        self._jobs.put(("replan", robot, (float(position[0]), float(position[1])),
                        np.asarray(avoid_xy, dtype=float).reshape(-1, 2), radius_m))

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

    def update_local_trajectory(self, robot: str, end_xy: XY, duration_s: float) -> None:
        """Record the end point [m] and duration [s] of the robot's latest local trajectory."""
        self._check(robot)
        with self._lock:
            p = self._progress[robot]
            p.traj_end, p.traj_duration_s = (float(end_xy[0]), float(end_xy[1])), max(float(duration_s), 0.0)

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

    def _plan(self, robot: str, start: XY, goal: XY) -> Outcome:
        try:
            path = self.planner.plan(robot, start, goal)
        except (PlannerError, ValueError) as err:
            return self._failed(robot, "plan", err)
        with self._lock:
            self._goal[robot] = goal  # a failed goal leaves the robot's old goal in force
        return self._adopt(robot, "plan", path)

    def _replan(self, robot: str, position: XY, avoid: np.ndarray, radius: Optional[float]) -> Outcome:
        try:
            with self._lock:
                goal = self._goal[robot]
            new = self.planner.replan(robot, position, goal, avoid, radius)
        except (PlannerError, ValueError) as err:
            return self._failed(robot, "replan", err)
        old = self.path(robot)
        if old is None:
            return self._adopt(robot, "replan", new)
        choice = self._choose(robot, old, new, position)
        if not choice.use_new:
            return Outcome(robot, "replan", old, self.revision(robot), rejected=True, choice=choice)
        outcome = self._adopt(robot, "replan", new)
        return Outcome(robot, "replan", outcome.path, outcome.revision, choice=choice)

    def _choose(self, robot: str, old: GlobalPath, new: GlobalPath, position: XY) -> TravelTimeChoice:
        with self._lock:
            p = self._progress[robot]
            passed = p.passed_m
            elapsed = (p.last_s - p.since_s) if p.since_s is not None and p.last_s is not None else 0.0
            end, t_opti = p.traj_end, p.traj_duration_s
        remain = _remaining(old, position)
        pred = max(remain - _remaining(old, end), 0.0) if end is not None else 0.0
        return choose_path(passed, max(elapsed, 0.0), new.length_m, t_opti, remain, pred,
                           v_ref_mps=self.v_ref_mps)

    def _adopt(self, robot: str, kind: str, path: GlobalPath) -> Outcome:
        with self._lock:
            self._path[robot] = path
            self._revision[robot] += 1
            self._progress[robot] = _Progress(last_xy=self._progress[robot].last_xy)
            return Outcome(robot, kind, path, self._revision[robot])


def _remaining(path: GlobalPath, xy: XY) -> float:
    """The path's remaining length [m] from its sample nearest to ``xy``."""
    i = int(np.argmin(np.hypot(path.xy[:, 0] - xy[0], path.xy[:, 1] - xy[1])))
    return float(path.weight[i])
