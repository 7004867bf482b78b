"""``LocalPlanner``: one robot's local planner, ROS-free (Algorithms 1 and 2).

Usage (the fleet simulator and the ROS node drive it the same way)::

    planner = LocalPlanner(config, gridmap, robot_id="robot_0")
    plan = planner.step(now, state, reference, neighbours, obstacles)
    source.set_plan(plan)              # WheelCommandSource, read at 200 Hz

``state`` is [x, y, v_r, v_l, theta] (odometry), ``reference`` a
:class:`ReferencePath`, ``neighbours`` the fleet robots inside R as
:class:`TrajectoryObstacle` with a weight (the planner keeps only those that
outrank it), ``obstacles`` people/forklifts/foreign robots (always higher
priority). ``step`` returns a :class:`LocalPlan` whose status is ``solved``,
``fallback`` (the solve failed or was late: previous plan, then braking) or
``braking``; it raises :class:`InvalidState` for non-finite or malformed input
and never for a failed solve.
"""
from __future__ import annotations

import logging
import time
from typing import Dict, List, Optional, Sequence

import numpy as np

from ..errors import InvalidState
from ..gridmap import GridMap
from .config import LocalPlannerConfig
from .controller import braking_plan, fallback_plan
from .cylinders import resample, segment_distance
from .model import NX, discrete_dynamics
from .nlp import LocalNlp, NlpInput, NlpResult, empty_input
from .plan import SOLVED, LocalPlan
from .priority import PriorityMemory, TrajectoryObstacle
from .reference import ReferencePath
from .static import StaticObstacles
from .trigger import ReplanTrigger

LOG = logging.getLogger(__name__)
_TOL = 1e-3  # accepted constraint violation of a returned solution [m]
_LINE_TOL = 0.02  # the goal line lies this far past the path's end [m]


