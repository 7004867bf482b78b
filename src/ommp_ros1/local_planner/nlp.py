"""The local NLP (paper Section IV, Eq. a-f), built once in CasADi and reused.

Decision variables, stage by stage (the order fatrop needs):
``X_0, U_0, X_1, U_1, ..., X_N`` with ``X = [x, y, v_r, v_l, theta]`` and
``U = [a_r, a_l]``; ``X_{k+1}`` inside stage k's constraints is ``F(X_k, U_k)``,
so every constraint is written on one stage's (X_k, U_k).

Constraints of stage k, in this order:
  1. dynamics gap ``X_{k+1} - F(X_k, U_k) = 0`` (RK4 multiple shooting, Eq. b);
  2. stage 0 only: initial state ``X_0 = [q0, p0]`` (Eq. c);
  3. for each obstacle slot j, the oblique-cylinder CBF (Eq. f)
     ``Bmin_j(k) - (1 - gamma) B_j(k) >= 0``: ``B_j(k)`` is the margin (distance
     - d0) at matching point k (a parameter at k = 0, the current distance),
     ``Bmin_j(k)`` the smallest margin over [t_k, t_{k+1}], the distance to the
     relative-motion segment. Since ``B_j(k+1) >= Bmin_j(k)``, this implies the
     paper's ``B(k+1) - B(k) + gamma B(k) >= 0`` at the matching points and
     keeps the margin >= 0 *between* them as well (Fig. 2c). Slots that are
     soft, absent or beyond R_l get a lower bound of -inf;
  4. k >= 1: static half-planes ``n . p_k >= b`` from the map (sets k-1 and k,
     so the chord p_{k-1} -> p_k stays in the half-planes of its end points),
     then the goal line ``t . p_k <= b`` (no overshoot past the path's end);
  5. 1 <= k <= ``barrier.braking_room_steps``: for each slot (bound where it
     is hard and drives away or ends at rest), braking straight from X_k stops
     d0 short of where the slot would stop braking now (``LocalNlp._braking_room``);
  6. stage N only, with ``barrier.terminal_stop``: for each slot (hard ones
     bound), braking room at the horizon's end (see ``LocalNlp._stoppable``).
Bounds (Eq. d, e): |a| <= a_lim, |v_r|, |v_l| <= v_lim.

Cost (Eq. a): time (minus the progress along the path at every stage, so
getting on sooner costs less; near the path's end the distance to it), soft
terminal position (and terminal speed
when the goal is the path's end), lateral error to
the reference path (high weight: slow down rather than leave the path), control
effort, and the penalty Omega_j * max(0, d0_j + extra - distance)^2 at the
matching points for neighbours between R_l and R.

Use :class:`LocalNlp`: fill an :class:`NlpInput`, call ``solve`` with a warm start.
"""
from __future__ import annotations

import hashlib
import json
import logging
import math
import threading
import time
import weakref
from dataclasses import dataclass
from typing import Dict, Optional

import casadi as ca
import numpy as np

from .config import LocalPlannerConfig
from .cylinders import segment_distance_sx
from .model import NU, NX, discrete_dynamics
from .nlp_params import NlpParams
from .solvers import OPT_FLAG, make_solver, solver_options

LOG = logging.getLogger(__name__)
NXA = NX  # the decision state per stage (the model state; time is implicit)
_FAR = 1.0e3  # distance of padding obstacles [m]
# Lower bound of a soft slot's CBF rows: never active (margins are > -_FAR), but finite. With
# both bounds infinite, CasADi's fatrop interface skips the rows and leaves their multipliers
# at the values of an earlier solve, which enter the Hessian: a solve then depended on the
# robot's earlier ones and sometimes took 10-100x the iterations (measured on warehouse-16).
_SOFT_LB = -_FAR
SMOOTH_MPS = 0.01  # smoothing of the faster wheel's speed in the braking_room rows [m/s]
_FEAS_TOL = 1e-5  # accepted constraint violation of a solution (m, m/s, rad)


