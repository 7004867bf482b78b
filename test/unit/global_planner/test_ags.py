"""AGS: optimal octile order 1, no corner cutting, every order kept, penalised higher orders."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.sparse.csgraph import dijkstra

from ommp_ros1.global_planner.ags import (GridSearch, augmented_search, coarsen_cost, octile_length,
                                          open_sides, penalty_mask, turning_points)
from ommp_ros1.global_planner.config import AgsConfig
from ommp_ros1.global_planner.octile_graph import octile_graph

from .conftest import RES, island_map, random_map, warehouse_map


def _free(grid, radius=0.35):
    return ~grid.inflate(radius + RES * math.sqrt(0.5))


def _reference_length(free: np.ndarray, start, goal) -> float:
    """Octile shortest path length [cells] without corner cutting, by scipy's Dijkstra."""
    h, w = free.shape
    graph = octile_graph(free)
    dist = dijkstra(graph, indices=start[0] * w + start[1])
    return float(dist[goal[0] * w + goal[1]])


def _assert_valid(path: np.ndarray, free: np.ndarray, start, goal) -> None:
    assert tuple(path[0]) == tuple(start) and tuple(path[-1]) == tuple(goal)
    assert free[path[:, 0], path[:, 1]].all()
    steps = np.diff(path, axis=0)
    assert np.abs(steps).max() == 1 and (np.abs(steps).sum(axis=1) > 0).all()
    diag = np.nonzero(np.abs(steps).sum(axis=1) == 2)[0]
    # no corner cutting: both cells beside a diagonal step are free
    assert free[path[diag, 0] + steps[diag, 0], path[diag, 1]].all()
    assert free[path[diag, 0], path[diag, 1] + steps[diag, 1]].all()


@pytest.mark.parametrize("make", [island_map, warehouse_map, random_map])
def test_order_one_is_optimal_octile_path(make):
    free = _free(make())
    grid = GridSearch(free)
    start, goal = (20, 15), (free.shape[0] - 20, free.shape[1] - 15)
    assert free[start] and free[goal]
    path = grid.search(start, goal)
    _assert_valid(path, free, start, goal)
    assert octile_length(path) == pytest.approx(_reference_length(free, start, goal), rel=1e-3)


def test_no_corner_cutting_between_two_blocked_cells():
    free = np.ones((3, 3), bool)
    free[0, 1] = free[1, 0] = False  # (0,0) -> (1,1) would cut between them
    path = GridSearch(free).search((0, 0), (1, 1))
    assert path is None  # (0,0) is walled in: no legal step leaves it


def test_no_corner_cutting_past_cells_the_costs_close():
    # the map is open; the caller closes a disc (a parked robot's) for its fit as well: a path
    # that hugs it must not step diagonally past a closed cell, or its polyline leaves the open cells
    free = np.ones((40, 40), bool)
    rows, cols = np.mgrid[:40, :40]
    cost = np.where(np.hypot(rows - 20, cols - 20) <= 8.5, 0, 1).astype(np.int32)
    grid = GridSearch(free)
    path = grid.search((20, 5), (20, 35), cost, open_=cost > 0)
    _assert_valid(path, cost > 0, (20, 5), (20, 35))
    # without the mask, cost-closed cells (AGS's turning-point discs, which no fit checks) may be cut
    with pytest.raises(AssertionError):
        _assert_valid(grid.search((20, 5), (20, 35), cost), cost > 0, (20, 5), (20, 35))
    ok = open_sides({(1, 1): np.ones((3, 3), bool)}, np.array([[1, 1, 1], [0, 1, 1], [1, 1, 1]], bool))
    assert not ok[1, 1][0, 0] and ok[1, 1][0, 1]  # (0,0) -> (1,1) passes the closed (1,0)


def test_unreachable_goal_gives_none_and_connected_is_false():
    free = np.ones((10, 10), bool)
    free[:, 5] = False
    grid = GridSearch(free)
    assert not grid.connected((1, 1), (1, 8))
    assert grid.search((1, 1), (1, 8)) is None


def test_turning_points_of_an_l_shaped_path():
    path = np.array([[0, 0], [0, 1], [0, 2], [1, 3], [2, 3], [3, 3]])
    assert turning_points(path).tolist() == [[0, 2], [1, 3]]
    assert turning_points(path[:2]).shape == (0, 2)


def test_penalty_mask_leaves_the_endpoints_out():
    points = np.array([[5, 5], [0, 0]])
    kernel = np.ones((3, 3), np.uint8)
    mask = penalty_mask((10, 10), points, kernel, (0, 10, 0, 10), keep=[(0, 0)])
    assert mask[5, 5] and mask[4, 6] and not mask[0, 0] and not mask[1, 1]


def test_every_order_is_kept_and_higher_orders_avoid_lower_turning_points():
    grid_map = island_map()
    free = _free(grid_map)
    grid = GridSearch(free)
    start, goal = (20, 20), (100, 180)
    cfg = AgsConfig(order=4)
    paths = augmented_search(grid, start, goal, cfg, RES)
    assert len(paths) == 4
    for path in paths:
        _assert_valid(path, free, start, goal)
    # order 2 treats order 1's turning points as obstacles (where that leaves a way)
    turns = {tuple(c) for c in turning_points(paths[0])}
    assert turns and not turns & {tuple(c) for c in paths[1]}
    assert len(augmented_search(grid, start, goal, AgsConfig(order=1), RES)) == 1


def test_coarsen_cost_blocks_a_block_with_any_blocked_cell():
    cost = np.ones((4, 5), np.int32)
    cost[0, 0] = 0
    cost[3, 3] = 7
    out = coarsen_cost(cost, 2)
    assert out.shape == (2, 3)
    assert out[0, 0] == 0 and out[1, 1] == 7 and out[0, 1] == 1
    assert (out[:, 2] == 0).all()  # padding column counts as blocked
