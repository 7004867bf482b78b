"""Algorithm 1 timing: plans in at 20 Hz, wheel commands out at 200 Hz, fallback and braking.

* :func:`fallback_plan` continues along the rest of the previous solution and,
  when that runs out, brakes to a stop within the limits; the planner returns
  it when a solve fails or is late, so the trajectory other robots see is what
  this robot will really do.
* :func:`braking_plan` is a controlled stop from the current wheel speeds.
* :func:`solve_state` is the state a plan starts from on a real base:
  odometry moved on by its age, with the wheel speeds being commanded.
* :class:`WheelCommandSource` gives (v_right, v_left) at any time t from the
  current plan (wheel speeds are linear between matching points, so this is
  exact), brakes on its own past the plan's end, and clamps every command to
  the speed limit and to the acceleration limit with respect to the previous
  command (the diff_drive_controller ``SpeedLimiter`` safety net). On a wall
  clock (``realtime``, the node) it also watches for an overdue plan (below).

**Overdue plans** (beyond the paper, with ``overload``): over ROS on a busy
machine a solve can take a second of wall time, and a robot went on driving
its last plan at 2 m/s meanwhile, into shelf corners. When the plan followed
is older than one solve period plus ``overload.stall_s``, the source slows the
robot *along that plan's path* to ``overload.speed_mps``: it follows the plan
on its own clock tau, which runs at k times real time, and commands k times the
plan's speeds at tau (a differential drive whose wheel speeds are scaled
together keeps its turning radius, so the path is the same), with k coming
down at the acceleration limit. Where the plan reverses, k comes down to 0: the
robot brakes on its path rather than back along a stale plan, blind to whoever
moved behind it (an 8-robot demo on 2 cores had robots backing into each other
so). After ``overload.blind_s`` (1.5 s) of this, k comes down to 0 too: the rest of a
1.5 s plan at 2 m/s is 2.7 m, 5.4 s at 0.5 m/s, planned before a neighbour
could turn towards the robot (two robots met head-on so in an 8-robot demo,
0.51 m deep). A fallback arriving meanwhile (the previous
plan's rest) does not restart the plan's clock; a solved plan or a stop does.
:meth:`WheelCommandSource.overdue_plan` is what the robot will do meanwhile,
to publish to its neighbours.

Braking scales both wheels by the same factor, so the robot keeps its turning
radius while the faster wheel decelerates at ``a_lim``.
"""
from __future__ import annotations

import math
from typing import Optional, Tuple

import numpy as np

from .config import LocalPlannerConfig
from .model import simulate
from .plan import BRAKING, FALLBACK, OVERDUE, LocalPlan

_SUBSTEPS = 10  # arc integration steps per matching interval
_WARP_STEP_S = 0.01  # the overdue plan's clock is advanced in steps no longer than this [s] ...
_FORECAST_STEP_S = 0.025  # ... and in the forecast of it, four per matching interval


def brake_speeds(v0: np.ndarray, elapsed_s: np.ndarray, accel_mps2: float) -> np.ndarray:
    """Wheel speeds (len(elapsed), 2) while braking from ``v0`` (2,) for ``elapsed_s`` [s] (:func:`_braked`)."""
    v0 = (float(v0[0]), float(v0[1]))
    return np.array([_braked(v0, 1.0, float(e), accel_mps2) for e in np.ravel(elapsed_s)]).reshape(-1, 2)


def _clamp(v: float, low: float, high: float) -> float:
    return low if v < low else high if v > high else v


def _braked(v0: Tuple[float, float], k: float, elapsed_s: float, accel_mps2: float) -> Tuple[float, float]:
    """Wheel speeds ``elapsed_s`` [s] into braking from k times ``v0``: both scaled by one factor, so
    the turning radius is kept while the faster wheel slows at ``accel_mps2``. Plain floats: the
    200 Hz command path calls it once per command."""
    v_r, v_l = k * v0[0], k * v0[1]
    vmax = max(abs(v_r), abs(v_l))
    if vmax <= 0.0:
        return 0.0, 0.0
    scale = _clamp(1.0 - elapsed_s * accel_mps2 / vmax, 0.0, 1.0)
    return scale * v_r, scale * v_l


