"""The local planners of a simulated fleet, solved on several cores.

With ``message_delay_periods >= 1`` every robot's solve in a period depends only
on its own state and on what the others published a period earlier, so the
solves of one period are independent. :class:`PlannerPool` keeps each robot's
:class:`LocalPlanner` (with its memory: previous plan, replan trigger, priority
memory) in one process for the whole run: robot i lives in process
``i % workers``, process 0 being the simulator itself, the others persistent
worker processes. Every period the fleet hands the pool one request per
driving robot and gets the plans back in the same order; a worker receives a
robot's reference path only when it changed, and pickling shares the neighbour
trajectories that several robots see. Since a planner's answer depends on its
inputs and its own memory only (the solvers keep no state between solves, see
``local_planner.nlp``), the plans are the same with any number of workers.

``robot.planner`` of a robot held by a worker is a :class:`RemotePlanner`: the
fleet resets its replan trigger and reads its reason as for a local one; a reset
is applied in the worker just before the robot's next solve, which is the next
time anything reads the trigger.
"""
from __future__ import annotations

import logging
import multiprocessing as mp
import os
import pickle
import resource
import time
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Sequence

import numpy as np

from ..errors import MpcError, OmmpError
from ..gridmap import GridMap
from ..local_planner import LocalPlan, LocalPlanner, LocalPlannerConfig, ReferencePath, TrajectoryObstacle

LOG = logging.getLogger(__name__)
_ROBOTS_PER_WORKER = 4  # fewer robots per extra process do not pay for the messages


def usable_cores() -> int:
    """Cores this process may run on."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


def auto_workers(robots: int) -> int:
    """Processes for ``robots`` robots when the configuration says 0 (auto): the usable cores,
    but at least ``_ROBOTS_PER_WORKER`` robots per process."""
    return max(1, min(usable_cores(), robots // _ROBOTS_PER_WORKER))


@dataclass
class Request:
    """One robot's solve in a period: the arguments of ``LocalPlanner.step``."""

    robot: str
    now: float
    state: np.ndarray
    reference: ReferencePath
    neighbours: List[TrajectoryObstacle]


@dataclass
class _Trigger:
    """What the fleet uses of a remote planner's replan trigger."""

    reason: str = ""
    max_pace_mps: Optional[float] = None
    resets: List[float] = field(default_factory=list)

    def reset(self, now: float) -> None:
        self.resets.append(now)


class RemotePlanner:
    """Stands for a LocalPlanner that lives in a worker process (see module doc)."""

    def __init__(self, robot_id: str) -> None:
        self.robot_id = robot_id
        self.trigger = _Trigger()

    def step(self, *args, **kwargs) -> LocalPlan:
        raise RuntimeError(f"{self.robot_id}: its planner runs in a worker; solve through PlannerPool.step")