class LocalPlanner:
    """The local planner of one robot (see module doc).

    Args:
        config: local planner configuration.
        gridmap: static obstacles; None for open space.
        robot_id: this robot's id (ties in priority, error messages).
    """

    def __init__(self, config: LocalPlannerConfig, gridmap: Optional[GridMap] = None,
                 robot_id: str = "robot") -> None:
        self.config, self.robot_id = config, robot_id
        self.static = StaticObstacles(gridmap, config) if gridmap is not None else None
        self.sectors = config.static.sectors if gridmap is not None else 0
        self.trigger = ReplanTrigger(config.trigger)
        self.priority = PriorityMemory(robot_id, config.barrier.priority_hysteresis_m,
                                       config.barrier.off_plan_hold_s)
        self.previous: Optional[LocalPlan] = None
        self.last_solved: Optional[LocalPlan] = None  # fallbacks derive from it, so they never compound
        self._solvers: Dict[tuple, LocalNlp] = {}
        self._line: Optional[tuple] = None  # (reference, b) of the last goal line
        self._rollout = discrete_dynamics(config.model, config.horizon.step_s).map(1)

    # ---- public -------------------------------------------------------------------
    def solver(self, slots: int, name: str) -> LocalNlp:
        """The NLP for the smallest slot bucket >= ``slots`` (built on first use)."""
        bucket = min(b for b in self.config.barrier.slot_buckets if b >= slots)
        key = (bucket, name)
        if key not in self._solvers:
            self._solvers[key] = LocalNlp(self.config, bucket, name, self.sectors)
        return self._solvers[key]

    def prepare(self) -> None:
        """Build (and with jit, compile or load from the cache) every solver this planner may use.

        Call it at start-up so the first solves are not slowed by construction;
        with a warm cache this takes a few seconds, the first time ~1 min per
        slot bucket (see ``python -m ommp_ros1.local_planner.precompile``).
        """
        names = [self.config.solver.name] + ([self.config.solver.fallback] if self.config.solver.fallback else [])
        for bucket in self.config.barrier.slot_buckets:
            for name in dict.fromkeys(names):
                self.solver(bucket, name)

    def step(self, now: float, state: np.ndarray, reference: ReferencePath,
             neighbours: Sequence[TrajectoryObstacle] = (),
             obstacles: Sequence[TrajectoryObstacle] = ()) -> LocalPlan:
        """Plan from ``state`` at time ``now`` [s] (see module doc)."""
        state = self._check_state(state)
        weight = reference.remaining(state[:2])
        chosen = self._obstacles(now, state, weight, neighbours, obstacles)
        data, warm_x, warm_u = self._input(now, state, reference, chosen)
        result, name = self._solve(data, warm_x, warm_u, len(chosen))
        plan = self._accept(now, state, data, chosen, result, name, weight)
        higher = [o.path_xy for o in chosen if o.path_xy is not None]
        d0 = 2 * self.config.model.robot_radius_m + self.config.barrier.margin_m
        replan = self.trigger.update(now, weight, plan.states[:, :2], higher, d0)
        plan = LocalPlan(plan.times, plan.states, plan.controls, plan.status, plan.solve_time_s,
                         plan.solver, plan.reason, replan, weight, plan.extra)
        self.previous = plan
        if plan.status == SOLVED:
            self.last_solved = plan
        return plan

    # ---- inputs -------------------------------------------------------------------
    def _check_state(self, state) -> np.ndarray:
        q = np.asarray(state, dtype=float)
        if q.shape != (NX,):
            raise InvalidState(f"{self.robot_id}: state must be [x, y, v_r, v_l, theta], got shape {q.shape}")
        if not np.all(np.isfinite(q)):
            bad = [n for n, v in zip(("x", "y", "v_r", "v_l", "theta"), q) if not np.isfinite(v)]
            raise InvalidState(f"{self.robot_id}: odometry has non-finite {', '.join(bad)}: {q.tolist()}")
        return q

    def _obstacles(self, now, state, weight, neighbours, obstacles) -> List[TrajectoryObstacle]:
        """Higher-priority neighbours and all moving obstacles inside R, nearest first, at most K."""
        bar = self.config.barrier
        # A neighbour off a solved plan cannot get out of the way: it outranks everyone
        # (for a hold time after; both memories are updated every period).
        rule = bar.off_plan_outranks
        keep = [o for o in neighbours if (rule and self.priority.off_plan(o.id, o.committed, now))
                | self.priority.outranks(o.id, o.weight, weight)]
        keep += list(obstacles)
        now_dist = []
        for o in keep:
            here = resample(o.times, o.xy, np.array([now]), f"obstacle {o.id}")[0]
            now_dist.append(float(np.hypot(*(here - state[:2]))))
        ranked = sorted((d, i) for i, d in enumerate(now_dist) if d <= bar.radius_m + 1e-9)
        return [keep[i] for _, i in ranked[: bar.max_obstacles]]

    def _input(self, now, state, reference, chosen):
        cfg, n = self.config, self.config.horizon.matching_points
        times = now + cfg.horizon.step_s * np.arange(n + 1)
        warm_x, warm_u = self._warm(now, state, times)
        data = empty_input(cfg, self.solver(len(chosen), cfg.solver.name).slots, self.sectors)
        data.q0 = state
        s_now = reference.project(state[:2])[0][0]
        # The goal lies beyond what the horizon can reach, so a plan (which the
        # lower-priority robots take as a prediction) ends moving, not parked.
        reach = cfg.limits.wheel_speed_mps * cfg.horizon.step_s * cfg.horizon.matching_points
        s_goal = s_now + reach + cfg.horizon.forward_search_m
        data.goal = reference.point_at(s_goal)
        data.stop = 1.0 if s_goal >= reference.s[-1] else 0.0
        if data.stop and len(reference.xy) > 1:
            data.goal_line = self._goal_line(reference, state)
        _, foot, tangent = reference.project(warm_x[1:, :2])
        data.ref, data.normal = foot, np.column_stack([-tangent[:, 1], tangent[:, 0]])
        if self.static is not None:
            data.planes = self.static.half_planes(warm_x[:, :2])
        for j, o in enumerate(chosen):
            self._fill_slot(data, j, o, times, state)
        data.path_scale = self._path_scale(data, warm_x)
        return data, warm_x, warm_u

    def _path_scale(self, data: NlpInput, warm_x: np.ndarray) -> float:
        """Lower the path weight when a hard obstacle's trajectory conflicts with the warm start.

        Slowing down cannot clear a robot that comes head-on along the same
        path; the lower weight lets this robot step aside early, while it still can.
        """
        extra = self.config.barrier.soft_extra_m
        for j in np.nonzero(data.hard)[0]:
            rel = warm_x[:, :2] - data.obs[j]
            if np.min(segment_distance(rel[:-1], rel[1:])) < data.d0[j] + extra:
                return self.config.weights.path_yield
        return 1.0

    def _goal_line(self, reference: ReferencePath, state: np.ndarray) -> np.ndarray:
        """The line across the path's end that the plan must not pass (no overshoot).

        It lies just past the end, or where the robot could still stop from its
        current speed at the acceleration limit if that is farther (so the NLP
        stays feasible); for the same path it only moves outward when it must.
        """
        t_end = reference.project(reference.end[None])[2][0]
        v = 0.5 * (state[2] + state[3])
        vmax = max(abs(state[2]), abs(state[3]), 1e-9)
        reach = float(t_end @ state[:2]) + max(v, 0.0) * vmax / (2.0 * self.config.limits.wheel_accel_mps2)
        wanted = max(float(t_end @ reference.end), reach) + _LINE_TOL
        previous = self._line[1] if self._line is not None and self._line[0] is reference else np.inf
        # Never farther out than last time unless the robot could not stop before it:
        # re-deriving it from the speed every cycle lets a robot creep past its goal.
        b = max(min(previous, wanted), reach + 0.2 * _LINE_TOL)
        self._line = (reference, b)
        return np.array([t_end[0], t_end[1], b])

    def _fill_slot(self, data: NlpInput, j: int, o: TrajectoryObstacle, times, state) -> None:
        bar = self.config.barrier
        data.obs[j] = resample(o.times, o.xy, times, f"obstacle {o.id}")
        data.d0[j] = self.config.model.robot_radius_m + o.radius_m + bar.margin_m
        r = float(np.hypot(*(data.obs[j, 0] - state[:2])))
        data.b_prev[j] = r - data.d0[j]
        data.decay[j] = 1.0 if r < data.d0[j] else 1.0 - bar.gamma
        data.hard[j] = r < bar.hard_radius_m
        data.omega[j] = 0.0 if data.hard[j] else bar.c0 / (bar.c1 * r + bar.c2)

    def _warm(self, now, state, times):
        """Previous solution at the new matching instants, or a coasting roll-out."""
        n = self.config.horizon.matching_points
        prev = self.previous
        if prev is not None and prev.times[0] <= now <= prev.end_time:
            u = np.array([prev.controls[min(np.searchsorted(prev.times, t, "right") - 1, n - 1)]
                          for t in times[:-1]])
        else:
            u = np.zeros((n, 2))
        x = np.zeros((n + 1, NX))
        x[0] = state
        for k in range(n):
            x[k + 1] = np.asarray(self._rollout(x[k], u[k])).ravel()
        return x, u

    # ---- solving ------------------------------------------------------------------
    def _solve(self, data, warm_x, warm_u, count):
        cfg = self.config
        names = [cfg.solver.name] + ([cfg.solver.fallback] if cfg.solver.fallback else [])
        nlps = [self.solver(count, name) for name in dict.fromkeys(names)]  # built before timing
        start, result, used, cpu = time.perf_counter(), None, names[0], 0.0
        for nlp in nlps:
            result, used = nlp.solve(data, warm_x, warm_u), nlp.solver_name
            cpu += result.cpu_time_s
            if result.success and self._violation(data, result) <= _TOL:
                break
            result.success = False
        result.solve_time_s, result.cpu_time_s = time.perf_counter() - start, cpu
        return result, used

    def _violation(self, data: NlpInput, result: NlpResult) -> float:
        """Largest violation [m] of a hard obstacle or map constraint by the solution."""
        p = result.states[:, :2]
        worst = 0.0
        for j in np.nonzero(data.hard)[0]:
            rel = p - data.obs[j]
            gap = data.d0[j] - segment_distance(rel[:-1], rel[1:])
            # A robot that starts inside d0 is only asked to recover (CBF with B(-1) < 0).
            worst = max(worst, float(np.max(gap)) - max(0.0, -float(data.b_prev[j])))
        planes = data.planes
        for k in range(1, len(p)):
            for rows in (planes[k - 1], planes[k]) if planes.shape[1] else ():
                worst = max(worst, float(np.max(rows[:, 2] - rows[:, :2] @ p[k])))
            worst = max(worst, float(data.goal_line[:2] @ p[k] - data.goal_line[2]))
        return worst

    def _fallback_collides(self, plan: LocalPlan, data: NlpInput, count: int) -> bool:
        """True if ``plan`` comes closer than d0 to a chosen obstacle while nearing it.

        The stale plan was solved against where the obstacles were then; the
        obstacles have moved since (a higher robot met head-on), so driving it
        on blindly is what collides. A robot already inside d0 is only held to
        not getting closer.
        """
        p = plan.states[:, :2]
        for j in range(count):
            rel = p - data.obs[j]
            gap = segment_distance(rel[:-1], rel[1:])
            if np.min(gap) < min(data.d0[j], float(np.hypot(*rel[0]))) - 1e-6:
                return True
        return False

    def _accept(self, now, state, data, chosen, result, name, weight) -> LocalPlan:
        cfg = self.config
        late = result.solve_time_s > cfg.horizon.solve_time_limit_s
        if result.success and not late:
            times = now + cfg.horizon.step_s * np.arange(cfg.horizon.matching_points + 1)
            return LocalPlan(times, result.states, result.controls, SOLVED, result.solve_time_s, name,
                             weight=weight, extra={"status": result.status, "cpu_s": result.cpu_time_s,
                                                   "iterations": result.iterations})
        why = f"solve late ({result.solve_time_s * 1e3:.0f} ms)" if result.success else \
            f"solve failed ({name}: {result.status})"
        LOG.warning("%s: %s, falling back", self.robot_id, why)
        plan = None
        if self.last_solved is not None:
            plan = fallback_plan(self.last_solved, now, state, cfg, why)
            if cfg.barrier.off_plan_outranks and self._fallback_collides(plan, data, len(chosen)):
                why += "; fallback would hit an obstacle, braking"
                plan = None
        if plan is None:
            plan = braking_plan(now, state, cfg, why)
        return LocalPlan(plan.times, plan.states, plan.controls, plan.status, result.solve_time_s,
                         name, why, weight=weight, extra={"status": result.status, "cpu_s": result.cpu_time_s,
                                                          "iterations": result.iterations})