@dataclass
class NlpInput:
    """Numeric parameters of one solve (shapes with N matching points, K slots, S sectors).

    Attributes:
        q0: (5,) initial state.
        goal: (2,) local goal [m].
        stop: 1.0 if the local goal is the path's end (the robot should come to rest), else 0.
        goal_line: (3,) (tx, ty, b): matching points keep t . p <= b (the goal line
            across the path's end when stopping; (0, 0, 1) = inactive).
        path_scale: factor on the path weight (lowered while yielding sideways).
        ref: (N, 2) reference points for matching points 1..N [m].
        normal: (N, 2) unit normals of the reference path there.
        obs: (K, N+1, 2) obstacle positions at the matching instants [m].
        d0: (K,) safety distance per slot [m].
        omega: (K,) soft penalty weight per slot (0 for hard or absent slots).
        hard: (K,) bool, the CBF is a hard constraint for this slot.
        b_prev: (K,) B(-1) = current distance - d0 per slot [m].
        decay: (K,) 1 - gamma; 1 for a slot already inside d0 (then the distance
            must only not shrink, which a robot at rest can always keep).
        planes: (N+1, S, 3) static half-planes (nx, ny, b) around each matching point.
        brakes: (K,) bool, the ``braking_room`` rows bind for this slot (hard, and
            driving away from the robot or ending at rest).
        stop_xy: (K, 2) where each slot would come to rest if it braked now [m].
        room0: (K,) <= 0, how far the robot's braking from q0 already reaches
            into such a slot's d0 (its rows ask only for no worse).
        speed_cap: |wheel speed| bound [m/s] below the limit (overload), reached from
            q0's speeds at the acceleration limit; inf = none. A bound, not a parameter.
    """

    q0: np.ndarray
    goal: np.ndarray
    stop: float
    goal_line: np.ndarray
    path_scale: float
    ref: np.ndarray
    normal: np.ndarray
    obs: np.ndarray
    d0: np.ndarray
    omega: np.ndarray
    hard: np.ndarray
    b_prev: np.ndarray
    decay: np.ndarray
    planes: np.ndarray
    brakes: np.ndarray
    stop_xy: np.ndarray
    room0: np.ndarray
    speed_cap: float = math.inf


@dataclass
class NlpResult:
    """Outcome of one solve: states (N+1, 5), controls (N, 2), success, status, wall and CPU time [s]."""

    states: np.ndarray
    controls: np.ndarray
    success: bool
    status: str
    solve_time_s: float
    iterations: int
    cpu_time_s: float = 0.0  # this thread's CPU time: what the solve costs, whatever else runs


def empty_input(config: LocalPlannerConfig, slots: int, sectors: int) -> NlpInput:
    """An input with every obstacle slot padded far away and no static half-plane."""
    n, s = config.horizon.matching_points, sectors
    planes = np.zeros((n + 1, s, 3))
    planes[..., 2] = -1.0  # 0 >= -1: always satisfied
    return NlpInput(
        q0=np.zeros(NX), goal=np.zeros(2), stop=0.0, goal_line=np.array([0.0, 0.0, 1.0]), path_scale=1.0, ref=np.zeros((n, 2)), normal=np.tile([0.0, 1.0], (n, 1)),
        obs=np.full((slots, n + 1, 2), _FAR), d0=np.ones(slots), omega=np.zeros(slots),
        hard=np.zeros(slots, dtype=bool), b_prev=np.full(slots, _FAR),
        decay=np.full(slots, 1.0 - config.barrier.gamma), planes=planes,
        brakes=np.zeros(slots, dtype=bool), stop_xy=np.full((slots, 2), _FAR), room0=np.zeros(slots))


