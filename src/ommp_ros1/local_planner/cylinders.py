"""Oblique cylinders: distance between two robots moving between matching points.

A neighbour's predicted trajectory is a sequence of space-time points
(x, y, t). Resampled at this robot's matching instants t_k, it gives o_k. Over
[t_k, t_{k+1}] both robots move (approximately) linearly, so their relative
position Delta(t) = p(t) - o(t) is linear too, and the smallest separation over
the interval is the distance from the origin to the segment
[Delta_k, Delta_{k+1}]. Keeping that >= d0 covers the motion *between* samples
(the paper's oblique cylinders, Fig. 2c); spheres or upright cylinders at the
samples do not.

``segment_distance`` is the numpy form (checks, benchmarks); ``segment_distance_sx``
the smooth CasADi form used inside the NLP.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from ..errors import InvalidState

_EPS = 1e-300


def checked(times: np.ndarray, xy: np.ndarray, what: str = "trajectory") -> tuple:
    """(times, xy) as float arrays, if they make a trajectory: times (n,) strictly
    increasing, xy (n, 2), all finite.

    Raises:
        InvalidState: they do not; ``what`` names the culprit.
    """
    times = np.asarray(times, dtype=float)
    xy = np.asarray(xy, dtype=float)
    if times.ndim != 1 or xy.shape != (times.size, 2) or times.size == 0:
        raise InvalidState(f"{what}: need times (n,) and xy (n, 2), got {times.shape} and {xy.shape}")
    if not (np.all(np.isfinite(times)) and np.all(np.isfinite(xy))):
        raise InvalidState(f"{what}: non-finite time or position")
    if np.any(np.diff(times) <= 0):
        raise InvalidState(f"{what}: times must be strictly increasing")
    return times, xy


def interpolate(times: np.ndarray, xy: np.ndarray, at: np.ndarray) -> np.ndarray:
    """Positions (len(at), 2) of a :func:`checked` trajectory at the instants ``at`` [s], unchecked.

    Linear between samples; before the first sample and after the last one the
    obstacle holds its first / last position (a published plan that ends means
    the robot has stopped there).
    """
    return np.column_stack([np.interp(at, times, xy[:, 0]), np.interp(at, times, xy[:, 1])])


def resample(times: np.ndarray, xy: np.ndarray, at: np.ndarray, what: str = "trajectory") -> np.ndarray:
    """:func:`interpolate` after :func:`checked` (raises InvalidState naming ``what``)."""
    return interpolate(*checked(times, xy, what), at)


def segment_distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance [m] from the origin to the segments [a_i, b_i]; a, b are (..., 2)."""
    a = np.asarray(a, dtype=float)
    d = np.asarray(b, dtype=float) - a
    tau = np.clip(-np.sum(a * d, axis=-1) / np.maximum(np.sum(d * d, axis=-1), _EPS), 0.0, 1.0)
    closest = a + tau[..., None] * d
    ends = np.minimum(np.hypot(a[..., 0], a[..., 1]), np.hypot(a[..., 0] + d[..., 0], a[..., 1] + d[..., 1]))
    return np.minimum(np.hypot(closest[..., 0], closest[..., 1]), ends)  # exact for tiny segments too


def min_separation(p_times: np.ndarray, p_xy: np.ndarray, o_times: np.ndarray,
                   o_xy: np.ndarray) -> float:
    """Smallest distance [m] between two piecewise-linear space-time trajectories.

    Both are resampled on the union of their sample instants (within the
    robot's time span), so between instants both move linearly and the
    segment distance is exact for the linear model.
    """
    at = np.union1d(p_times, o_times[(o_times > p_times[0]) & (o_times < p_times[-1])])
    rel = resample(p_times, p_xy, at, "plan") - resample(o_times, o_xy, at, "obstacle")
    if len(at) == 1:
        return float(np.hypot(*rel[0]))
    return float(np.min(segment_distance(rel[:-1], rel[1:])))


def segment_distance_sx(a: ca.SX, b: ca.SX, eps: float = 1e-6) -> ca.SX:
    """Smooth CasADi distance from the origin to the segment [a, b] (a, b: 2-vectors).

    The clamp of the projection parameter keeps it exact for a segment; the
    ``eps`` under the square root keeps the gradient finite at zero distance.
    """
    d = b - a
    tau = ca.fmin(ca.fmax(-ca.dot(a, d) / (ca.dot(d, d) + eps), 0.0), 1.0)
    c = a + tau * d
    return ca.sqrt(ca.dot(c, c) + eps * eps)
