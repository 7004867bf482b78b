"""NURBS fitting: exact ends, collision-free spans, fine sampling, refinement and its limit."""
from __future__ import annotations

import math

import numpy as np
import pytest

from ommp_ros1.errors import FitError
from ommp_ros1.global_planner.config import FitConfig
from ommp_ros1.global_planner.nurbs import GridChecker, fit_path, key_indices, turning_indices

from .conftest import RES, island_map


def _checker(free):
    grid = island_map()
    return GridChecker(free, grid.world_to_cell, grid.resolution)


def _open(h=40, w=40):
    return np.ones((h, w), bool)


def _centres(cells):
    cells = np.asarray(cells, float)
    return np.column_stack([(cells[:, 1] + 0.5) * RES, (cells[:, 0] + 0.5) * RES])


def test_straight_line_is_straight_and_finely_sampled():
    cells = [(10, c) for c in range(5, 35)]
    poly = _centres(cells)
    curve = fit_path(poly, turning_indices(np.array(cells)), _checker(_open()), FitConfig(), RES / 4)
    assert np.allclose(curve.xy[0], poly[0]) and np.allclose(curve.xy[-1], poly[-1])
    assert np.allclose(curve.xy[:, 1], poly[0, 1])
    assert np.abs(curve.curvature).max() < 1e-6
    assert np.allclose(curve.yaw, 0.0)
    assert np.linalg.norm(np.diff(curve.xy, axis=0), axis=1).max() <= 0.05
    assert curve.length_m == pytest.approx(np.linalg.norm(poly[-1] - poly[0]), rel=1e-3)


def test_tight_corner_needs_refinement_and_ends_collision_free():
    free = np.zeros((40, 40), bool)  # an L-shaped corridor, 4 cells wide
    free[3:7, 0:37] = True
    free[3:40, 33:37] = True
    cells = [(5, c) for c in range(2, 35)] + [(r, 34) for r in range(6, 31)]
    checker = _checker(free)
    poly = _centres(cells)
    assert not checker.hits(poly).any()
    curve = fit_path(poly, turning_indices(np.array(cells)), checker, FitConfig(), RES / 4)
    assert curve.rounds > 1
    assert not checker.hits(curve.xy).any()
    assert np.allclose(curve.xy[0], poly[0]) and np.allclose(curve.xy[-1], poly[-1])
    # x grows, then y grows: a left (counter-clockwise) turn, so curvature is never negative
    assert curve.curvature.min() > -1e-6 and curve.curvature.max() > 1.0
    # heading follows the direction of travel
    step = np.diff(curve.xy, axis=0)
    mid_yaw = np.arctan2(np.sin(curve.yaw[:-1]) + np.sin(curve.yaw[1:]),
                         np.cos(curve.yaw[:-1]) + np.cos(curve.yaw[1:]))
    off = np.abs(np.angle(np.exp(1j * (np.arctan2(step[:, 1], step[:, 0]) - mid_yaw))))
    assert off.max() < 0.2  # the mid-step tangent, within the turn of one 5 cm step


def test_fit_gives_up_after_bounded_rounds_naming_robot_and_cell():
    free = _open()
    free[10, 20] = False  # the polyline itself runs through a blocked cell
    cells = [(10, c) for c in range(5, 35)]
    with pytest.raises(FitError, match=r"robot r7.*cell \(10, 20\)") as info:
        fit_path(_centres(cells), [0, 29], _checker(free), FitConfig(max_rounds=3), RES / 4, "r7")
    assert info.value.robot == "r7" and info.value.cell == (10, 20)


def test_checker_catches_a_diagonal_step_through_a_corner():
    free = _open(4, 4)
    free[1, 2] = False
    checker = _checker(free)
    # consecutive samples in cells (1, 1) and (2, 2): passes between (1, 2) and (2, 1)
    xy = _centres([(1, 1)]) + np.array([[0.024, 0.024]])
    xy = np.vstack([xy, xy + 0.002])
    assert checker.hits(xy).tolist() == [False, True]


def test_rational_weights_pull_the_curve_towards_a_heavy_point():
    cells = [(5, 5), (5, 20), (20, 20)]
    poly = _centres(cells)
    cfg = FitConfig(degree=2)
    plain = fit_path(poly, [0, 1, 2], _checker(_open()), cfg, RES / 4)
    heavy = fit_path(poly, [0, 1, 2], _checker(_open()), cfg, RES / 4, weights=np.array([1, 5, 1]))

    def closest(curve):
        return np.linalg.norm(curve.xy - poly[1], axis=1).min()

    assert closest(heavy) < closest(plain)
    assert math.isclose(heavy.xy[-1][0], poly[-1][0]) and math.isclose(heavy.xy[-1][1], poly[-1][1])


def test_key_indices_keep_only_the_vertices_that_matter():
    # a slanted staircase: turns at every other step, but one straight line within a cell
    stairs = np.array([(r // 2, r) for r in range(20)])
    assert len(turning_indices(stairs)) > 10
    assert key_indices(stairs, 1.0) == [0, 19]
    corner = np.array([(0, c) for c in range(10)] + [(r, 9) for r in range(1, 10)])
    assert key_indices(corner, 1.0) == [0, 9, 18]
    assert key_indices(stairs, 0.0) == turning_indices(stairs)


def test_douglas_peucker_fit_points_give_a_smoother_curve():
    free = _open(60, 60)
    cells = np.array([(r // 3, r) for r in range(5, 55)])
    poly = _centres(cells)
    every = fit_path(poly, turning_indices(cells), _checker(free), FitConfig(), RES / 2)
    few = fit_path(poly, key_indices(cells, 1.0), _checker(free), FitConfig(), RES / 2)
    turning = [np.sum(np.abs(c.curvature[:-1]) * np.diff(c.s)) for c in (every, few)]
    assert turning[1] < 0.5 * turning[0]
    assert not _checker(free).hits(few.xy).any()