class LocalNlp:
    """One CasADi NLP for (config, K slots) and its solver; reuse it for every solve.

    Objects of the same (config, slots, solver, sectors) in one process share the
    built NLP and solver (see ``_Built``): the second robot's costs nothing to set up;
    a solver and its fallback share the symbolic problem (``_Problem``).

    Args:
        config: the local planner configuration.
        slots: number of obstacle slots K (absent obstacles are padded far away).
        solver: "fatrop" or "ipopt".
        sectors: static half-planes per matching point (0 without a map).
    """

    def __init__(self, config: LocalPlannerConfig, slots: int, solver: str, sectors: int) -> None:
        self.config, self.slots, self.solver_name, self.sectors = config, slots, solver, sectors
        self.n = config.horizon.matching_points
        key = (config, slots, solver, sectors)
        with _SHARED_LOCK:
            built = _SHARED.get(key)
            if built is None:
                self._build()
                built = _Built(self)
                _SHARED[key] = built
        self._built = built  # keeps the shared parts alive as long as this object lives
        built.attach(self)
        # Ipopt's multipliers of this object's last solve: per object (one robot's planner),
        # never shared, so a robot's solve does not depend on what other robots solved.
        self._lam: Optional[Dict[str, ca.DM]] = None

    # ---- construction -------------------------------------------------------------
    def _build(self) -> None:
        # Called under _SHARED_LOCK. The fatrop NLP and its Ipopt fallback are one problem:
        # formulated twice, it took a third of a planner's 1.4 s CPU start-up.
        key = (self.config, self.slots, self.sectors)
        problem = _PROBLEMS.get(key)
        if problem is None:
            problem = self._formulate()
            _PROBLEMS[key] = problem
        self._problem = problem
        self.params, self.equality, self._rows = problem.params, problem.equality, problem.rows
        self._constraints = problem.constraints
        self.solver = make_solver(self.solver_name, problem.nlp, problem.equality, self.config,
                                  self._cache_key(problem.serialized))
        self._bounds(problem.equality)

    def _formulate(self) -> "_Problem":
        cfg, n, k_slots, s_sec = self.config, self.n, self.slots, self.sectors
        F = discrete_dynamics(cfg.model, cfg.horizon.step_s)
        P = NlpParams(n, k_slots, s_sec)
        xs = [ca.SX.sym(f"X{k}", NXA) for k in range(n + 1)]
        us = [ca.SX.sym(f"U{k}", NU) for k in range(n)]
        w, g, eq, cost = [], [], [], 0
        rows = {"cbf": [], "room": [], "stop": []}  # row indices per kind, to switch slots hard/soft

        def add(expr: ca.SX, equality: bool, kind: str = "") -> None:
            if kind:
                rows[kind].append(np.arange(len(eq), len(eq) + expr.shape[0]))
            g.append(expr)
            eq.extend([equality] * expr.shape[0])

        room = cfg.barrier.braking_room_steps if k_slots else 0
        for k in range(n):
            w += [xs[k], us[k]]
            nxt = F(xs[k][:NX], us[k])
            add(xs[k + 1] - nxt, True)
            if k == 0:
                add(xs[0] - P.q0, True)
            if k_slots:
                dist = self._distances(P, k, xs[k][:2], nxt[:2])
                here = self._point_distances(P, k, xs[k][:2]) if k >= 1 else None
                prev = P.b_prev if k == 0 else here - P.d0
                add(dist - P.d0 - P.decay * prev, False, "cbf")
                if k >= 1:  # Omega on the matching points: a soft shaping term, the hard CBF covers the rest
                    soft = ca.fmax(P.d0 + cfg.barrier.soft_extra_m - here, 0.0)
                    cost += ca.dot(P.omega, soft * soft)
            if k >= 1:
                add(self._planes(P, k, xs[k][:2]), False)
                if k <= room:
                    add(self._braking_room(P, xs[k]), False, "room")
                cost += self._tracking(P, k, xs[k][:2])
            cost += cfg.weights.effort * ca.dot(us[k], us[k])
        w.append(xs[n])
        add(self._planes(P, n, xs[n][:2]), False)
        if room >= n:
            add(self._braking_room(P, xs[n]), False, "room")
        if k_slots and cfg.barrier.terminal_stop:
            add(self._stoppable(P, xs[n]), False, "stop")
        pn = xs[n][:2] - P.goal
        cost += self._tracking(P, n, xs[n][:2]) + cfg.weights.terminal * ca.dot(pn, pn)
        cost += cfg.weights.stop * P.stop * ca.dot(xs[n][2:4], xs[n][2:4])
        nlp = {"x": ca.vertcat(*w), "p": P.vector, "f": cost, "g": ca.vertcat(*g)}
        return _Problem(
            nlp=nlp, params=P, equality=eq,
            # (stages, K) each; (0, K) where the kind is off
            rows={kind: np.array(r, dtype=int).reshape(len(r), k_slots) for kind, r in rows.items()},
            constraints=ca.Function("g", [nlp["x"], nlp["p"]], [nlp["g"]]),
            serialized=ca.Function("nlp", [nlp["x"], nlp["p"]], [nlp["f"], nlp["g"]]).serialize())

    def _distances(self, P: "NlpParams", k: int, p_a: ca.SX, p_b: ca.SX) -> ca.SX:
        """Segment distances (K,) of interval [k, k+1] to every slot."""
        return ca.vertcat(*[segment_distance_sx(p_a - P.obs(j, k), p_b - P.obs(j, k + 1))
                            for j in range(self.slots)])

    def _stoppable(self, P: "NlpParams", x: ca.SX) -> ca.SX:
        """Margins (K,) >= 0 when, from the last state ``x``, braking along the line to each
        slot's last position stops short of d0, counting the braking distance the slot has
        from its last predicted speed away from the robot (the two brake alike).

        A robot already inside d0 (B(-1) < 0) is held only to not getting deeper, like
        the CBF's recovery. Followers at equal speed keep d0, a robot closing on a slower
        one keeps the difference of their braking distances as well.
        """
        n, h = self.n, self.config.horizon.step_s
        brake = 2.0 * self.config.limits.wheel_accel_mps2
        v = 0.5 * (x[2] + x[3])
        mine = v * ca.vertcat(ca.cos(x[4]), ca.sin(x[4]))
        rows = []
        for j in range(self.slots):
            rel = P.obs(j, n) - x[:2]
            dist = ca.sqrt(ca.sumsqr(rel) + 1e-12)
            towards = ca.fmax(ca.dot(mine, rel) / dist, 0.0)
            away = ca.fmax(ca.dot(P.obs(j, n) - P.obs(j, n - 1), rel) / (h * dist), 0.0)
            rows.append(dist - P.d0[j] - (towards * towards - away * away) / brake - ca.fmin(P.b_prev[j], 0.0))
        return ca.vertcat(*rows)

    def _braking_room(self, P: "NlpParams", x: ca.SX) -> ca.SX:
        """Margins (K,) >= 0 when braking straight from ``x`` at the acceleration limit stops
        d0 short of each slot's ``stop_xy``, less ``room0`` (<= 0).

        ``stop_xy`` is where the slot would come to rest if it braked now; the rows bind
        for moving hard slots that drive away from this robot or end at rest (a robot
        ahead, a lower robot braking under the guard, a robot braking off its plan; see
        ``guard.brake_now``): if that one brakes now, this robot learns of it a
        period later and can still stop clear (README "Fleet safety" rule 11). Braking at the limit keeps the end of the braking segment in place, so
        a robot whose braking already reaches into d0 (``room0`` < 0) can keep the row.
        """
        v, half = 0.5 * (x[2] + x[3]), 0.5 * (x[2] - x[3])
        # the faster wheel's speed, smoothed: max(|v_r|, |v_l|) has a kink at v_r = v_l,
        # where a robot driving straight sits, and the solvers stalled on it
        faster = ca.fabs(v) + ca.sqrt(half * half + SMOOTH_MPS ** 2) - SMOOTH_MPS
        reach = v * faster / (2.0 * self.config.limits.wheel_accel_mps2)
        end = x[:2] + reach * ca.vertcat(ca.cos(x[4]), ca.sin(x[4]))
        return ca.vertcat(*[segment_distance_sx(x[:2] - P.stop_xy(j), end - P.stop_xy(j)) - P.d0[j] - P.room0[j]
                            for j in range(self.slots)])

    def _point_distances(self, P: "NlpParams", k: int, p: ca.SX) -> ca.SX:
        """Distances (K,) from matching point k to every slot's position at that instant."""
        return ca.vertcat(*[ca.sqrt(ca.sumsqr(p - P.obs(j, k)) + 1e-12) for j in range(self.slots)])

    def _planes(self, P: "NlpParams", k: int, p: ca.SX) -> ca.SX:
        """Static half-planes (sets k-1 and k), then the goal line, all >= 0."""
        rows = [P.plane(kk, i) for kk in (k - 1, k) for i in range(self.sectors)]
        line = P.goal_line[2] - P.goal_line[0] * p[0] - P.goal_line[1] * p[1]
        return ca.vertcat(*[r[0] * p[0] + r[1] * p[1] - r[2] for r in rows], line)

    def _tracking(self, P: "NlpParams", k: int, p: ca.SX) -> ca.SX:
        """Time as progress along the path's tangent, and the lateral path error.

        Progress is measured along the reference tangent (not as distance to a
        goal far ahead, which would pull the robot across the inside of curves);
        once the goal is the path's end (``stop``), time is the smoothed
        distance to it, which has its minimum there.
        """
        wts = self.config.weights
        rel = p - P.ref(k)
        normal = P.normal(k)
        tangent = ca.vertcat(normal[1], -normal[0])
        lat = ca.dot(normal, rel)
        dg = p - P.goal
        to_goal = ca.sqrt(ca.dot(dg, dg) + 1e-4)
        time_cost = (1.0 - P.stop) * -ca.dot(tangent, rel) + P.stop * to_goal
        return wts.time * time_cost + wts.path * P.path_scale * lat * lat

    def _bounds(self, eq: list) -> None:
        lim = self.config.limits
        vmin = -lim.wheel_speed_mps if lim.allow_reverse else 0.0
        xl = [-ca.inf, -ca.inf, vmin, vmin, -ca.inf]
        xu = [ca.inf, ca.inf, lim.wheel_speed_mps, lim.wheel_speed_mps, ca.inf]
        ul, uu = [-lim.wheel_accel_mps2] * NU, [lim.wheel_accel_mps2] * NU
        self.lbx = np.array((xl + ul) * self.n + xl)
        self.ubx = np.array((xu + uu) * self.n + xu)
        # X_0 is fixed by the initial-state equality; a bound on it as well leaves an
        # interior-point method no interior when the robot is at its speed limit.
        self.lbx[:NXA], self.ubx[:NXA] = -np.inf, np.inf
        self.lbg0 = np.zeros(len(eq))
        self.ubg0 = np.where(eq, 0.0, np.inf)

    def _cache_key(self, problem: str) -> str:
        """Hash of everything the generated code depends on: the serialized problem itself
        (every parameter of the formulation is in it, so a changed formulation never loads
        stale code), the solver options and versions. Settings the code does not depend
        on (trigger, priority rules, time limits) share one library."""
        blob = json.dumps([self.solver_name, ca.__version__, OPT_FLAG,
                           solver_options(self.solver_name, self.equality, self.config)],
                          sort_keys=True, default=str)
        return hashlib.sha1((blob + problem).encode()).hexdigest()[:16]

    # ---- solving -------------------------------------------------------------------
    def solve(self, data: NlpInput, warm_states: np.ndarray, warm_controls: np.ndarray) -> NlpResult:
        """Solve once; ``warm_states`` (N+1, 5) and ``warm_controls`` (N, 2) start the solver.

        Never raises for a failed solve: the result says ``success=False``.
        """
        x0 = self._pack(warm_states, warm_controls)
        lbg = self.lbg0.copy()
        if self.slots:
            soft = ~np.asarray(data.hard, dtype=bool)
            lbg[self._rows["cbf"][:, soft]] = _SOFT_LB
            lbg[self._rows["stop"][:, soft]] = _SOFT_LB
            lbg[self._rows["room"][:, soft | ~np.asarray(data.brakes, dtype=bool)]] = _SOFT_LB
        lbx, ubx = self._speed_bounds(data)
        args = dict(x0=x0, p=self.params.pack(data), lbx=lbx, ubx=ubx, lbg=lbg, ubg=self.ubg0)
        if self.solver_name == "ipopt" and self._lam is not None:
            args.update(self._lam)
        start, cpu = time.perf_counter(), time.thread_time()
        with self._built.lock:  # the solver and its stats() are shared by every LocalNlp of this key
            try:
                sol = self.solver(**args)
            except RuntimeError as err:  # CasADi raises on evaluation errors (NaN)
                LOG.debug("solver %s raised: %s", self.solver_name, err)
                return NlpResult(warm_states, warm_controls, False, f"error: {err}",
                                 time.perf_counter() - start, 0, time.thread_time() - cpu)
            stats = self.solver.stats()
        elapsed, cpu = time.perf_counter() - start, time.thread_time() - cpu
        w = np.asarray(sol["x"]).ravel()
        # fatrop reports 1 when it stops at its acceptable tolerance; such a point is
        # used only if every constraint holds, which is checked here for all solvers.
        status = str(stats.get("return_status", ""))
        converged = bool(stats.get("success", False)) or (self.solver_name == "fatrop" and status == "1")
        # The solver's own g at its answer (CasADi evaluates it there): no second evaluation.
        ok = converged and self.violation(w, args["p"], lbg, np.asarray(sol["g"]).ravel()) <= _FEAS_TOL
        if ok and self.solver_name == "ipopt":
            self._lam = {"lam_x0": sol["lam_x"], "lam_g0": sol["lam_g"]}
        states, controls = self._unpack(w)
        return NlpResult(states, controls, ok, status, elapsed, int(stats.get("iter_count", 0)), cpu)

    def violation(self, w: np.ndarray, p: np.ndarray, lbg: np.ndarray, g: Optional[np.ndarray] = None) -> float:
        """Largest violation of any constraint (dynamics gaps in state units, inequalities, bounds).

        ``g``: the constraint values at ``w`` if known (evaluated here otherwise).
        """
        if g is None:
            g = np.asarray(self._constraints(w, p)).ravel()
        worst = max(float(np.max(lbg - g, initial=0.0)), float(np.max(g - self.ubg0, initial=0.0)))
        return max(worst, float(np.max(self.lbx - w, initial=0.0)), float(np.max(w - self.ubx, initial=0.0)))

    def _speed_bounds(self, data: NlpInput):
        """(lbx, ubx) with the wheel speeds of X_1..X_N within ``data.speed_cap``, or above it
        only as far as braking at the acceleration limit from q0 must (so it stays feasible)."""
        if not math.isfinite(data.speed_cap):
            return self.lbx, self.ubx
        lim, h = self.config.limits, self.config.horizon.step_s
        v0 = float(np.max(np.abs(data.q0[2:4])))
        k = np.arange(1, self.n + 1)
        cap = np.minimum(np.maximum(data.speed_cap, v0 - lim.wheel_accel_mps2 * h * k), lim.wheel_speed_mps)
        rows = (k * (NXA + NU))[:, None] + np.array([2, 3])  # v_r, v_l of X_k
        lbx, ubx = self.lbx.copy(), self.ubx.copy()
        ubx[rows] = cap[:, None]
        lbx[rows] = -cap[:, None] if lim.allow_reverse else 0.0
        return lbx, ubx

    def _pack(self, states: np.ndarray, controls: np.ndarray) -> np.ndarray:
        parts = [np.concatenate([states[k], controls[k]]) for k in range(self.n)] + [states[self.n]]
        return np.concatenate(parts)

    def _unpack(self, w: np.ndarray):
        stride = NXA + NU
        body = w[: self.n * stride].reshape(self.n, stride)
        states = np.vstack([body[:, :NX], w[self.n * stride: self.n * stride + NX]])
        return states, body[:, NXA:]