def plan_from_speeds(times: np.ndarray, state: np.ndarray, speeds: np.ndarray,
                     config: LocalPlannerConfig, status: str, reason: str = "") -> LocalPlan:
    """A plan whose wheel speeds are ``speeds`` (N+1, 2) at ``times``, starting at ``state``.

    Each interval is integrated in ``_SUBSTEPS`` exact arcs at the mid-step wheel
    speeds (the arithmetic of ``model.simulate``, vectorised: every fallback and
    braking plan goes through here, and the scalar loop was a fifth of a
    simulated fleet's planner time).
    """
    times, speeds = np.asarray(times, dtype=float), np.asarray(speeds, dtype=float)
    frac = (np.arange(_SUBSTEPS) + 0.5) / _SUBSTEPS
    mid = speeds[:-1, None, :] + (speeds[1:] - speeds[:-1])[:, None, :] * frac[None, :, None]
    h = np.repeat(np.diff(times) / _SUBSTEPS, _SUBSTEPS)
    v = 0.5 * (mid[..., 0] + mid[..., 1]).ravel()
    w = ((mid[..., 0] - mid[..., 1]) / config.model.axle_track_m).ravel()
    th = np.cumsum(np.concatenate([[float(state[4])], w * h]))
    straight = np.abs(w) < 1e-9
    with np.errstate(divide="ignore", invalid="ignore"):
        r = v / w
        dx = np.where(straight, v * h * np.cos(th[:-1]), r * (np.sin(th[1:]) - np.sin(th[:-1])))
        dy = np.where(straight, v * h * np.sin(th[:-1]), -r * (np.cos(th[1:]) - np.cos(th[:-1])))
    states = np.empty((len(times), 5))
    states[:, 0] = np.cumsum(np.concatenate([[float(state[0])], dx]))[::_SUBSTEPS]
    states[:, 1] = np.cumsum(np.concatenate([[float(state[1])], dy]))[::_SUBSTEPS]
    states[:, 4] = th[::_SUBSTEPS]
    states[:, 2:4] = speeds
    controls = np.diff(speeds, axis=0) / np.diff(times)[:, None]
    return LocalPlan(times, states, controls, status, reason=reason)


def _knots(now: float, config: LocalPlannerConfig) -> np.ndarray:
    h = config.horizon
    return now + h.step_s * np.arange(h.matching_points + 1)


def braking_plan(now: float, state: np.ndarray, config: LocalPlannerConfig,
                 reason: str = "") -> LocalPlan:
    """A controlled stop from ``state``'s wheel speeds, over the horizon's matching instants."""
    times = _knots(now, config)
    speeds = brake_speeds(np.asarray(state[2:4]), times - now, config.limits.wheel_accel_mps2)
    return plan_from_speeds(times, state, speeds, config, BRAKING, reason)


def fallback_plan(previous: LocalPlan, now: float, state: np.ndarray, config: LocalPlannerConfig,
                  reason: str) -> LocalPlan:
    """The previous plan from ``now`` on, then braking when it ends (Algorithm 1's T_old)."""
    times = _knots(now, config)
    inside = times <= previous.end_time
    speeds = np.array([previous.wheel_speeds(t) for t in times])
    v_end = np.array(previous.wheel_speeds(previous.end_time))
    speeds[~inside] = brake_speeds(v_end, times[~inside] - previous.end_time,
                                   config.limits.wheel_accel_mps2)
    return plan_from_speeds(times, state, speeds, config, FALLBACK, reason)


def solve_state(measured: np.ndarray, age_s: float, command: Optional[np.ndarray],
                config: LocalPlannerConfig, max_gap_mps: float = 0.3, max_age_s: float = 0.2) -> np.ndarray:
    """The state [x, y, v_r, v_l, theta] a solve should start from, given odometry ``age_s`` [s] old.

    Measured wheel speeds lag the commands (the base's feedback frames, the
    driver's odometry rate): starting every plan from them undoes part of each
    period's acceleration, and over ROS a robot braking for its goal lost 90 %
    of its deceleration and overshot by 1 m. The plan starts from the speeds
    being commanded while they are within ``max_gap_mps`` of the measured ones
    (a base that does not follow is planned from what it does), at the pose
    the robot reaches after ``age_s`` (clamped to ``[0, max_age_s]``) at the
    measured speeds.
    """
    q = np.array(measured, dtype=float)
    age = min(max(float(age_s), 0.0), max_age_s)
    if age > 0.0:
        q = simulate(q, q[2], q[3], age, config.model)
    if command is not None and float(np.max(np.abs(np.asarray(command) - q[2:4]))) <= max_gap_mps:
        q[2:4] = command
    return q


