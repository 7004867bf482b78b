"""The local planner's output: a stamped trajectory with controls and a status.

``LocalPlan.times`` are absolute [s]; ``states[k] = [x, y, v_r, v_l, theta]``
at ``times[k]``; ``controls[k]`` the wheel accelerations [m/s^2] held over
``[times[k], times[k+1]]``, so wheel speeds are linear in between and
:meth:`LocalPlan.wheel_speeds` is exact. A plan whose last speeds are zero
holds its last pose.
"""
from __future__ import annotations

from bisect import bisect_right
from dataclasses import dataclass, field
from functools import cached_property
from typing import Tuple

import numpy as np

SOLVED = "solved"  # a fresh solution of the NLP
EVADING = "evading"  # a fresh solution of the relaxed NLP (hard barriers as penalties): it could not solve
FALLBACK = "fallback"  # the previous plan's rest, then braking (solve failed or late)
BRAKING = "braking"  # a controlled stop (no previous plan, or a stop was asked for)
AT_REST_MPS = 0.05  # a wheel, or a robot's mean speed, slower than this is at rest [m/s]
OVERDUE = "overdue"  # the last plan slowed while its successor is overdue (controller; not a solve)


@dataclass(frozen=True, eq=False)
class LocalPlan:
    """A planned trajectory (see module doc); ``solve_time_s`` of the solve that made it."""

    times: np.ndarray
    states: np.ndarray
    controls: np.ndarray
    status: str
    solve_time_s: float = 0.0
    solver: str = ""
    reason: str = ""
    replan: bool = False  # the replan trigger (Algorithm 2) is raised
    weight: float = 0.0  # the robot's priority weight when planned [m]
    extra: dict = field(default_factory=dict)

    @property
    def end_time(self) -> float:
        return float(self.times[-1])

    @cached_property
    def _knots(self) -> tuple:
        """Plain-float copies of times, wheel speeds and accelerations, made on first use.

        wheel_speeds runs at 200 Hz and many times per overdue forecast; numpy's
        searchsorted and clip on a 16-element array cost ~10 us a call, a tenth of
        a loaded fleet's local planner CPU.
        """
        return self.times.tolist(), self.states[:, 2:4].tolist(), self.controls.tolist()

    def wheel_speeds(self, t: float) -> Tuple[float, float]:
        """(v_right, v_left) [m/s] at time ``t``, clamped to the plan's span."""
        times, speeds, accels = self._knots
        k = min(max(bisect_right(times, t) - 1, 0), len(accels) - 1)
        dt = min(max(t, times[0]), times[-1]) - times[k]
        (v_r, v_l), (a_r, a_l) = speeds[k], accels[k]
        return v_r + a_r * dt, v_l + a_l * dt

    def positions(self, at: np.ndarray) -> np.ndarray:
        """(len(at), 2) positions [m], linear between matching points."""
        return np.column_stack([np.interp(at, self.times, self.states[:, 0]),
                                np.interp(at, self.times, self.states[:, 1])])