class _Built:
    """The parts of a :class:`LocalNlp` that depend only on (config, slots, solver, sectors).

    Every LocalNlp of the same key in a process shares one (a fleet of simulated
    robots sets up as fast as one robot). The solvers keep nothing between solves
    that changes an answer (tested; see ``_SOFT_LB`` for the one thing fatrop
    kept); a LocalNlp's own state (Ipopt's multipliers) stays in it.
    """

    _NAMES = ("_problem", "params", "equality", "_constraints", "solver", "lbx", "ubx", "lbg0", "ubg0", "_rows")

    def __init__(self, nlp: "LocalNlp") -> None:
        self.parts = {name: getattr(nlp, name) for name in self._NAMES}
        self.lock = threading.Lock()

    def attach(self, nlp: "LocalNlp") -> None:
        for name, value in self.parts.items():
            setattr(nlp, name, value)


# Built NLPs by key, alive while some LocalNlp uses them (weak: a test that builds many
# configurations does not keep every solver in memory).
_SHARED: "weakref.WeakValueDictionary[tuple, _Built]" = weakref.WeakValueDictionary()
_SHARED_LOCK = threading.Lock()


@dataclass(eq=False)
class _Problem:
    """The symbolic NLP of one (config, slots, sectors), whichever solver solves it."""

    nlp: dict
    params: "NlpParams"
    equality: list
    rows: Dict[str, np.ndarray]
    constraints: ca.Function
    serialized: str  # what the compiled code's cache key hashes


# Formulated problems by key, alive while a built NLP uses them (see LocalNlp._build).
_PROBLEMS: "weakref.WeakValueDictionary[tuple, _Problem]" = weakref.WeakValueDictionary()
