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
  command (the diff_drive_controller ``SpeedLimiter`` safety net).

Braking scales both wheels by the same factor, so the robot keeps its turning
radius while the faster wheel decelerates at ``a_lim``.
"""
from __future__ import annotations

import math
from typing import Optional, Tuple

import numpy as np

from .config import LocalPlannerConfig
from .model import simulate
from .plan import BRAKING, FALLBACK, LocalPlan

_SUBSTEPS = 10  # arc integration steps per matching interval


def brake_speeds(v0: np.ndarray, elapsed_s: np.ndarray, accel_mps2: float) -> np.ndarray:
    """Wheel speeds (len(elapsed), 2) while braking from ``v0`` (2,) for ``elapsed_s`` [s]."""
    vmax = float(np.max(np.abs(v0)))
    if vmax <= 0.0:
        return np.zeros((np.size(elapsed_s), 2))
    scale = np.clip(1.0 - np.asarray(elapsed_s, dtype=float) * accel_mps2 / vmax, 0.0, 1.0)
    return scale[:, None] * np.asarray(v0, dtype=float)[None, :]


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
    """

    def __init__(self, config: LocalPlannerConfig) -> None:
        self.config = config
        self.plan: Optional[LocalPlan] = None
        self._last: Optional[Tuple[float, float, float]] = None  # (t, v_r, v_l)

    def set_plan(self, plan: LocalPlan) -> None:
        """Follow ``plan`` from now on."""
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
            want = np.zeros(2)
        elif t <= plan.end_time:
            want = np.array(plan.wheel_speeds(t))
        else:
            v_end = np.array(plan.wheel_speeds(plan.end_time))
            want = brake_speeds(v_end, np.array([t - plan.end_time]), self.config.limits.wheel_accel_mps2)[0]
        lim = self.config.limits
        low = -lim.wheel_speed_mps if lim.allow_reverse else 0.0
        want = np.clip(want, low, lim.wheel_speed_mps)
        if self._last is not None and t > self._last[0]:
            step = lim.wheel_accel_mps2 * (t - self._last[0])
            last = np.array(self._last[1:])
            want = np.clip(want, last - step, last + step)
        out = (float(want[0]), float(want[1]))
        if not all(math.isfinite(v) for v in out):  # cannot happen with finite plans; be safe
            out = (0.0, 0.0)
        self._last = (t, out[0], out[1])
        return out
