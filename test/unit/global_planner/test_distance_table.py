"""Distance table (Gram form) and neighbour sets within R, against brute force."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.spatial.distance import cdist

from ommp_ros1.global_planner.distance_table import DistanceTable, neighbour_sets, squared_distances

coords = arrays(np.float64, st.tuples(st.integers(1, 40), st.just(2)),
                elements=st.floats(-50.0, 50.0, allow_nan=False))


@settings(max_examples=60, deadline=None)
@given(coords)
def test_gram_table_equals_squared_euclidean_distances(xy):
    table = squared_distances(xy)
    assert np.allclose(table, cdist(xy, xy) ** 2, atol=1e-6)
    assert (table >= 0).all() and np.allclose(np.diag(table), 0.0) and np.allclose(table, table.T)


@settings(max_examples=60, deadline=None)
@given(coords, st.sampled_from(["table", "kdtree"]))
def test_neighbour_sets_equal_brute_force(xy, method):
    radius = 12.0
    dist = cdist(xy, xy)
    expect = [sorted(j for j in range(len(xy)) if j != i and dist[i, j] <= radius - 1e-6)
              for i in range(len(xy))]
    got = neighbour_sets(xy, radius, method)
    for i, found in enumerate(got):
        near_edge = {j for j in range(len(xy)) if abs(dist[i, j] - radius) < 1e-6}
        assert set(expect[i]) <= set(found.tolist()) <= set(expect[i]) | near_edge


def test_unknown_positions_have_no_neighbours():
    xy = np.array([[0.0, 0.0], [np.nan, np.nan], [1.0, 0.0]])
    for method in ("table", "kdtree"):
        sets = neighbour_sets(xy, 1.5, method)
        assert [s.tolist() for s in sets] == [[2], [], [0]]


def test_distance_table_tracks_a_fleet_by_id():
    table = DistanceTable(["a", "b", "c"], radius=1.5)
    assert table.neighbours() == {"a": [], "b": [], "c": []}
    table.update("a", 0.0, 0.0)
    table.update("b", 1.0, 1.0)
    table.update("c", 5.0, 0.0)
    assert table.neighbours() == {"a": ["b"], "b": ["a"], "c": []}
    table.update("c", 1.0, 0.0)
    assert table.neighbours()["c"] == ["a", "b"]
    assert table.table()[0, 1] == pytest.approx(2.0)


def test_distance_table_rejects_bad_input():
    with pytest.raises(KeyError, match="unknown robot 'z'"):
        DistanceTable(["a"]).update("z", 0.0, 0.0)
    with pytest.raises(ValueError, match="unique"):
        DistanceTable(["a", "a"])
    with pytest.raises(ValueError, match="method"):
        neighbour_sets(np.zeros((2, 2)), 1.0, "octree")
