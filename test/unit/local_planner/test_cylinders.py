"""Oblique-cylinder distances: exact over the interval, where samples are not."""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ommp_ros1.errors import InvalidState
from ommp_ros1.local_planner.cylinders import (min_separation, resample, segment_distance,
                                               segment_distance_sx)
from ommp_ros1.local_planner.priority import TrajectoryObstacle

coord = st.floats(-5, 5, allow_nan=False)


@settings(max_examples=60, deadline=None)
@given(coord, coord, coord, coord)
def test_segment_distance_is_the_minimum_over_the_segment(ax, ay, bx, by):
    a, b = np.array([ax, ay]), np.array([bx, by])
    tau = np.linspace(0, 1, 2001)[:, None]
    brute = np.min(np.hypot(*(a + tau * (b - a)).T))
    assert segment_distance(a, b) == pytest.approx(brute, abs=1e-2)
    assert segment_distance(a, b) <= min(np.hypot(*a), np.hypot(*b)) + 1e-12


@settings(max_examples=30, deadline=None)
@given(coord, coord, coord, coord)
def test_casadi_form_matches_numpy(ax, ay, bx, by):
    a, b = ca.SX.sym("a", 2), ca.SX.sym("b", 2)
    f = ca.Function("d", [a, b], [segment_distance_sx(a, b)])
    got = float(f([ax, ay], [bx, by]))
    assert got == pytest.approx(float(segment_distance(np.array([ax, ay]), np.array([bx, by]))), abs=1e-4)  # smoothing eps


def test_crossing_between_samples_is_seen():
    """Two robots swap sides within one interval: both samples are 1 m apart, the segment hits 0."""
    times = np.array([0.0, 0.1])
    p = np.array([[-0.5, 0.0], [0.5, 0.0]])
    o = np.array([[0.5, 0.0], [-0.5, 0.0]])
    sampled = np.hypot(*(p - o).T)
    assert np.min(sampled) == pytest.approx(1.0)
    assert min_separation(times, p, times, o) == pytest.approx(0.0, abs=1e-12)


def test_resample_holds_the_ends():
    times, xy = np.array([1.0, 2.0]), np.array([[0.0, 0.0], [2.0, 0.0]])
    out = resample(times, xy, np.array([0.0, 1.5, 3.0]))
    np.testing.assert_allclose(out, [[0, 0], [1, 0], [2, 0]])


@pytest.mark.parametrize("times, xy, match", [
    ([0.0, 0.0], [[0, 0], [1, 1]], "strictly increasing"),
    ([0.0, 1.0], [[0, 0], [np.nan, 1]], "non-finite"),
    ([0.0, 1.0], [[0, 0]], "need times"),
])
def test_resample_rejects_bad_trajectories(times, xy, match):
    with pytest.raises(InvalidState, match=f"forklift.*{match}"):
        resample(np.array(times), np.array(xy, dtype=float), np.array([0.5]), "forklift")


def test_an_obstacle_looks_up_one_instant_as_it_resamples_many():
    rng = np.random.default_rng(3)
    times = np.cumsum(rng.uniform(0.05, 0.2, 12))
    ob = TrajectoryObstacle("r9", times, rng.normal(size=(12, 2)), 0.35)
    instants = np.concatenate([[times[0] - 1.0, times[-1] + 1.0], times, rng.uniform(times[0], times[-1], 50)])
    for t in instants:
        assert ob.position_at(float(t)) == pytest.approx(ob.at(np.array([t]))[0], abs=1e-12)
    assert ob.at(instants) == pytest.approx(resample(times, ob.xy, instants), abs=0.0)
