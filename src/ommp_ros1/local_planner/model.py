"""Differential-drive model of the paper (Eq. 1, Appendix A) in CasADi and numpy.

State ``[x, y, v_r, v_l, theta]`` (m, m, m/s, m/s, rad); controls ``[a_r, a_l]``,
the wheels' *linear* accelerations [m/s^2]. The paper writes ``dv/dt = r u``
with ``u`` the wheel's angular acceleration and ``r`` the wheel radius; we take
``a = r u`` as the control so that Table 2's limit (1.5 m/s^2) bounds it
directly. :func:`wheel_angular` converts back (a / r [rad/s^2]) for drivers
that want angular units. Time is the seventh coordinate of the paper's state;
here it is implicit: matching point k lies at ``t0 + k * step``.

``discrete_dynamics`` integrates one step with RK4 (the NLP's multiple
shooting); :func:`simulate` is the exact-enough plant the tests drive.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from .config import ModelConfig

NX = 5  # x, y, v_r, v_l, theta
NU = 2  # a_r, a_l


def continuous_dynamics(model: ModelConfig) -> ca.Function:
    """``f(q, a) -> dq/dt`` for state q (5) and wheel accelerations a (2)."""
    q = ca.SX.sym("q", NX)
    a = ca.SX.sym("a", NU)
    v = 0.5 * (q[2] + q[3])
    dq = ca.vertcat(v * ca.cos(q[4]), v * ca.sin(q[4]), a[0], a[1],
                    (q[2] - q[3]) / model.axle_track_m)
    return ca.Function("f", [q, a], [dq], ["q", "a"], ["dq"])


def discrete_dynamics(model: ModelConfig, step_s: float, substeps: int = 1) -> ca.Function:
    """``F(q, a) -> q(t + step_s)`` with ``substeps`` RK4 steps, controls held constant."""
    f = continuous_dynamics(model)
    q = ca.SX.sym("q", NX)
    a = ca.SX.sym("a", NU)
    h = step_s / substeps
    out = q
    for _ in range(substeps):
        k1 = f(out, a)
        k2 = f(out + 0.5 * h * k1, a)
        k3 = f(out + 0.5 * h * k2, a)
        k4 = f(out + h * k3, a)
        out = out + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return ca.Function("F", [q, a], [out], ["q", "a"], ["q_next"])


def wheel_angular(accel_mps2: np.ndarray, model: ModelConfig) -> np.ndarray:
    """Wheel angular acceleration [rad/s^2] (the paper's u) from linear acceleration [m/s^2]."""
    return np.asarray(accel_mps2, dtype=float) / model.wheel_radius_m


def simulate(state: np.ndarray, v_right: float, v_left: float, duration_s: float,
             model: ModelConfig) -> np.ndarray:
    """Advance ``state`` by ``duration_s`` with the wheel speeds held at the given values.

    With constant wheel speeds the robot moves on an exact arc, so this is the
    plant used by the closed-loop tests (wheel speeds follow commands at once).
    Returns the new state (5,).
    """
    x, y, _, _, th = (float(v) for v in state)
    v = 0.5 * (v_right + v_left)
    w = (v_right - v_left) / model.axle_track_m
    if abs(w) < 1e-9:
        x += v * duration_s * np.cos(th)
        y += v * duration_s * np.sin(th)
    else:
        x += v / w * (np.sin(th + w * duration_s) - np.sin(th))
        y -= v / w * (np.cos(th + w * duration_s) - np.cos(th))
    th += w * duration_s
    return np.array([x, y, v_right, v_left, th])