class PlannerPool:
    """The planners of robots ``ids`` over ``workers`` processes (1: all in this one).

    Args:
        config: the local planner configuration every robot uses.
        gridmap: the map (static obstacles).
        ids: robot ids in fleet order.
        workers: processes, this one included (>= 1).
    """

    def __init__(self, config: LocalPlannerConfig, gridmap: Optional[GridMap], ids: Sequence[str],
                 workers: int) -> None:
        self.workers = max(1, min(int(workers), len(ids))) if ids else 1
        self.home = {rid: i % self.workers for i, rid in enumerate(ids)}
        self.planners: Dict[str, object] = {}
        for rid in ids:
            local = self.home[rid] == 0
            self.planners[rid] = LocalPlanner(config, gridmap, rid) if local else RemotePlanner(rid)
        self._sent: Dict[str, ReferencePath] = {}  # the reference each worker holds, by robot
        self._conns: List[mp.connection.Connection] = []
        self.worker_peak_rss_mb: List[float] = []  # filled by close()
        # CPU [s] of the solves done in this process, and the sum over periods of what the
        # period's solves take on the free usable cores: the slowest process's CPU, or all of
        # them shared out over the cores if that is longer.
        self.local_solve_cpu_s = 0.0
        self.critical_solve_cpu_s = 0.0
        self._cores = usable_cores()
        self._procs: List[mp.Process] = []
        if self.workers > 1:
            if config.solver.jit:
                # Build every NLP here once, before forking: the workers inherit them instead
                # of each building its own (seconds of CPU per slot bucket). Without jit each
                # robot's fatrop takes seconds to build anyway, so the processes build lazily.
                next(p for p in self.planners.values() if isinstance(p, LocalPlanner)).prepare()
            self._start(config, gridmap)

    def _start(self, config: LocalPlannerConfig, gridmap: Optional[GridMap]) -> None:
        methods = mp.get_all_start_methods()
        ctx = mp.get_context("fork" if "fork" in methods else "spawn")  # fork: nothing to import again
        for w in range(1, self.workers):
            ids = [rid for rid, home in self.home.items() if home == w]
            mine, theirs = ctx.Pipe()
            proc = ctx.Process(target=_serve, args=(theirs, config, gridmap, ids), daemon=True,
                               name=f"ommp-sim-worker-{w}")
            proc.start()
            theirs.close()
            self._conns.append(mine)
            self._procs.append(proc)

    def step(self, requests: Sequence[Request]) -> List[LocalPlan]:
        """Solve every request (each robot at most once); plans in the order of ``requests``.

        Raises:
            OmmpError: what a planner raised (the first one, in request order).
        """
        batches: List[List[tuple]] = [[] for _ in range(self.workers)]
        where = []
        for req in requests:
            w = self.home[req.robot]
            where.append((w, len(batches[w])))
            if w:
                batches[w].append(self._message(req))
        for w in range(1, self.workers):
            self._conns[w - 1].send_bytes(pickle.dumps(batches[w], protocol=pickle.HIGHEST_PROTOCOL))
        cpu0 = time.process_time()
        local = iter([_solve(self.planners[r.robot], r) for r in requests if self.home[r.robot] == 0])
        mine = time.process_time() - cpu0
        remote, theirs = [], [0.0]
        for w in range(1, self.workers):
            answers, cpu = self._receive(w)
            remote.append(answers)
            theirs.append(cpu)
        self.local_solve_cpu_s += mine
        self.critical_solve_cpu_s += max(mine, max(theirs), (mine + sum(theirs)) / self._cores)
        plans = []
        for req, (w, i) in zip(requests, where):
            outcome = remote[w - 1][i] if w else next(local)
            if isinstance(outcome, BaseException):
                raise outcome
            plan, reason, max_pace = outcome
            if w:
                trigger = self.planners[req.robot].trigger
                trigger.reason, trigger.max_pace_mps = reason, max_pace
            plans.append(plan)
        return plans

    def _receive(self, w: int) -> list:
        try:
            return pickle.loads(self._conns[w - 1].recv_bytes())
        except (EOFError, OSError) as err:
            code = self._procs[w - 1].exitcode
            raise MpcError(f"simulator worker {w} (robots {', '.join(r for r, h in self.home.items() if h == w)})"
                           f" died (exit code {code})") from err

    def _message(self, req: Request) -> tuple:
        proxy = self.planners[req.robot]
        resets, proxy.trigger.resets = proxy.trigger.resets, []
        ref = None if self._sent.get(req.robot) is req.reference else req.reference
        self._sent[req.robot] = req.reference
        return req.robot, req.now, req.state, ref, req.neighbours, resets

    def close(self) -> None:
        """Stop the worker processes (idempotent); their peak memory goes to ``worker_peak_rss_mb``."""
        for conn in self._conns:
            try:
                conn.send_bytes(pickle.dumps(None))
                self.worker_peak_rss_mb.append(pickle.loads(conn.recv_bytes()))
                conn.close()
            except (OSError, EOFError):
                pass
        for proc in self._procs:
            proc.join(timeout=5.0)
            if proc.is_alive():
                proc.terminate()
        self._conns, self._procs = [], []


def _solve(planner: LocalPlanner, req: Request):
    """(plan, trigger reason, its pace bound) of one request, or the exception the planner raised."""
    try:
        plan = planner.step(req.now, req.state, req.reference, req.neighbours)
    except OmmpError as err:
        return err
    return plan, planner.trigger.reason, planner.trigger.max_pace_mps


def _serve(conn, config: LocalPlannerConfig, gridmap: Optional[GridMap], ids: Sequence[str]) -> None:
    """A worker: the planners of ``ids``; answers batches of requests until it gets None."""
    planners = {rid: LocalPlanner(config, gridmap, rid) for rid in ids}
    references: Dict[str, ReferencePath] = {}
    while True:
        try:
            batch = pickle.loads(conn.recv_bytes())
        except (EOFError, OSError):
            return  # the simulator went away
        if batch is None:
            conn.send_bytes(pickle.dumps(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0))
            return
        out, cpu0 = [], time.process_time()
        for rid, now, state, ref, neighbours, resets in batch:
            if ref is not None:
                references[rid] = ref  # the same object until the path changes (the planner checks identity)
            for t in resets:
                planners[rid].trigger.reset(t)
            out.append(_solve(planners[rid], Request(rid, now, state, references[rid], neighbours)))
        conn.send_bytes(_dumps((out, time.process_time() - cpu0)))


def _dumps(reply: tuple) -> bytes:
    try:
        return pickle.dumps(reply, protocol=pickle.HIGHEST_PROTOCOL)
    except (pickle.PicklingError, TypeError, AttributeError):  # an exception that does not pickle
        out, cpu = reply
        return pickle.dumps(([o if not isinstance(o, BaseException) else MpcError(str(o)) for o in out], cpu),
                            protocol=pickle.HIGHEST_PROTOCOL)
