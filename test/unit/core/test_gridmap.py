"""GridMap geometry: cell transforms, exact inflation, clearance fields."""
from __future__ import annotations

import math

import numpy as np
import pytest

from ommp_ros1.errors import MapError
from ommp_ros1.gridmap import GridMap


def grid_with_block():
    data = np.zeros((20, 30), np.int8)
    data[8:12, 14:16] = 100
    return GridMap(data, 0.1, origin=(1.0, -1.0, 0.0))


def test_world_cell_round_trip():
    grid = grid_with_block()
    rows, cols = np.meshgrid(np.arange(20), np.arange(30), indexing="ij")
    x, y = grid.cell_to_world(rows, cols)
    r2, c2 = grid.world_to_cell(x, y)
    np.testing.assert_array_equal(r2, rows)
    np.testing.assert_array_equal(c2, cols)


def test_rotated_origin():
    grid = GridMap(np.zeros((4, 4), np.int8), 1.0, origin=(0.0, 0.0, math.pi / 2))
    x, y = grid.cell_to_world(0, 1)  # u = 1.5 along the rotated x axis = world +y
    assert (x, y) == pytest.approx((-0.5, 1.5))


def test_inflate_matches_brute_force_point_to_square_distance():
    grid = grid_with_block()
    radius = 0.27
    inflated = grid.inflate(radius)
    for row in range(grid.height):
        for col in range(grid.width):
            x, y = (float(v) for v in grid.cell_to_world(row, col))
            expected = grid.clearance_at(x, y, 1.0) < radius
            assert inflated[row, col] == expected, (row, col)


def test_clearance_field_is_conservative():
    grid = grid_with_block()
    field = grid.clearance
    for row in range(0, grid.height, 3):
        for col in range(0, grid.width, 3):
            x, y = (float(v) for v in grid.cell_to_world(row, col))
            exact = grid.clearance_at(x, y, 5.0)
            assert field[row, col] <= exact + 1e-6
            assert field[row, col] >= exact - 0.5 * math.sqrt(2) * grid.resolution - 1e-6


def test_nearest_obstacle_names_the_cell():
    grid = grid_with_block()
    x, y = (float(v) for v in grid.cell_to_world(10, 10))
    dist, cell = grid.nearest_obstacle(x, y, 1.0)
    assert cell == (10, 14) and dist == pytest.approx(0.35)
    assert grid.nearest_obstacle(x, y, 0.2) == (0.2, None)


def test_bad_construction_is_a_map_error():  # what the nodes catch: a bad map never ends one half-way
    with pytest.raises(MapError, match="resolution must be positive"):
        GridMap(np.zeros((2, 2), np.int8), 0.0)
    with pytest.raises(MapError, match="non-empty 2-D"):
        GridMap(np.zeros((0,), np.int8), 0.1)
