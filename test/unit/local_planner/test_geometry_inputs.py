"""Reference-path projection and the map half-planes."""
from __future__ import annotations

import numpy as np
import pytest

from ommp_ros1.errors import InvalidState
from ommp_ros1.gridmap import GridMap
from ommp_ros1.local_planner.reference import ReferencePath
from ommp_ros1.local_planner.static import StaticObstacles


def test_projection_and_remaining_length():
    ref = ReferencePath.from_arrays([[0, 0], [4, 0], [4, 3]])
    s, foot, tangent = ref.project(np.array([[2.0, 0.5], [4.5, 2.0]]))
    np.testing.assert_allclose(s, [2.0, 6.0])
    np.testing.assert_allclose(foot, [[2, 0], [4, 2]])
    np.testing.assert_allclose(tangent, [[1, 0], [0, 1]])
    assert ref.remaining(np.array([2.0, 0.5])) == pytest.approx(5.0)
    np.testing.assert_allclose(ref.point_at(100.0), [4, 3])


def _nearest_by_brute_force(xy: np.ndarray, s_at: np.ndarray, p: np.ndarray) -> tuple:
    """(s, foot) of the nearest point to ``p`` over every segment: the oracle of ``project``."""
    best = (np.inf, None, None)
    for i in range(len(xy) - 1):
        d = xy[i + 1] - xy[i]
        tau = float(np.clip((p - xy[i]) @ d / max(d @ d, 1e-12), 0.0, 1.0))
        foot = xy[i] + tau * d
        dist = float(np.hypot(*(p - foot)))
        if dist < best[0] - 1e-12:
            best = (dist, s_at[i] + tau * (s_at[i + 1] - s_at[i]), foot)
    return best[1], best[2]


