"""When the computer cannot keep up: late answers and the overload speed cap (beyond the paper).

Over ROS on a loaded machine (8 robots on 2 cores) solves came 200-950 ms late
for 2-30 ms of CPU. :class:`SolveTiming` keeps what a planner needs then:

* a converged answer that came after ``horizon.solve_time_limit_s`` is not
  driven, but warm-starts the next solve, and is driven in the next period if
  the robot has not moved since and it is still clear (robots at rest
  warm-started from braking after every late answer needed ~3x the iterations,
  were late again and stood for good);
* a solve longer than ``overload.stall_s`` caps the wheel speeds at
  ``overload.speed_mps`` for ``overload.hold_s`` (tails and braking planned
  periods ago ran robots into shelves at 2 m/s).

Neither acts under the simulator's deterministic budget (an infinite time limit).
"""
from __future__ import annotations

import math
from typing import Callable, Optional

import numpy as np

from .config import LocalPlannerConfig
from .nlp import NlpInput, NlpResult
from .plan import SOLVED, LocalPlan
from .reference import ReferencePath

_SAME_POSE_M, _SAME_HEADING_RAD = 0.02, 0.02  # a late answer's start this near the robot still fits it
_SAME_SPEED_MPS = 0.05


class SolveTiming:
    """One planner's late answer and last stall (see module doc)."""

    def __init__(self, config: LocalPlannerConfig) -> None:
        self.config = config
        self.late: Optional[tuple] = None  # (answer, reference) of the last solve if it converged too late
        self.stalled_at = -math.inf  # time [s] of the last solve that stalled

    def speed_cap(self, now: float) -> float:
        """The wheel speed cap [m/s] within ``overload.hold_s`` of the last stall, else inf."""
        ov = self.config.overload
        return ov.speed_mps if ov.speed_mps > 0 and now - self.stalled_at < ov.hold_s else math.inf

    def warm_from(self, previous: Optional[LocalPlan]) -> Optional[LocalPlan]:
        """The plan the next solve starts from: the late answer if there is one."""
        return previous if self.late is None else self.late[0]

    def record(self, now: float, reference: ReferencePath, result: NlpResult, relaxed: bool) -> None:
        """After a solve: keep its answer if it converged too late, note a stall."""
        cfg = self.config
        self.late = None
        if not math.isfinite(cfg.horizon.solve_time_limit_s):  # the simulator's budget
            return
        if result.solve_time_s > cfg.overload.stall_s:
            self.stalled_at = now
        if not relaxed and result.success and result.solve_time_s > cfg.horizon.solve_time_limit_s:
            times = now + cfg.horizon.step_s * np.arange(cfg.horizon.matching_points + 1)
            self.late = LocalPlan(times, result.states, result.controls, SOLVED), reference

    def rechecked(self, now: float, state: np.ndarray, reference: ReferencePath, data: NlpInput,
                  weight: float, intrusion: Callable[[LocalPlan], tuple]) -> Optional[LocalPlan]:
        """The late answer, started now, if the robot has not moved since it was asked and
        ``intrusion`` (the fallbacks' test: map and chosen obstacles) finds it clear; else None.
        The answer is used at most once."""
        late, self.late = self.late, None
        if late is None or late[1] is not reference:
            return None
        answer = late[0]
        q0 = answer.states[0]
        turned = abs((state[4] - q0[4] + np.pi) % (2 * np.pi) - np.pi)
        if np.hypot(*(state[:2] - q0[:2])) > _SAME_POSE_M or turned > _SAME_HEADING_RAD \
                or np.max(np.abs(state[2:4] - q0[2:4])) > _SAME_SPEED_MPS:
            return None
        if np.max(np.abs(answer.states[1:, 2:4])) > data.speed_cap + 1e-6:  # solved before the overload
            return None
        plan = LocalPlan(now + answer.times - answer.times[0], answer.states, answer.controls, SOLVED,
                         reason="late answer, still clear", weight=weight)
        return plan if intrusion(plan) == (0, 0) else None

    def reason(self, now: float, cap: float) -> str:
        """The state message of a solved plan under the cap."""
        return (f"overloaded (a solve stalled {now - self.stalled_at:.1f} s ago): "
                f"wheel speeds capped at {cap:g} m/s")
