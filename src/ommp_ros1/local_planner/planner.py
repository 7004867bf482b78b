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

import itertools
import logging
import math
import time
from dataclasses import replace
from typing import Dict, List, Optional, Sequence

import numpy as np

from ..errors import InvalidState
from ..gridmap import GridMap
from .config import LocalPlannerConfig
from .controller import braking_plan, fallback_plan
from .cylinders import segment_distance
from .lanes import Lanes
from .model import NX, discrete_dynamics
from .nlp import LocalNlp, NlpInput, NlpResult, empty_input
from .overload import SolveTiming
from .plan import AT_REST_MPS, BRAKING, EVADING, FALLBACK, SOLVED, LocalPlan
from .guard import brake_now, d0, distance_now, follows, guard_radius, state_on_plan, stopping
from .priority import PriorityMemory, TrajectoryObstacle
from .reference import ReferencePath
from .standstill import gets_on, path_warm, standing, waits_for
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
        self.lanes = Lanes(config.lanes, self.static)
        self.trigger = ReplanTrigger(config.trigger)
        self.priority = PriorityMemory(robot_id, config.barrier.priority_hysteresis_m,
                                       config.barrier.off_plan_hold_s)
        self.previous: Optional[LocalPlan] = None
        self.last_solved: Optional[LocalPlan] = None  # fallbacks derive from it, so they never compound
        self.timing = SolveTiming(config)  # late answers and the overload cap
        self._solvers: Dict[tuple, LocalNlp] = {}
        self._line: Optional[tuple] = None  # (reference, b) of the last goal line
        self._lane: Optional[tuple] = None  # (reference given, the one tracked: lanes.keep_right)
        # the whole warm-start roll-out in one call (one call per step cost more than the step)
        self._rollout = discrete_dynamics(config.model, config.horizon.step_s).mapaccum(
            config.horizon.matching_points)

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
        reference = self._in_lane(reference)
        s_now = reference.arc_length(state[:2])  # projected once, for the weight and _input's goal
        weight = reference.remaining(state[:2], s_now)
        chosen = self._obstacles(now, state, weight, neighbours, obstacles)
        data, warm_x, warm_u = self._input(now, state, reference, chosen, s_now)
        plan = self._solved_or_late(now, state, reference, chosen, data, warm_x, warm_u, weight)
        count = len(chosen)
        if plan.status == SOLVED and standing(plan, reference, s_now) and \
                not waits_for(data.obs[:count], data.hard[:count]):
            plan = self._along_path(now, state, reference, chosen, s_now, weight, plan)
        holder = self._release_held(now, state, weight, neighbours) if plan.status != BRAKING else None
        if holder is not None:
            plan = replace(braking_plan(now, state, self.config, f"keeps braking until {holder} (higher, off its plan) "
                                                                 f"is back on a plan"),
                           solve_time_s=plan.solve_time_s, solver=plan.solver, weight=weight, extra=plan.extra)
        higher = [o.path_xy for o in chosen if o.path_xy is not None]
        replan = self.trigger.update(now, weight, plan.states[:, :2], higher,
                                     d0(self.config, self.config.model.robot_radius_m))
        plan = LocalPlan(plan.times, plan.states, plan.controls, plan.status, plan.solve_time_s,
                         plan.solver, plan.reason, replan, weight, plan.extra)
        self.previous = plan
        if plan.status == SOLVED:
            self.last_solved = plan
        return plan

    def _in_lane(self, reference: ReferencePath) -> ReferencePath:
        """The line tracked beside ``reference`` (``lanes``), made once per reference."""
        if self._lane is None or self._lane[0] is not reference:
            self._lane = (reference, self.lanes.of(reference))
        return self._lane[1]

    def _solved_or_late(self, now, state, reference, chosen, data, warm_x, warm_u, weight) -> LocalPlan:
        """This period's plan: the last late answer if it is still valid, else the solve's (or its
        fallback); see ``overload.SolveTiming``."""
        plan = self.timing.rechecked(now, state, reference, data, weight,
                                     lambda p: self._intrusion(p, data, len(chosen)))
        if plan is None:
            result, name, relaxed = self._solve(data, warm_x, warm_u, len(chosen))
            plan = self._accept(now, state, data, chosen, result, name, weight, relaxed)
            self.timing.record(now, reference, result, relaxed)
        if math.isfinite(data.speed_cap) and plan.status == SOLVED and not plan.reason:
            plan = replace(plan, reason=self.timing.reason(now, data.speed_cap))
        return plan

    def _release_held(self, now, state, weight, neighbours) -> Optional[str]:
        """The id of a neighbour that holds this robot in braking, or None.

        A robot that braked last period (its NLP was infeasible) leaves braking
        only after every higher-priority neighbour (by weight) within the guard
        radius that is itself off its plan (braking, on a tail or evading) and
        still moving is back on a solved plan: two robots that leave braking in
        the same period each count on the other to go on braking (circle_swap
        collided so). The top robot of such a cluster is
        never held, so the order always ends; a neighbour at rest is not braking
        any more and holds nobody.
        """
        bar = self.config.barrier
        if not bar.hold_braking or self.previous is None or self.previous.status != BRAKING:
            return None
        for o in neighbours:
            if o.committed or o.state0 is None or abs(0.5 * (o.state0[2] + o.state0[3])) <= AT_REST_MPS:
                continue
            if self.priority.outranks(o.id, o.weight, weight) and distance_now(o, now, state) <= bar.guard_radius_m:
                return o.id
        return None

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
        keep, lower = [], []
        for o in neighbours:
            higher = (rule and self.priority.off_plan(o.id, o.committed, now)) \
                | self.priority.outranks(o.id, o.weight, weight)
            (keep if higher else lower).append(o)
        keep += list(obstacles)
        # and, opt-in, of where a robot it follows that outranks it (by weight or being off
        # its plan) would stop: room to brake behind it
        followed = [o for o in keep if bar.guard_higher and o.state0 is not None and follows(state, o.state0)]
        keep += [stopping(self.config, o, now) for o in lower + followed if o.state0 is not None
                 and distance_now(o, now, state) <= guard_radius(self.config, o, now, state)]
        now_dist = [distance_now(o, now, state) for o in keep]
        ranked = sorted((d, i) for i, d in enumerate(now_dist) if d <= bar.radius_m + 1e-9)
        return [keep[i] for _, i in ranked[: bar.max_obstacles]]

    def _input(self, now, state, reference, chosen, s_now, warm=None):
        cfg, n = self.config, self.config.horizon.matching_points
        times = now + cfg.horizon.step_s * np.arange(n + 1)
        warm_x, warm_u = warm or self._warm(now, state, times)
        data = empty_input(cfg, self.solver(len(chosen), cfg.solver.name).slots, self.sectors)
        data.q0 = state
        data.speed_cap = self.timing.speed_cap(now)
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
            data.planes = self.static.recovering(self.static.half_planes(warm_x[:, :2]), state[:2])
        for j, o in enumerate(chosen):
            self._fill_slot(data, j, o, times, state)
        data.path_scale = self._path_scale(data, warm_x)
        return data, warm_x, warm_u

    def _along_path(self, now, state, reference, chosen, s_now, weight, stands: LocalPlan) -> LocalPlan:
        """The NLP again, warm-started along the path (``standstill``), for a robot whose plan
        stands with nothing to wait for; its plan if it gets on, else ``stands``, with the time of
        both solves. A relaxed retry's plan counts only if it keeps every hard d0 after all: its
        other warm start gets robots going (random-16), but with d0 scaled to 0 it drove a robot
        standing 0.75 m behind one parked on its path into it as a solved plan (the creeping
        collisions of MovingAI's 1 m aisles)."""
        data, warm_x, warm_u = self._input(now, state, reference, chosen, s_now,
                                           warm=path_warm(self.config, state, reference, s_now))
        result, name, relaxed = self._solve(data, warm_x, warm_u, len(chosen))
        if relaxed and self._violation(data, result) > _TOL:
            result.success = False
        result.solve_time_s += stands.solve_time_s
        if result.success and result.solve_time_s <= self.config.horizon.solve_time_limit_s:
            plan = self._accept(now, state, data, chosen, result, name, weight)
            if gets_on(plan, reference, s_now):
                return plan
        return replace(stands, solve_time_s=result.solve_time_s)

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
        data.obs[j] = o.at(times)
        data.d0[j] = d0(self.config, o.radius_m)
        r = float(np.hypot(*(data.obs[j, 0] - state[:2])))
        data.b_prev[j] = r - data.d0[j]
        data.decay[j] = 1.0 if r < data.d0[j] else 1.0 - bar.gamma
        data.hard[j] = r < bar.hard_radius_m or (bar.hard_within_reach
                                                 and self._can_meet(data.obs[j], data.d0[j], times, state))
        data.omega[j] = 0.0 if data.hard[j] else bar.c0 / (bar.c1 * r + bar.c2)
        if bar.braking_room_steps and data.hard[j]:
            data.stop_xy[j], data.brakes[j], data.room0[j] = brake_now(self.config, data.obs[j], data.d0[j], state)

    def _can_meet(self, obs: np.ndarray, d0: float, times: np.ndarray, state: np.ndarray) -> bool:
        """True if the obstacle's predicted positions ``obs`` come within this robot's reach at full
        speed (plus d0) inside the horizon."""
        reach = d0 + self.config.limits.wheel_speed_mps * (times - times[0])
        return bool(np.any(np.hypot(obs[:, 0] - state[0], obs[:, 1] - state[1]) < reach))

    def _warm(self, now, state, times):
        """Previous solution (or a late answer, see ``overload``) at the new matching instants,
        or a coasting roll-out."""
        n = self.config.horizon.matching_points
        prev = self.timing.warm_from(self.previous)
        if prev is not None and prev.times[0] <= now <= prev.end_time:
            u = prev.controls[np.minimum(np.searchsorted(prev.times, times[:-1], "right") - 1, n - 1)]
        else:
            u = np.zeros((n, 2))
        x = np.vstack([state, np.asarray(self._rollout(state, u.T)).T])
        return x, u

    # ---- solving ------------------------------------------------------------------
    def _solve(self, data, warm_x, warm_u, count):
        """The NLP with each solver in turn; if every one fails, the relaxed NLP (see ``_relaxed``).

        Returns (result, solver name, relaxed?); a result that is not a success
        or comes after the time limit is not driven. A retry that would end past
        the limit, if it takes as long as the attempt before it (failed and
        converged relaxed solves take a median 40 and 30 iterations), is not
        started: over ROS, chains of 200-260 ms at a head-on encounter made both
        robots drive their stale plans meanwhile and the late answers were
        dropped (fleet_e2e); on two cores the retries' CPU is the others' too.
        """
        cfg = self.config
        factors = cfg.barrier.relaxed_d0_factors if np.any(data.hard[:count]) else ()
        # The fallback solver (uncompiled, ~10x slower) only where no relaxed NLP follows: before
        # them it took a failing step past the time limit, so the evasive plan came too late.
        names = [cfg.solver.name] + ([cfg.solver.fallback] if cfg.solver.fallback and not factors else [])
        nlps = [self.solver(count, name) for name in dict.fromkeys(names)]  # built before timing
        start, cpu = time.perf_counter(), 0.0
        # built only when the one before failed: most solves need none of them
        attempts = itertools.chain([(data, warm_x, warm_u, False)], self._relaxed_attempts(data, factors))
        result, used, relaxed = None, names[0], False
        for attempt, wx, wu, relaxed in attempts:
            began = time.perf_counter()
            for nlp in nlps[:1] if relaxed else nlps:
                result, used = nlp.solve(attempt, wx, wu), nlp.solver_name
                cpu += result.cpu_time_s
                if result.success and self._violation(attempt, result) <= _TOL:
                    break
                result.success = False
            now = time.perf_counter()
            elapsed, took = now - start, now - began
            if result.success or elapsed + took > cfg.horizon.solve_time_limit_s:
                break  # done, or the next attempt would come late
        result.solve_time_s, result.cpu_time_s = time.perf_counter() - start, cpu
        return result, used, relaxed and result.success

    def _relaxed_attempts(self, data: NlpInput, factors):
        """(input, warm x, warm u, True) of each relaxed NLP in turn, all sharing one warm start.

        Warm-started from braking shifted right (``_keep_right``), since the failed
        solve's iterate is no guide; the braking roll-out is made once, on the first.
        """
        warm = None
        for factor in factors:
            if warm is None:
                brake = braking_plan(0.0, data.q0, self.config)  # states and controls do not depend on the clock
                warm = (self._keep_right(brake.states), brake.controls)
            yield (self._relaxed(data, factor),) + warm + (True,)

    def _relaxed(self, data: NlpInput, factor: float) -> NlpInput:
        """The NLP's input with every hard d0 scaled by ``factor``.

        The NLP is infeasible when a higher-priority robot comes at this one
        faster than it can escape (or both are off their plans). Braking straight
        is then often what collides; the smaller d0 admits the plans that intrude
        by at most the difference, and the barrier still shapes them (a penalty
        would not: it lets two robots closing at 4 m/s pass through each other
        between matching points).
        """
        d0 = np.where(data.hard, data.d0 * factor, data.d0)
        b_prev = data.b_prev + data.d0 - d0
        decay = np.where(b_prev < 0, 1.0, np.where(data.hard, 1.0 - self.config.barrier.gamma, data.decay))
        return replace(data, d0=d0, b_prev=b_prev, decay=decay, path_scale=self.config.weights.path_yield)

    @staticmethod
    def _keep_right(states: np.ndarray) -> np.ndarray:
        """``states`` shifted progressively to the robot's right (up to 0.3 m), as a warm start.

        Met exactly head-on, the distance has no gradient sideways and the solver
        stays on the line; both robots stepping right (the traffic rule) part them.
        """
        out = states.copy()
        theta = float(states[0, 4])
        right = np.array([np.sin(theta), -np.cos(theta)])
        out[:, :2] += np.linspace(0.0, 0.3, len(states))[:, None] * right
        return out

    def _violation(self, data: NlpInput, result: NlpResult) -> float:
        """Largest violation [m] of a hard obstacle or map constraint by the solution."""
        p = result.states[:, :2]
        worst = 0.0
        hard = np.nonzero(data.hard)[0]
        if len(hard):
            rel = p[None] - data.obs[hard]
            gap = data.d0[hard, None] - segment_distance(rel[:, :-1], rel[:, 1:])
            # A robot that starts inside d0 is only asked to recover (CBF with B(-1) < 0).
            worst = max(worst, float(np.max(np.max(gap, axis=1) - np.maximum(0.0, -data.b_prev[hard]))))
        # batched matmuls: rounded as the 1-D dot products of the NLP's checks (a sum of products is not)
        planes, column = data.planes, p[1:, :, None]
        if planes.shape[1]:  # matching point k keeps the half-planes of sets k - 1 and k
            for rows in (planes[:-1], planes[1:]):
                worst = max(worst, float(np.max(rows[..., 2] - (rows[..., :2] @ column)[..., 0])))
        line = data.goal_line
        return max(worst, float(np.max((line[None, None, :2] @ column)[:, 0, 0] - line[2])))

    def _intrusion(self, plan: LocalPlan, data: NlpInput, count: int, skip=()) -> tuple:
        """(depth [cm], -first interval) of ``plan``'s worst intrusion into a chosen obstacle's d0
        or into the map's obstacles.

        Depth counts beyond where the robot is now (a robot already inside d0 or
        touching a wall is only held to not getting deeper); (0, 0) for a plan
        that keeps clear. As a sort key, smaller is better: shallower, then later
        (the other robot has longer to react). Without the map's share a robot
        braking straight on while evading a robot met head-on ran into a shelf.
        Slots in ``skip`` are not counted.
        """
        p, depth, first = plan.states[:, :2], 0.0, len(plan.times)
        gaps = []
        for j in range(count):
            if j in skip:
                continue
            rel = p - data.obs[j]
            gaps.append(min(data.d0[j], float(np.hypot(*rel[0]))) - segment_distance(rel[:-1], rel[1:]))
        if self.static is not None:
            walls = self.static.depth(p)
            gaps.append(walls[1:] - walls[0])
        for gap in gaps:
            if np.max(gap) > 1e-6:
                depth, first = max(depth, float(np.max(gap))), min(first, int(np.argmax(gap > 1e-6)))
        return (round(depth * 100.0), -first) if depth > 0 else (0, 0)

    def _followers(self, now, state, chosen) -> tuple:
        """Slots of the fleet robots behind this one that drive its way (``barrier.followers_brake``).

        Whatever their priority, such a robot can only keep its distance, and it
        sees this robot's braking a period later and brakes too. Charging braking
        with them made a robot squeezed in a convoy (the robot ahead braking, a
        higher one behind at d0) drive its tail into the one ahead (warehouse-32).
        """
        if not self.config.barrier.followers_brake:
            return ()
        return tuple(j for j, o in enumerate(chosen)
                     if o.state0 is not None and follows(state_on_plan(o, now), state))

    def _accept(self, now, state, data, chosen, result, name, weight, relaxed=False) -> LocalPlan:
        cfg = self.config
        late = result.solve_time_s > cfg.horizon.solve_time_limit_s
        extra = {"status": result.status, "cpu_s": result.cpu_time_s, "iterations": result.iterations}
        times = now + cfg.horizon.step_s * np.arange(cfg.horizon.matching_points + 1)
        if result.success and not late and not relaxed:
            return LocalPlan(times, result.states, result.controls, SOLVED, result.solve_time_s, name,
                             weight=weight, extra=extra)
        why = f"solve late ({result.solve_time_s * 1e3:.0f} ms)" if late else \
            "hard barriers infeasible, evading" if relaxed else f"solve failed ({name}: {result.status})"
        LOG.warning("%s: %s", self.robot_id, why)
        plan = self._least_intrusive(now, state, data, chosen, result if relaxed and not late else None,
                                     times, why)
        return LocalPlan(plan.times, plan.states, plan.controls, plan.status, result.solve_time_s,
                         name, plan.reason, weight=weight, extra=extra)

    def _least_intrusive(self, now, state, data, chosen, evasive, times, why) -> LocalPlan:
        """Of the previous plan's tail, the relaxed solution and braking, the one that intrudes least.

        The stale tail was solved against where the obstacles were then, and they
        have moved since (a higher robot met head-on), so driving it on blindly is
        what collides; ties keep the tail (what the neighbours were told), then
        the evasive plan. With ``off_plan_outranks`` off, the paper's Algorithm 1
        is kept: the tail whenever there is one, else braking. Braking is not
        charged with robots that follow this one (``_followers``).
        """
        candidates = []
        if self.last_solved is not None:
            candidates.append(fallback_plan(self.last_solved, now, state, self.config, why))
        if not self.config.barrier.off_plan_outranks:
            return candidates[0] if candidates else braking_plan(now, state, self.config, why)
        if evasive is not None:
            candidates.append(LocalPlan(times, evasive.states, evasive.controls, EVADING, reason=why))
        candidates.append(braking_plan(now, state, self.config, why))
        count, followers = len(chosen), self._followers(now, state, chosen)
        scores = [self._intrusion(c, data, count, followers if c.status == BRAKING else ())
                  for c in candidates]
        best = min(range(len(candidates)), key=lambda i: scores[i])  # ties go to the earlier candidate
        if best and candidates[0].status == FALLBACK:
            why += f"; the tail would intrude {scores[0][0]} cm, {candidates[best].status} instead"
            return replace(candidates[best], reason=why)
        return candidates[best]
