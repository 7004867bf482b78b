"""The fleet in deterministic lockstep on simulated time (the core of ``python -m ommp_ros1 sim``).

At t = 0 the global planner plans every robot (AGS + NURBS). Then time advances
in command periods (5 ms at 200 Hz); every solve period (50 ms at 20 Hz):

1. replan answers requested in the previous period arrive: the global planner
   searches around the regions the higher-priority neighbours will occupy and
   the travel-time choice (Algorithm 3) decides whether the robot takes the
   new path;
2. arrivals, progress (``deadlock.py``) and the stop conditions are checked;
3. every driving robot runs its own local planner on its exact state, seeing
   only the neighbours within R (the global planner's ``DistanceTable``) and
   their trajectories as published ``message_delay_periods`` periods earlier,
   as over ROS; a raised replan flag becomes a request to the global planner.

Between solves, each robot's ``WheelCommandSource`` gives the 200 Hz wheel
commands and its ``Plant`` follows them within the wheel limits.

Repeatable runs: with ``solve_budget: iterations`` (the default) no wall clock
decides anything. The local planners run with an infinite time limit, so a solve
is never judged late and Ipopt has no wall-time stop; each solver's budget is
its ``solver.max_iter`` iterations. The same scenario and seed then give the
same trajectories on any machine load (the ROS node keeps the wall-clock limit:
there a late answer is really late). ``solve_budget: wall`` judges solves by
the wall clock as the node does (and is not repeatable). The solves of one
period run on ``workers`` processes (``parallel.py``) with the same results.

Arrived robots park and are published as fixed obstacles that everyone goes
around; in replans they are closed discs (two radii + ``parked_margin_m``), since they never
move again, unless the opt-in make-way rule (``make_way.py``) sends one to a refuge for a
robot it shuts in. ``--priority id`` replaces the paper's weights by a fixed order by
position in the robots file; the fleet does it by rewriting the weights a
robot sees relative to its own (see ``_view``).
"""
from __future__ import annotations

import logging
import math
import time
from collections import deque
from dataclasses import dataclass, field, replace
from typing import Callable, Deque, Dict, List, Optional

import numpy as np

from ..errors import OmmpError, PlannerError
from ..global_planner import DistanceTable, GlobalPlanner, GlobalPlannerConfig, choose_path, optimised_time
from ..local_planner import (SOLVED, LocalPlannerConfig, TrajectoryObstacle,
                             WheelCommandSource, avoid_points, outranks)
from ..local_planner.config import without_time_limit
from ..local_planner.lanes import Lanes
from ..local_planner.static import StaticObstacles
from ..scenario import Scenario
from .config import SimConfig
from .deadlock import ProgressField, StallMonitor
from .make_way import MakeWay
from .metrics import SafetyMonitor, polyline_length
from .output import TrajectoryWriter
from .parallel import PlannerPool, Request, auto_workers
from .plant import Plant
from .robot import ReplanEvent, SimRobot
from .yielding import Yielding

LOG = logging.getLogger(__name__)
_RANK_GAP_M = 1.0e6  # weight offset that makes the fixed order win every comparison [m]
_KDTREE_FROM = 64  # fleets this large use the k-d tree neighbour query


@dataclass
class SimResult:
    """Everything a finished (or stopped) run knows."""

    scenario: Scenario
    robots: List[SimRobot]
    end_time_s: float
    stop_reason: str
    deadlock: Optional[dict]
    events: List[ReplanEvent]
    safety: SafetyMonitor
    plan_wall_s: float
    wall_s: float
    sample_times: np.ndarray = field(default_factory=lambda: np.zeros(0))
    samples: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 5)))
    separation: np.ndarray = field(default_factory=lambda: np.zeros(0))
    yielding_events: list = field(default_factory=list)
    make_way_events: list = field(default_factory=list)
    workers: int = 1  # processes that solved the local planners
    worker_peak_rss_mb: List[float] = field(default_factory=list)  # peak memory of each extra process [MB]
    free_cores_wall_s: float = 0.0  # the run's wall time on free cores, from CPU times (see Fleet.run)


