"""The simulated base: the paper's differential-drive kinematics (Eq. 1) with wheel limits.

A real base does not follow a command instantly or beyond its limits: its
motor controller ramps each wheel towards the commanded speed at no more than
the acceleration limit and saturates at the speed limit. ``Plant.step`` does
that over one command period (5 ms at 200 Hz) and moves the robot on the arc
of the mean wheel speeds (exact for the linear ramp to second order). It also
counts the commands that asked for more than the limits allow, so a run can
report "no wheel limit exceeded" about the *controller*, not about the clamp.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..local_planner.config import LimitsConfig, ModelConfig
from ..local_planner.model import simulate


@dataclass
class Plant:
    """One base. ``state`` is [x, y, v_r, v_l, theta] (m, m, m/s, m/s, rad).

    Attributes:
        model: axle track and radius.
        limits: wheel speed [m/s] and acceleration [m/s^2] limits.
        state: current state.
        odometer_m: distance travelled by the centre [m].
        speed_excess: commands beyond the speed limit so far.
        accel_excess: commands beyond the acceleration limit so far.
        max_accel_mps2: largest commanded wheel acceleration so far [m/s^2].
    """

    model: ModelConfig
    limits: LimitsConfig
    state: np.ndarray
    odometer_m: float = 0.0
    speed_excess: int = 0
    accel_excess: int = 0
    max_accel_mps2: float = 0.0
    tolerance: float = 1e-6

    def step(self, v_right: float, v_left: float, dt: float) -> np.ndarray:
        """Apply the command (v_right, v_left) [m/s] for ``dt`` [s]; returns the new state.

        Plain floats (as np.clip's arithmetic): it runs 200 times a simulated second per robot.
        """
        if not (math.isfinite(v_right) and math.isfinite(v_left)):
            v_right = v_left = 0.0  # a base stops on garbage (diff_drive_controller rejects NaN)
        old, want = (float(self.state[2]), float(self.state[3])), (float(v_right), float(v_left))
        self._count(old, want, dt)
        lim = self.limits
        step = lim.wheel_accel_mps2 * dt
        low = -lim.wheel_speed_mps if lim.allow_reverse else 0.0
        new = [min(max(min(max(w, o - step), o + step), low), lim.wheel_speed_mps) for w, o in zip(want, old)]
        mid = [0.5 * (o + n) for o, n in zip(old, new)]
        moved = simulate(self.state, mid[0], mid[1], dt, self.model)
        moved[2:4] = new
        self.odometer_m += abs(0.5 * (mid[0] + mid[1])) * dt
        self.state = moved
        return moved

    def _count(self, old: tuple, want: tuple, dt: float) -> None:
        slack = 1.0 + self.tolerance
        accel = max(abs(want[0] - old[0]), abs(want[1] - old[1])) / dt
        self.max_accel_mps2 = max(self.max_accel_mps2, accel)
        if accel > self.limits.wheel_accel_mps2 * slack + 1e-9:
            self.accel_excess += 1
        if max(abs(want[0]), abs(want[1])) > self.limits.wheel_speed_mps * slack + 1e-9:
            self.speed_excess += 1