@pytest.mark.parametrize("xy", [
    np.column_stack([np.linspace(0, 20, 400), 3 * np.sin(np.linspace(0, 9, 400))]),  # dense, like a fitted path
    np.array([[0.0, 0.0], [20.0, 0.0], [20.0, 3.0], [10.0, 3.0]]),  # a long segment whose ends are far
    np.column_stack([5 * np.cos(np.linspace(0, np.pi, 200)), 0.4 * np.sin(np.linspace(0, np.pi, 200))]),  # U-turn
    np.array([[0.0, 0.0], [0.0, 0.0], [3.0, 3.0], [3.0, 3.0], [6.0, 0.0]]),  # repeated points
], ids=["dense", "hairpin", "u-turn", "repeated"])
def test_projection_is_the_nearest_point_of_every_segment(xy):
    """``project`` measures only the segments that can be nearest; it must agree with all of them."""
    ref = ReferencePath.from_arrays(xy)
    rng = np.random.default_rng(3)
    points = rng.uniform(xy.min(axis=0) - 2.0, xy.max(axis=0) + 2.0, size=(60, 2))
    points = np.vstack([points, xy[::max(1, len(xy) // 10)]])  # on vertices: ties between two segments
    together = ref.project(points)
    for k, p in enumerate(points):
        s_ref, foot_ref = _nearest_by_brute_force(ref.xy, ref.s, p)
        alone = ref.project(p)
        for part in range(3):  # one point (measured against every segment) as in a batch, to the last bit
            assert np.array_equal(alone[part][0], together[part][k])
        for s, foot in ((together[0][k], together[1][k]), (alone[0][0], alone[1][0])):
            assert np.hypot(*(p - foot)) == pytest.approx(np.hypot(*(p - foot_ref)), abs=1e-9)
            if np.allclose(foot, foot_ref, atol=1e-9):  # equidistant feet (the U-turn's axis) may differ
                assert s == pytest.approx(s_ref, abs=1e-9)


def test_reference_rejects_decreasing_s():
    with pytest.raises(InvalidState, match="path r3: s must be"):
        ReferencePath.from_arrays([[0, 0], [1, 0]], [1.0, 0.0], what="path r3")


def test_half_planes_keep_the_disc_off_every_cell(config):
    data = np.zeros((40, 40), dtype=np.int8)  # 4 m x 4 m at 0.1 m
    data[:, 25:] = 100  # a wall from x = 2.5 m
    grid = GridMap(data, 0.1)
    static = StaticObstacles(grid, config)
    p = np.array([[1.8, 2.0]])
    planes = static.half_planes(p)[0]
    active = planes[np.any(planes[:, :2] != 0, axis=1)]
    assert len(active) >= 2  # the wall and the map border below or above
    # Any point near the matching point (a plan moves 0.2 m per step from its warm
    # start) that satisfies every half-plane keeps its disc off the blocked cells.
    rng = np.random.default_rng(0)
    for q in p[0] + rng.uniform(-0.4, 0.4, size=(2000, 2)):
        if np.all(active[:, :2] @ q >= active[:, 2]):
            assert grid.clearance_at(q[0], q[1], 1.0) >= config.model.robot_radius_m - 1e-9


def test_each_sectors_half_plane_comes_from_its_nearest_cell(config):
    """Vectorised over points and sectors, the planes are still those of each sector's nearest cell."""
    rng = np.random.default_rng(5)
    data = (rng.uniform(size=(60, 60)) < 0.08).astype(np.int8) * 100
    grid = GridMap(data, 0.1)
    static = StaticObstacles(grid, config)
    points = rng.uniform(0.3, 5.7, size=(25, 2))
    planes = static.half_planes(points)
    sectors, reach = config.static.sectors, config.static.search_radius_m
    for p, rows in zip(points, planes):
        near = static.points[np.hypot(*(static.points - p).T) <= reach]
        away = p - near
        dist = np.hypot(*away.T)
        sector = ((np.arctan2(-away[:, 1], -away[:, 0]) + np.pi) / (2 * np.pi) * sectors).astype(int) % sectors
        for k in range(sectors):
            mine = (sector == k) & (dist > 1e-9)
            if not np.any(mine):
                assert tuple(rows[k]) == (0.0, 0.0, -1.0)
                continue
            # the plane's offset from p is that of the nearest cell (ties may pick either cell)
            gap = rows[k, 2] - rows[k, :2] @ p
            assert gap == pytest.approx(static.clear_m - float(np.min(dist[mine])), abs=1e-9)


def _half_planes_point_by_point(static: StaticObstacles, points: np.ndarray) -> np.ndarray:
    """The half-planes as first written, one point and one cell at a time (the regression oracle)."""
    out = np.zeros((len(points), static.sectors, 3))
    out[..., 2] = -1.0
    k = min(48, len(static.points))
    dist, idx = static.tree.query(points, k=k, distance_upper_bound=static.config.static.search_radius_m)
    for row, p, d, i in zip(out, points, dist.reshape(len(points), k), idx.reshape(len(points), k)):
        ok = np.isfinite(d) & (d > 1e-9)
        obs = static.points[i[ok]]
        away = p - obs
        sector = ((np.arctan2(-away[:, 1], -away[:, 0]) + np.pi) / (2 * np.pi) * static.sectors).astype(int) \
            % static.sectors
        for j in np.argsort(d[ok]):
            if row[sector[j], 2] == -1.0 and not np.any(row[sector[j], :2]):
                n = away[j] / np.linalg.norm(away[j])
                row[sector[j]] = (n[0], n[1], float(n @ obs[j]) + static.clear_m)
    return out


def test_half_planes_are_those_of_the_point_by_point_formulation_to_the_last_bit(config):
    """A change in the last digit of one plane changes a fleet's run from there on (warehouse-16
    diverged at 5.2 s): the simulator's figures stay comparable only if this holds exactly."""
    from ommp_ros1.mapfile import load_map
    from pathlib import Path
    grid = load_map(Path(__file__).resolve().parents[3] / "maps" / "warehouse.yaml")
    static = StaticObstacles(grid, config)
    rng = np.random.default_rng(11)
    for _ in range(40):
        points = rng.uniform([0.5, 0.5], [24.5, 14.5], size=(16, 2))
        points[::3] = np.round(points[::3] / grid.resolution) * grid.resolution  # on the grid: ties
        assert np.array_equal(static.half_planes(points), _half_planes_point_by_point(static, points))


def test_half_planes_are_unused_in_open_space(config):
    grid = GridMap(np.zeros((100, 100), dtype=np.int8), 0.1)
    planes = StaticObstacles(grid, config).half_planes(np.array([[5.0, 5.0]]))
    assert np.all(planes[..., :2] == 0.0) and np.all(planes[..., 2] == -1.0)


def test_a_robot_inside_a_walls_clearance_recovers(config):
    """Pushed too near a wall (evading, braking on a curve), the robot drives clear instead of freezing.

    Without the recovery every solve is infeasible there and the robot stands for good
    (seen over ROS after a head-on pass in the warehouse).
    """
    from dataclasses import replace

    from ommp_ros1.local_planner.planner import LocalPlanner
    from ommp_ros1.local_planner.plan import SOLVED
    config = replace(config, horizon=replace(config.horizon, solve_time_limit_s=10.0))  # logic, not speed
    data = np.zeros((40, 80), dtype=np.int8)  # 8 m x 4 m at 0.1 m
    data[30:, :] = 100  # a wall from y = 3 m
    grid = GridMap(data, 0.1)
    planner = LocalPlanner(config, grid, "r0")
    clear = planner.static.clear_m
    y0 = 3.0 - clear + 0.08  # 8 cm inside the clearance, facing along the wall
    path = ReferencePath.from_arrays([[1.0, 2.0], [7.0, 2.0]])
    plan = planner.step(0.0, np.array([1.0, y0, 0.0, 0.0, -0.3]), path)
    assert plan.status == SOLVED, plan.reason
    assert np.all(np.diff(3.0 - plan.states[:, 1]) >= -1e-6)  # never nearer the wall
    assert 3.0 - plan.states[-1, 1] >= clear - 1e-6  # and clear of it by the horizon's end


def test_points_and_tangents_at_arc_lengths_are_clamped_to_the_ends():
    ref = ReferencePath.from_arrays([[0, 0], [4, 0], [4, 3]])
    xy, tangent = ref.at(np.array([-1.0, 2.0, 4.0, 5.5, 100.0]))
    np.testing.assert_allclose(xy, [[0, 0], [2, 0], [4, 0], [4, 1.5], [4, 3]], atol=1e-12)
    np.testing.assert_allclose(tangent, [[1, 0], [1, 0], [0, 1], [0, 1], [0, 1]], atol=1e-12)
