"""The guard (beyond the paper): which lower-priority neighbours a robot keeps clear of, and as what.

The paper's rule lets a higher robot drive at a lower one faster than the lower
can escape (two robots at 2 m/s need 2.7 m to stop). With the guard a robot also
keeps clear of where a lower neighbour within :func:`guard_radius` would stop if
it braked now (:func:`stopping`); braking is always open to the lower robot, so
its failed solve is never a collision.
"""
from __future__ import annotations

import math

import numpy as np

from .config import LocalPlannerConfig
from .controller import braking_plan
from .cylinders import segment_distance
from .nlp import SMOOTH_MPS
from .plan import AT_REST_MPS
from .priority import TrajectoryObstacle

# the slack keeps an interior: with none, a robot whose braking reaches into d0 has exactly one
# feasible control (braking at the limit), on which interior-point solvers stall
ROOM_SLACK_M = 0.01  # a braking_room row may lose this much from now [m]


def d0(config: LocalPlannerConfig, radius_m: float) -> float:
    """The safety distance [m] between this robot and an obstacle of ``radius_m``."""
    return config.model.robot_radius_m + radius_m + config.barrier.margin_m


def distance_now(o: TrajectoryObstacle, now: float, state: np.ndarray) -> float:
    """Distance [m] from ``state`` to where ``o``'s trajectory has it at ``now``."""
    here = o.position_at(now)
    return float(np.hypot(here[0] - state[0], here[1] - state[1]))


def follows(state: np.ndarray, other: np.ndarray) -> bool:
    """True if ``other`` (a state) lies ahead of ``state`` (within 45 degrees) and drives the same way."""
    rel = other[:2] - state[:2]
    d = float(np.hypot(*rel))
    if d < 1e-9 or 0.5 * (other[2] + other[3]) <= 0.0:
        return False
    mine = np.array([np.cos(state[4]), np.sin(state[4])])
    theirs = np.array([np.cos(other[4]), np.sin(other[4])])
    return float(mine @ rel) / d > np.cos(np.pi / 4) and float(mine @ theirs) > np.cos(np.pi / 4)


def state_on_plan(o: TrajectoryObstacle, t: float) -> np.ndarray:
    """``o``'s state [x, y, v, v, heading] at ``t`` [s] if it keeps to its published plan.

    ``state0`` at or before the plan's start; later, the position on the plan and
    the speed and heading of the plan's segment there (straight, so that braking
    from it stays on the line it drove); past the plan's end, at rest there.
    """
    start, end = float(o.times[0]), float(o.times[-1])
    if t <= start or len(o.times) < 2:
        return np.asarray(o.state0, dtype=float)
    t = min(t, end)
    k, w = o.segment(t)
    seg = o.xy[k + 1] - o.xy[k]
    speed = 0.0 if t >= end else float(np.hypot(*seg)) / float(o.times[k + 1] - o.times[k])
    heading = float(np.arctan2(seg[1], seg[0])) if speed > 0.0 else float(o.state0[4])
    here = o.xy[k] + w * seg
    return np.array([here[0], here[1], speed, speed, heading])


def guard_reach(d0_m: float, my_speed: float, other_speed: float, age_s: float, accel_mps2: float) -> float:
    """How near [m] a lower neighbour's braking can matter: both braking distances, d0, and
    the ground both cover while its plan is ``age_s`` old and until it can react.

    At the paper's speeds (2 m/s each, 1.5 m/s^2) and a plan one 50 ms period old,
    d0 0.75 m + 2 x 1.33 m + 4 m/s x 0.1 s = 3.8 m; over ROS plans arrive up to
    0.25 s old, and a fixed 3.5 m let a head-on pair brake into each other.
    """
    braking = (my_speed ** 2 + other_speed ** 2) / (2.0 * accel_mps2)
    return d0_m + braking + (abs(my_speed) + abs(other_speed)) * max(age_s, 0.0)


def guard_radius(config: LocalPlannerConfig, o: TrajectoryObstacle, now: float, state: np.ndarray) -> float:
    """The guard's radius for ``o``: ``guard_radius_m``, or more where both are fast and its plan old."""
    bar = config.barrier
    if bar.guard_radius_m <= 0.0:
        return 0.0  # the paper's rule
    age = now - float(o.times[0]) + 1.0 / config.horizon.solve_hz  # it reacts at its next solve
    other = state_on_plan(o, now)
    reach = guard_reach(d0(config, o.radius_m), 0.5 * (state[2] + state[3]), 0.5 * (other[2] + other[3]),
                        age, config.limits.wheel_accel_mps2)
    return max(bar.guard_radius_m, reach)


def stopping(config: LocalPlannerConfig, o: TrajectoryObstacle, now: float) -> TrajectoryObstacle:
    """A lower neighbour as the guard sees it: on its plan until ``now``, then braking.

    Braking from its plan's start instead assumed it had braked since: over ROS, with
    plans 0.1-0.25 s old, that put it 0.2-0.5 m short of where it was."""
    start = max(now, float(o.times[0]))
    stop = braking_plan(start, state_on_plan(o, start), config)
    return TrajectoryObstacle(o.id, stop.times, stop.states[:, :2], o.radius_m, None, None)


def braking_room(config: LocalPlannerConfig, state: np.ndarray, point: np.ndarray) -> float:
    """Distance [m] from ``point`` to the segment ``state`` covers braking straight at the
    acceleration limit (the numeric twin of ``LocalNlp._braking_room``'s rows, before d0)."""
    v, half = 0.5 * (state[2] + state[3]), 0.5 * (state[2] - state[3])
    faster = abs(v) + math.sqrt(half * half + SMOOTH_MPS ** 2) - SMOOTH_MPS
    reach = v * faster / (2.0 * config.limits.wheel_accel_mps2)
    end = state[:2] + reach * np.array([np.cos(state[4]), np.sin(state[4])])
    return float(segment_distance(state[:2] - point, end - point))


def brake_now(config: LocalPlannerConfig, obs: np.ndarray, d0_m: float, state: np.ndarray) -> tuple:
    """A hard slot's ``braking_room`` inputs (``NlpInput.stop_xy``, ``brakes``, ``room0``) from its
    predicted positions ``obs`` (N+1, 2): where it would stop braking now (from its velocity over
    the first interval), whether the rows bind (it moves, and drives away from ``state`` or its
    prediction ends at rest), and how far ``state``'s braking already reaches into d0 (<= 0)."""
    h = config.horizon.step_s
    velocity = (obs[1] - obs[0]) / h
    speed = float(np.hypot(*velocity))
    stop_xy = obs[0] + velocity * speed / (2.0 * config.limits.wheel_accel_mps2)
    rests = float(np.hypot(*(obs[-1] - obs[-2]))) <= AT_REST_MPS * h
    away = float(velocity @ (obs[0] - state[:2])) > 0.0
    # one at rest all along (parked) cannot brake: the CBF keeps clear of it. Leaving out
    # robots that cross rather than lead (within 45 degrees) cost collisions (README).
    binds = speed > AT_REST_MPS and (rests or away)
    return stop_xy, binds, min(0.0, braking_room(config, state, stop_xy) - d0_m) - ROOM_SLACK_M
