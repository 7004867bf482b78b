"""Standing while solving on time: telling such a plan, and a warm start that gets the robot going.

A plan that starts from rest and is still at rest after its first interval moves only
later; the next solve starts from rest again and may put the start off once more, so the
robot stands for good (a failed fleet_e2e run, eighth session: r2 beside a shelf corner for
140 s). A warm start that stands keeps every static half-plane and path reference at the
robot's own position; beside a corner those planes cut off the way round it. The planner
solves such a plan again from :func:`path_warm` (``LocalPlanner._along_path``), unless a
hard obstacle moves over the horizon (:func:`waits_for`): then standing may be waiting
for it to pass. One that stands still (a robot parked at its goal) never will: in
random-16 a robot stood so beside one parked on its way round it, in open space, for 15 s.
"""
from __future__ import annotations

from typing import Tuple

import numpy as np

from .config import LocalPlannerConfig
from .plan import AT_REST_MPS, LocalPlan
from .reference import ReferencePath

NEAR_END_M = 0.5  # a robot at rest this near its path's end may stand [m]
GETS_ON_M = 0.1  # a plan solved again from the path must get at least this far along it [m]


def standing(plan: LocalPlan, reference: ReferencePath, s_now: float) -> bool:
    """True if ``plan`` starts from rest and stays at rest over its first interval, away from the
    path's end (``s_now``: the robot's arc length on ``reference``)."""
    if reference.s[-1] - s_now < NEAR_END_M:
        return False
    return float(np.max(np.abs(plan.states[:2, 2:4]))) < AT_REST_MPS


def waits_for(obs: np.ndarray, hard: np.ndarray) -> bool:
    """True if a hard obstacle moves: its positions ``obs`` (K, N+1, 2) at the matching instants
    get more than ``GETS_ON_M`` from where it is now (``hard``: (K,) flags)."""
    moved = np.hypot(*np.moveaxis(obs - obs[:, :1], -1, 0)).max(axis=1, initial=0.0) > GETS_ON_M
    return bool(np.any(moved & np.asarray(hard, dtype=bool)))


def gets_on(plan: LocalPlan, reference: ReferencePath, s_now: float) -> bool:
    """True if ``plan`` moves at once and gets at least ``GETS_ON_M`` along the path."""
    return not standing(plan, reference, s_now) and reference.arc_length(plan.states[-1, :2]) >= s_now + GETS_ON_M


def path_warm(config: LocalPlannerConfig, state: np.ndarray, reference: ReferencePath,
              s_now: float) -> Tuple[np.ndarray, np.ndarray]:
    """(states, controls) driving the path from ``s_now``, speeding up at the limit to full speed."""
    lim, horizon = config.limits, config.horizon
    t = horizon.step_s * np.arange(horizon.matching_points + 1)
    v0 = min(max(0.5 * (state[2] + state[3]), 0.0), lim.wheel_speed_mps)
    v = np.minimum(v0 + lim.wheel_accel_mps2 * t, lim.wheel_speed_mps)
    dist = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * horizon.step_s)])
    xy, tangent = reference.at(s_now + dist)
    heading = np.unwrap(np.arctan2(tangent[:, 1], tangent[:, 0]))
    heading += 2.0 * np.pi * np.round((state[4] - heading[0]) / (2.0 * np.pi))  # the turn nearest the robot's
    x = np.column_stack([xy, v, v, heading])
    x[0] = state
    a = np.diff(v) / horizon.step_s
    return x, np.column_stack([a, a])