class WheelCommandSource:
    """Wheel commands at any time from the current plan (see module doc).

    Args:
        config: limits and rates.
        realtime: plans come from solves on a wall clock (the node), so one can be
            overdue; the simulator's lockstep plans never are.
    """

    def __init__(self, config: LocalPlannerConfig, realtime: bool = False) -> None:
        self.config = config
        self.plan: Optional[LocalPlan] = None
        self._last: Optional[Tuple[float, float, float]] = None  # (t, v_r, v_l)
        ov = config.overload
        self._overdue_s = 1.0 / config.horizon.solve_hz + ov.stall_s if realtime and ov.speed_mps > 0 else math.inf
        # (plan, t, tau, k, blind time left [s]) while that plan is overdue: one tuple, replaced
        # whole, since set_plan runs in the solve thread and command in the command thread
        self._warp: Optional[tuple] = None
        self._received: Optional[Tuple[LocalPlan, float]] = None  # the plan and when it came [s]

    def set_plan(self, plan: LocalPlan, at: Optional[float] = None) -> None:
        """Follow ``plan`` from now on, ``at`` [s] (default: its start); a fallback while the
        plan is overdue leaves the robot slowing along that plan (module doc)."""
        warp = self._warp
        if plan.status == FALLBACK and warp is not None and warp[0] is self.plan:
            return
        self._received = (plan, float(plan.times[0]) if at is None else float(at))
        self.plan = plan

    def current(self) -> Optional[np.ndarray]:
        """(v_right, v_left) [m/s] of the command given last, or None before the first."""
        return None if self._last is None else np.array(self._last[1:])

    def stop(self, now: float, reason: str) -> None:
        """Brake to a stop from the last command (stale inputs, shutdown)."""
        v = np.array(self._last[1:]) if self._last else np.zeros(2)
        state = np.zeros(5)
        if self.plan is not None:
            state[:2] = self.plan.positions(np.array([now]))[0]
        state[2:4] = v
        self.plan = braking_plan(now, state, self.config, reason)

    def overdue(self, t: float) -> bool:
        """Whether the plan followed at ``t`` [s] is overdue (module doc)."""
        plan = self.plan
        return plan is not None and t - self._since(plan) > self._overdue_s

    def _since(self, plan: LocalPlan) -> float:
        """When ``plan`` came [s]; a stop (:meth:`stop`) never becomes overdue: no solve is awaited."""
        received = self._received
        return received[1] if received is not None and received[0] is plan else math.inf

    def command(self, t: float) -> Tuple[float, float]:
        """(v_right, v_left) [m/s] to hold from time ``t`` [s], within the speed and acceleration limits.

        A command is held for one control period, so it is the plan's speed at the
        end of that period: aiming at the speed at ``t`` would lag one period
        behind, and since every new plan starts from the measured (lagging) speed,
        braking would lose one period in every solve period (10 % at 200/20 Hz).
        """
        plan = self.plan  # one read: set_plan may run in another thread (the node's solve timer)
        t = t + 1.0 / self.config.horizon.control_hz
        if plan is None:
            want = (0.0, 0.0)
        elif t - self._since(plan) > self._overdue_s:
            want = self._warped(plan, t)
        else:
            want = self._speeds(plan, t)
        lim = self.config.limits  # plain floats from here: this runs at 200 Hz
        low = -lim.wheel_speed_mps if lim.allow_reverse else 0.0
        out = [_clamp(float(v), low, lim.wheel_speed_mps) for v in want]
        if self._last is not None and t > self._last[0]:
            step = lim.wheel_accel_mps2 * (t - self._last[0])
            out = [_clamp(v, last - step, last + step) for v, last in zip(out, self._last[1:])]
        if not all(math.isfinite(v) for v in out):  # cannot happen with finite plans; be safe
            out = [0.0, 0.0]
        self._last = (t, out[0], out[1])
        return out[0], out[1]

    def overdue_plan(self, now: float, state: np.ndarray, reason: str = "") -> Optional[LocalPlan]:
        """What the robot does from ``now`` on while its plan is overdue, starting at ``state``
        [x, y, v_r, v_l, theta] (its odometry), over the horizon's matching instants; None when
        the plan is not overdue."""
        plan, warp = self.plan, self._warp
        if plan is None or warp is None or warp[0] is not plan or not self.overdue(now):
            return None
        _, _, tau, k, left = warp
        times = _knots(now, self.config)
        speeds = np.empty((len(times), 2))
        speeds[0] = self._warp_speeds(plan, tau, k)
        for i in range(1, len(times)):
            tau, k, left = self._advance(plan, tau, k, left, times[i] - times[i - 1], _FORECAST_STEP_S)
            speeds[i] = self._warp_speeds(plan, tau, k)
        q0 = np.array(state, dtype=float)
        q0[2:4] = speeds[0]
        return plan_from_speeds(times, q0, speeds, self.config, OVERDUE, reason or self.overdue_reason())

    def overdue_reason(self) -> str:
        """The state message while the plan is overdue."""
        return f"solve overdue: slowing to {self.config.overload.speed_mps:g} m/s along the last plan"

    def _speeds(self, plan: LocalPlan, t: float) -> Tuple[float, float]:
        """``plan``'s wheel speeds at ``t``, braking on past its end."""
        if t <= plan.end_time:
            return plan.wheel_speeds(t)
        return _braked(plan.wheel_speeds(plan.end_time), 1.0, t - plan.end_time, self.config.limits.wheel_accel_mps2)

    def _warped(self, plan: LocalPlan, t: float) -> Tuple[float, float]:
        """The overdue ``plan``'s speeds at ``t`` on its slowed clock (module doc)."""
        warp = self._warp
        if warp is None or warp[0] is not plan:  # it became overdue at t_in: on time until then
            t_in = self._since(plan) + self._overdue_s
            warp = (plan, t_in, t_in, 1.0, self.config.overload.blind_s)
        _, t_prev, tau, k, left = warp
        tau, k, left = self._advance(plan, tau, k, left, max(t - t_prev, 0.0))
        self._warp = (plan, t, tau, k, left)
        return self._warp_speeds(plan, tau, k)

    def _warp_speeds(self, plan: LocalPlan, tau: float, k: float) -> Tuple[float, float]:
        """k times the plan's speeds at tau; past its end, braking from k times its last speeds,
        with tau - end the real time since (braking on the slowed clock would take 1 / k^2 longer)."""
        if tau <= plan.end_time:
            v_r, v_l = plan.wheel_speeds(tau)
            return k * v_r, k * v_l
        return _braked(plan.wheel_speeds(plan.end_time), k, tau - plan.end_time, self.config.limits.wheel_accel_mps2)

    def _advance(self, plan: LocalPlan, tau: float, k: float, left: float, dt: float,
                 max_step_s: float = _WARP_STEP_S) -> Tuple[float, float, float]:
        """(tau, k, left) ``dt`` [s] later. Along the plan, k moves towards cap / |plan speed| (at
        most 1; 0 where the plan reverses or once the blind time ``left`` [s] is used up) such
        that the wheel speeds change at most at the acceleration limit, and tau runs at k; past
        its end k stays and tau runs in real time (``_warp_speeds``)."""
        cap, accel = self.config.overload.speed_mps, self.config.limits.wheel_accel_mps2
        n = max(1, int(math.ceil(dt / max_step_s)))
        h = dt / n
        for _ in range(n):
            left -= h
            if tau > plan.end_time:
                tau += h
                continue
            v_r, v_l = plan.wheel_speeds(tau)
            v = max(abs(v_r), abs(v_l))
            # Backing along a stale plan is blind: brake there instead (a fresh plan may reverse).
            target = 0.0 if v_r + v_l < 0.0 or left <= 0.0 else (cap / v if v > cap else 1.0)
            step = accel * h / max(v, cap)
            k += min(max(target - k, -step), step)
            tau += k * h
            if tau > plan.end_time:  # the rest of the step is braking, in real time
                tau = plan.end_time + (tau - plan.end_time) / k
        return tau, k, left
