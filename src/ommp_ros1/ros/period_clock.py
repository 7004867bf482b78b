"""The local planner node's solve schedule: which solves were published within their period."""
from __future__ import annotations

from typing import Optional


class PeriodClock:
    """The solve timer's schedule, to tell a solve published within its period from a late one.

    rospy's Timer runs a late callback at once and, more than two periods behind,
    restarts its grid from now; this clock follows it: a period's scheduled start
    is one period after the previous one, unless the callback began earlier than
    that (then the grid moves to it) or a whole period later (then the periods in
    between had no solve: they are counted as missed and the grid restarts).
    Times are monotonic seconds.
    """

    def __init__(self, period_s: float) -> None:
        self.period = float(period_s)
        self._due: Optional[float] = None
        self._missed = 0

    def start(self, now: float) -> float:
        """A solve period's callback begins at ``now``: its scheduled start [s]."""
        behind = None if self._due is None else now - self._due
        if behind is not None and 0.0 <= behind < self.period:
            due = self._due
        else:
            if behind is not None and behind >= self.period:
                self._missed += int(behind // self.period)
            due = now
        self._due = due + self.period
        return due

    def late_s(self, previous: Optional[float], due: float) -> float:
        """How much later than one period after ``previous`` the period starting at ``due`` began [s]."""
        return 0.0 if previous is None else max(due - previous - self.period, 0.0)

    def take_missed(self) -> int:
        """Periods without a solve since the last call."""
        missed, self._missed = self._missed, 0
        return missed
