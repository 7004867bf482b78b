"""Planar odometry for a differential-drive base, from twist or wheel distances.

Two update rules, one pose:

* :meth:`Odometry.add_twist` integrates a measured linear speed [m/s] and yaw
  rate [rad/s] over ``dt`` (0x221, what the vendor ROS nodes do);
* :meth:`Odometry.add_wheels` takes the cumulative left/right wheel distances
  [m] (0x311) and integrates their increments, with the yaw increment
  ``(d_right - d_left) / track``.

Both advance along the exact circular arc of each step (chord at the midpoint
heading, chord length ``distance * sinc(dyaw / 2)``), so a constant twist lands
on the true circle however coarse the steps are.
"""
from __future__ import annotations

import math
from typing import Optional, Tuple

from ..geometry import Pose2D

_RESTART_M = 0.02  # counters this near zero after larger ones were restarted (boot), not driven to [m]


class Odometry:
    """Integrates base motion into a :class:`Pose2D`.

    Args:
        track_m: axle track for the wheel-distance rule [m].
        max_step_m: a wheel-distance increment larger than this is a counter
            reset (base reboot) or a glitch: the pose is kept and the counters
            re-baselined [m].
    """

    def __init__(self, track_m: float, max_step_m: float = 0.5) -> None:
        self._track = track_m
        self._max_step = max_step_m
        self._x = self._y = self._yaw = 0.0
        self._wheels: Optional[Tuple[float, float]] = None
        self.resets = 0  # wheel-counter discontinuities seen

    @property
    def pose(self) -> Pose2D:
        """The current pose estimate (yaw in (-pi, pi])."""
        return Pose2D(self._x, self._y, self._yaw)

    def add_twist(self, linear: float, angular: float, dt: float) -> None:
        """Advance by a linear speed [m/s] and yaw rate [rad/s] held for ``dt`` [s]."""
        self.add_arc(linear * dt, angular * dt)

    def add_wheels(self, left_m: float, right_m: float, max_step_m: Optional[float] = None) -> None:
        """Advance to cumulative wheel distances ``left_m``, ``right_m`` [m].

        ``max_step_m`` replaces the constructor's bound for this step (the driver
        scales it with the time since the previous reading). A step beyond the
        bound, or counters that fell back to about zero (a base restarts them at
        boot), is a reset: the pose is kept and the counters re-baselined.
        """
        if self._wheels is None:
            self._wheels = (left_m, right_m)
            return
        old = self._wheels
        d_left, d_right = left_m - old[0], right_m - old[1]
        self._wheels = (left_m, right_m)
        bound = self._max_step if max_step_m is None else max_step_m
        restarted = max(abs(left_m), abs(right_m)) < _RESTART_M < max(abs(old[0]), abs(old[1]))
        if restarted or abs(d_left) > bound or abs(d_right) > bound:
            self.resets += 1
            return
        self.add_arc(0.5 * (d_left + d_right), (d_right - d_left) / self._track)

    def reset(self, pose: Pose2D = Pose2D(0.0, 0.0, 0.0)) -> None:
        """Set the pose; the next wheel distances become the new baseline."""
        self._x, self._y, self._yaw = pose.x, pose.y, pose.yaw
        self._wheels = None

    def add_arc(self, distance: float, dyaw: float) -> None:
        """Advance along a circular arc of length ``distance`` [m] turning by ``dyaw`` [rad]."""
        half = 0.5 * dyaw
        chord = distance * (math.sin(half) / half if abs(half) > 1e-9 else 1.0 - half * half / 6.0)
        heading = self._yaw + half
        self._x += chord * math.cos(heading)
        self._y += chord * math.sin(heading)
        self._yaw = math.atan2(math.sin(self._yaw + dyaw), math.cos(self._yaw + dyaw))