class Fleet:
    """A scenario set up for a run (see module doc).

    Args:
        scenario: map and robots.
        config: simulator settings.
        global_config, local_config: planner settings (their robot radius is
            replaced by the scenario's).
        starts: optional start poses replacing the scenario's (perturbed starts).
    """

    def __init__(self, scenario: Scenario, config: Optional[SimConfig] = None,
                 global_config: Optional[GlobalPlannerConfig] = None,
                 local_config: Optional[LocalPlannerConfig] = None) -> None:
        self.scenario, self.config = scenario, config or SimConfig()
        radius = scenario.robot_radius
        self.global_config = replace(global_config or GlobalPlannerConfig(), robot_radius_m=radius)
        lcfg = local_config or LocalPlannerConfig()
        self.local_config = replace(lcfg, model=replace(lcfg.model, robot_radius_m=radius))
        self.control_dt = 1.0 / self.local_config.horizon.control_hz
        self.ticks_per_solve = int(round(self.local_config.horizon.control_hz / self.local_config.horizon.solve_hz))
        self.ticks_per_sample = max(1, int(math.floor(self.config.sample_period_s / self.control_dt + 1e-9)))
        self.pool = PlannerPool(self._planner_config(), scenario.map, [r.id for r in scenario.robots],
                                self._workers(len(scenario.robots)))
        lanes = self.local_config.lanes  # the map's obstacle tree only when lanes are on (start-up)
        self.lanes = Lanes(lanes, StaticObstacles(scenario.map, self.local_config) if lanes.offset_m > 0 else None)
        self.robots = [self._robot(i, spec) for i, spec in enumerate(scenario.robots)]
        self.by_id = {r.id: r for r in self.robots}
        comm = self.config.comm_radius_m or self.local_config.barrier.radius_m
        method = "kdtree" if len(self.robots) >= _KDTREE_FROM else "table"
        self.table = DistanceTable([r.id for r in self.robots], radius=comm, method=method)
        self.global_planner = GlobalPlanner(scenario.map, self.global_config)
        self.progress = ProgressField(scenario.map, radius, self.config.progress_cell_m,
                                      {r.id: (r.spec.goal.x, r.spec.goal.y) for r in self.robots})
        self.stall = StallMonitor(self.config.stall_time_s, self.config.progress_min_m)
        self.safety = SafetyMonitor([r.id for r in self.robots], radius, scenario.map)
        self.events: List[ReplanEvent] = []
        self.now = 0.0
        self._tick = 0
        self._history: Deque[Dict[str, TrajectoryObstacle]] = deque(maxlen=max(1, self.config.message_delay_periods))
        self._pending: Dict[str, str] = {}
        self.parked_radius_m = 2 * radius + self.config.parked_margin_m  # closed disc in replans [m]
        self.policy = Yielding(self) if self.config.yielding else None
        self.make_way = MakeWay(self) if self.config.make_way else None

    def _robot(self, index: int, spec) -> SimRobot:
        lim = self.local_config.limits
        state = np.array([spec.start.x, spec.start.y, 0.0, 0.0, spec.start.yaw])
        plant = Plant(self.local_config.model, lim, state, tolerance=self.config.limit_tolerance)
        return SimRobot(spec, index, plant, self.pool.planners[spec.id], WheelCommandSource(self.local_config),
                        self.lanes)

    def _planner_config(self) -> LocalPlannerConfig:
        """The local planners' configuration: with the iteration budget, no wall-clock limit (module doc)."""
        if self.config.solve_budget == "wall":
            return self.local_config
        return without_time_limit(self.local_config)

    def _workers(self, robots: int) -> int:
        """Processes for the solves; 1 without message delay (each solve then sees this period's plans)."""
        if self.config.message_delay_periods == 0:
            return 1
        return self.config.workers or auto_workers(robots)

    # ---- the run ------------------------------------------------------------------
    def plan_all(self) -> List[str]:
        """Global plans for every robot at t = 0; returns the messages of robots that failed."""
        failures = []
        for rid, result in self.global_planner.plan_fleet(r.spec for r in self.robots).items():
            robot = self.by_id[rid]
            if isinstance(result, PlannerError):
                robot.plan_error = str(result)
                failures.append(str(result))
                continue
            robot.follow(result)
            robot.path_length_m = result.length_m
            robot.shortest_m = min(result.length_m, polyline_length(result.orders[0]))
        return failures

    def run(self, writer: Optional[TrajectoryWriter] = None,
            on_cycle: Optional[Callable[[float, int], None]] = None) -> SimResult:
        """Plan, then simulate until every robot arrived, the fleet is stuck, or max time.

        Args:
            writer: receives every sample (trajectories.csv); None keeps none.
            on_cycle: called every solve period with (simulated time [s], robots arrived).
        """
        wall0, cpu0 = time.perf_counter(), time.process_time()
        failures = self.plan_all()
        plan_wall = time.perf_counter() - wall0
        separation: List[float] = []
        deadlock, reason = None, ""
        try:
            while True:
                if self._tick % self.ticks_per_sample == 0:
                    self._sample(writer, separation)
                if self._tick % self.ticks_per_solve == 0:
                    reason, deadlock = self._solve_period()
                    if on_cycle is not None:
                        on_cycle(self.now, sum(r.arrived_at is not None for r in self.robots))
                    if reason:
                        break
                self._drive()
        except OmmpError as err:
            reason = f"error at t = {self.now:.2f} s: {err}"
            LOG.error("%s", reason)
        except KeyboardInterrupt:
            reason = f"interrupted at t = {self.now:.2f} s"
        finally:
            self.pool.close()
        if failures:
            reason = "; ".join(["not every robot could be planned: " + " | ".join(failures), reason])
        times, states = writer.arrays() if writer is not None else (np.zeros(0), np.zeros((0, 0, 5)))
        return SimResult(self.scenario, self.robots, self.now, reason, deadlock, self.events, self.safety,
                         plan_wall, time.perf_counter() - wall0, times, states, np.array(separation),
                         list(self.policy.events) if self.policy is not None else [],
                         list(self.make_way.events) if self.make_way is not None else [], self.pool.workers,
                         list(self.pool.worker_peak_rss_mb), self._free_cores_wall(cpu0))

    def _free_cores_wall(self, cpu0: float) -> float:
        """Wall time [s] the run would take with a free core per process: this process's CPU,
        with its own solves replaced by the slowest process's in each period. Other programs
        on the machine change the measured wall time, not this."""
        main = time.process_time() - cpu0
        return main - self.pool.local_solve_cpu_s + self.pool.critical_solve_cpu_s

    def _sample(self, writer: Optional[TrajectoryWriter], separation: List[float]) -> None:
        window = self.safety.take_window()
        if self._tick > 0:
            separation.append(window)
        if writer is not None:
            writer.write(self.now, np.array([r.plant.state for r in self.robots]))

    def _drive(self) -> None:
        """One command period: every base follows its wheel command."""
        for robot in self.robots:
            vr, vl = robot.source.command(self.now)
            robot.plant.step(vr, vl, self.control_dt)
        self._tick += 1
        self.now = self._tick * self.control_dt
        self.safety.tick(self.now, np.array([r.xy for r in self.robots]))

    def _solve_period(self):
        """Steps 1-3 of the module doc; returns (stop reason or "", deadlock or None)."""
        self._answer_replans()
        self._check_arrivals()
        if self.make_way is not None:
            self.make_way.step(self.now)
        active = [r.id for r in self.robots if r.active]
        for rid in active:
            robot = self.by_id[rid]
            self.stall.update(self.now, rid, self.progress.distance(rid, *robot.xy))
        # a robot waiting at a refuge goes back to its goal in a later period (MovingAI-100 stopped
        # with a29 waiting, 99 of 100 home)
        if not active and not any(r.waiting for r in self.robots):
            return "all robots arrived" if all(r.arrived_at is not None for r in self.robots) \
                else "every planned robot arrived", None
        if self.stall.deadlocked(self.now, active):
            return "deadlock", self._deadlock_report(active)
        if self.now >= self.config.max_time_s - 1e-9:
            return f"max time {self.config.max_time_s:g} s reached", None
        if self.policy is not None:
            self.policy.step(self.now)
        self._plan_cycle()
        return "", None

    def _deadlock_report(self, active: List[str]) -> dict:
        stuck = self.stall.stuck(self.now, active)
        robots = [{"id": rid, "x": round(float(self.by_id[rid].xy[0]), 3),
                   "y": round(float(self.by_id[rid].xy[1]), 3),
                   "idle_s": round(self.stall.idle_s(self.now, rid), 2)} for rid in stuck]
        LOG.warning("deadlock at t = %.2f s: %s", self.now,
                    ", ".join(f"{r['id']} at ({r['x']:.2f}, {r['y']:.2f})" for r in robots))
        return {"t": round(self.now, 3), "robots": robots}

    def _check_arrivals(self) -> None:
        for robot in self.robots:
            if not robot.active or (self.make_way is not None and robot.id in self.make_way.away):
                continue
            if self.at_rest_near(robot, (robot.spec.goal.x, robot.spec.goal.y)):
                robot.arrived_at = self.now
                robot.source.stop(self.now, "arrived")
                self.stall.arrived(self.now)

    def at_rest_near(self, robot: SimRobot, xy) -> bool:
        """True if ``robot`` is within the arrival tolerance of ``xy`` [m], both wheels below the arrival speed."""
        cfg = self.config
        near = math.hypot(robot.xy[0] - xy[0], robot.xy[1] - xy[1]) <= cfg.arrival_tolerance_m
        return near and float(np.max(np.abs(robot.plant.state[2:4]))) <= cfg.arrival_speed_mps

    # ---- planning -----------------------------------------------------------------
    def _plan_cycle(self) -> None:
        for robot in self.robots:
            self.table.update(robot.id, float(robot.xy[0]), float(robot.xy[1]))
        neighbours = self.table.neighbours()
        delay = self.config.message_delay_periods
        inbox = self._history[0] if delay > 0 and len(self._history) == delay else {}
        fresh: Dict[str, TrajectoryObstacle] = {}
        radius, speed = self.scenario.robot_radius, self.local_config.limits.wheel_speed_mps
        order = self._planning_order()
        if delay > 0:  # every solve sees last period's messages only: solve them all at once
            driving = [r for r in order if r.active]
            requests = [Request(r.id, self.now, r.plant.state, r.reference,
                                [self._view(r, inbox[j]) for j in neighbours[r.id] if j in inbox])
                        for r in driving]
            plans = dict(zip((r.id for r in driving), self.pool.step(requests)))
        for robot in order:
            if not robot.active:
                fresh[robot.id] = robot.parked_obstacle(self.now, radius)
                continue
            if delay > 0:
                plan = plans[robot.id]
            else:  # in planning order, each seeing the plans solved before it in this period
                seen = [self._view(robot, fresh[j]) for j in neighbours[robot.id] if j in fresh]
                plan = robot.planner.step(self.now, robot.plant.state, robot.reference, seen)
            self._take(robot, plan, fresh, radius, speed)
        self._history.append(fresh)

    def _take(self, robot: SimRobot, plan, fresh: Dict[str, TrajectoryObstacle], radius: float,
              speed: float) -> None:
        """Drive ``plan`` from now on, publish it, and pass a raised flag to the global planner."""
        robot.last_plan = plan
        robot.source.set_plan(plan)
        robot.solve_s.append(plan.solve_time_s)
        robot.fallbacks += plan.status != SOLVED
        fresh[robot.id] = robot.published(plan, radius, speed)
        if plan.replan:
            self._request_replan(robot)
        robot.flags += bool(plan.replan and not robot.flag_up)
        robot.flag_up = bool(plan.replan)

    def _planning_order(self) -> List[SimRobot]:
        """Order of the solves; it only matters without message delay (fresh plans seen)."""
        if self.config.priority == "id":
            return list(self.robots)
        return sorted(self.robots, key=lambda r: (-r.weight(), r.id))

    def _view(self, robot: SimRobot, other: TrajectoryObstacle) -> TrajectoryObstacle:
        """``other`` as ``robot`` sees it; in id mode its weight encodes the fixed order."""
        if other.weight is None:
            return other
        higher = self._outranked_by(robot, other)
        if not higher and self.policy is not None and \
                self.policy.guards(float(np.hypot(*(other.xy[0] - robot.xy)))):
            return replace(other, weight=None, path_xy=None)  # the guard of the yielding rule
        if self.config.priority == "id" or (self.policy is not None and self.policy.locked(robot.id, other.id)):
            mine = robot.weight()
            return replace(other, weight=mine + _RANK_GAP_M if higher else mine - _RANK_GAP_M)
        return other

    def ranks_above(self, a: SimRobot, b: SimRobot) -> bool:
        """True if robot ``a`` has priority over robot ``b`` by their weights now (or the fixed order)."""
        if self.config.priority == "id":
            return a.index < b.index
        return outranks(a.id, a.weight(), b.id, b.weight(), self.local_config.barrier.priority_hysteresis_m)

    def _outranked_by(self, robot: SimRobot, other: TrajectoryObstacle) -> bool:
        """True if ``other`` has priority over ``robot`` under the chosen rule."""
        if other.weight is None:
            return True
        if self.policy is not None and self.policy.locked(robot.id, other.id):
            return self.policy.outranks(other.id, robot.id)
        if self.config.priority == "id":
            return self.by_id[other.id].index < robot.index
        return outranks(other.id, other.weight, robot.id, robot.weight(),
                        self.local_config.barrier.priority_hysteresis_m)

    # ---- replanning (Algorithm 3) -----------------------------------------------
    def _request_replan(self, robot: SimRobot) -> None:
        if not self.config.replan or robot.id in self._pending:
            return
        if self.now - robot.last_request < self.config.replan_cooldown_s:
            return
        # Near its goal a detour does not pay off, unless the robot stalled: behind a robot parked
        # on its way (warehouse-32's staging rows) nothing else ever moves it.
        stalled = robot.planner.trigger.max_pace_mps is not None
        if robot.weight() < self.config.replan_min_remaining_m and not stalled:
            return
        robot.last_request = self.now
        self._pending[robot.id] = robot.planner.trigger.reason

    def _answer_replans(self) -> None:
        inbox = self._history[-1] if self._history else {}
        for rid, why in sorted(self._pending.items()):
            robot = self.by_id[rid]
            # a robot giving way drives the yielding rule's path to its refuge, not to its goal (a
            # request from before it was sent took single_lane seed 0's r0 back into its leader's way)
            giving_way = self.policy is not None and rid in self.policy.giving_way
            away = self.make_way is not None and rid in self.make_way.away  # it drives to its refuge too
            if robot.active and not giving_way and not away:
                self._replan(robot, why, inbox)
        self._pending.clear()

    def _replan(self, robot: SimRobot, why: str, inbox: Dict[str, TrajectoryObstacle]) -> None:
        # Algorithm 3's regions round the higher-priority neighbours (``avoid_points``).
        # A parked robot never moves again: a closed disc, as a blocker is over ROS (a penalised
        # region let the new path pass 0.5 m from it, where its local planner stood for good).
        higher = [o for o in inbox.values() if o.id != robot.id and self._outranked_by(robot, o)]
        closed = [o.xy[0] for o in higher if not self.by_id[o.id].active]
        avoid_xy = avoid_points(robot.xy, [o for o in higher if self.by_id[o.id].active], self.table.radius)
        goal = robot.spec.goal
        try:
            new = self.global_planner.replan(robot.id, robot.xy, (goal.x, goal.y), avoid_xy,
                                             closed_xy=np.array(closed) if closed else None,
                                             closed_radius_m=self.parked_radius_m)
        except PlannerError as err:
            self.events.append(ReplanEvent(self.now, robot.id, why, False, error=str(err)))
            robot.planner.trigger.reset(self.now)
            return
        remain = robot.reference.remaining(robot.xy)
        t_opti, pred = self._optimised_time(robot, remain)
        choice = choose_path(robot.plant.odometer_m, self.now, new.length_m, t_opti, remain, pred,
                             v_ref_mps=self.local_config.limits.wheel_speed_mps)
        if choice.use_new:
            robot.follow(new)
            robot.replans += 1
        self.events.append(ReplanEvent(self.now, robot.id, why, choice.use_new, choice.t_new_s,
                                       choice.t_old_s, new.length_m))
        robot.planner.trigger.reset(self.now)

    def _optimised_time(self, robot: SimRobot, remain_m: float):
        """(T_opti [s], S_pred [m]) of Algorithm 3 for a fixed-horizon local planner.

        The paper's local trajectory runs to the local goal in a free time t, so
        waiting makes it longer. Ours spans a fixed 1.5 s, so T_opti is the time
        to reach the local goal (horizon reach + dis_f ahead, S_pred) at the
        pace along the path the current plan makes; a robot that queues plans
        little progress and its T_opti grows as the paper's does.
        """
        lcfg = self.local_config
        plan, ref = robot.last_plan, robot.lane
        if plan is None:
            return 0.0, 0.0
        reach = lcfg.limits.wheel_speed_mps * lcfg.horizon.step_s * lcfg.horizon.matching_points
        pred = min(reach + lcfg.horizon.forward_search_m, remain_m)
        s_now = ref.project(robot.xy)[0][0]
        progress = max(ref.project(plan.states[-1, :2])[0][0] - s_now, 0.0)
        pace = progress / max(plan.end_time - plan.times[0], 1e-6)
        # a stall's bound: its plans showed progress it never made
        t_opti = optimised_time(pred, pace, self.global_config.replan.t_opti_cap_s, robot.planner.trigger.max_pace_mps)
        return t_opti, pred
