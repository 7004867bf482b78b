"""lanes.keep_right: the tracked line runs right of the global path, clear of the map, smooth."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from ommp_ros1.gridmap import GridMap
from ommp_ros1.local_planner import LocalPlanner
from ommp_ros1.local_planner.config import LanesConfig
from ommp_ros1.local_planner.lanes import keep_right
from ommp_ros1.local_planner.reference import ReferencePath
from ommp_ros1.local_planner.static import StaticObstacles

ON = LanesConfig(offset_m=0.4)


def _line(x0, x1, y=0.0, n=201) -> ReferencePath:
    return ReferencePath.from_arrays(np.column_stack([np.linspace(x0, x1, n), np.full(n, y)]))


def _corridor(width_m: float) -> GridMap:
    """A 12 m corridor along x, ``width_m`` wide between walls, centre line y = 1.5 m (0.1 m cells)."""
    blocked = np.ones((30, 120), dtype=bool)
    half = int(round(width_m / 0.2))
    blocked[15 - half:15 + half, 1:-1] = False
    return GridMap(blocked, 0.1)


def _shift(reference: ReferencePath, lane: ReferencePath) -> np.ndarray:
    """Signed shift of each point to the path's right [m] (paths along +x: right is -y)."""
    return reference.xy[:, 1] - lane.xy[:, 1]


def test_off_or_a_point_leaves_the_path_as_it_is():
    path = _line(0.0, 10.0)
    assert keep_right(path, LanesConfig(), None) is path
    point = ReferencePath.from_arrays([[1.0, 2.0]])
    assert keep_right(point, ON, None) is point


def test_in_open_space_the_line_runs_offset_m_to_the_right_and_meets_the_path_at_both_ends():
    path = _line(0.0, 10.0)
    lane = keep_right(path, ON, None)
    shift = _shift(path, lane)
    assert shift[0] == pytest.approx(0.0) and shift[-1] == pytest.approx(0.0)
    middle = (path.s > 1.0) & (path.s < 8.5)
    assert np.allclose(shift[middle], 0.4)
    assert np.all(np.abs(np.diff(shift)) <= ON.slope * np.diff(path.s) + 1e-9)
    assert np.allclose(lane.xy[:, 0], path.xy[:, 0])  # sideways only
    assert lane.s[-1] == pytest.approx(np.sum(np.hypot(*np.diff(lane.xy, axis=0).T)))


def test_robots_met_head_on_track_lines_d0_apart():
    """Both directions of one centre line: the two lines lie 2 x offset_m = 0.8 m apart, more than
    d0 = 0.75 m for 0.35 m robots, so neither has to leave its line to pass."""
    east, west = _line(0.0, 10.0), _line(10.0, 0.0)
    a, b = keep_right(east, ON, None), keep_right(west, ON, None)
    at = np.linspace(2.0, 8.0, 13)
    ya = np.interp(at, a.xy[:, 0], a.xy[:, 1])
    yb = np.interp(at, b.xy[::-1, 0], b.xy[::-1, 1])
    assert np.allclose(yb - ya, 0.8)


@pytest.mark.parametrize("width_m, widest", [(1.8, 0.4), (1.2, 0.1), (0.9, 0.0)])
def test_the_line_keeps_the_gap_to_the_walls(config, width_m, widest):
    """A 1.8 m aisle takes the whole offset; 1.2 m a little; the queuing scenario's ~1 m passage
    none (the paper's single file there is unchanged)."""
    grid = _corridor(width_m)
    cfg = replace(config, model=replace(config.model, robot_radius_m=0.35))
    static = StaticObstacles(grid, cfg)
    path = _line(1.0, 11.0, y=1.5)
    lane = keep_right(path, ON, lambda p: static.keeps_gap(p, ON.wall_gap_m))
    shifted = _shift(path, lane) > 1e-9
    assert np.all(static.keeps_gap(lane.xy[shifted], ON.wall_gap_m))
    assert np.max(_shift(path, lane)) == pytest.approx(widest, abs=0.051)


def test_no_loops_inside_a_tight_right_turn():
    """A right turn of 0.3 m radius (less than the offset): the line stays inside the turn
    without running backwards."""
    arc = np.linspace(np.pi / 2, 0.0, 40)
    turn = np.column_stack([0.3 * np.cos(arc), 0.3 * np.sin(arc)])
    xy = np.vstack([np.column_stack([np.linspace(-3.0, 0.0, 60, endpoint=False), np.full(60, 0.3)]), turn,
                    np.column_stack([np.full(60, 0.3), np.linspace(-0.05, -3.0, 60)])])
    path = ReferencePath.from_arrays(xy)
    lane = keep_right(path, ON, None)
    ahead = np.sum(np.diff(lane.xy, axis=0) * np.diff(path.xy, axis=0), axis=1)
    assert np.all(ahead > 0)
    assert np.max(np.hypot(*(lane.xy - path.xy).T)) == pytest.approx(0.4, abs=1e-6)


def test_the_planner_tracks_the_line_and_makes_it_once_per_path(config):
    cfg = replace(config, lanes=ON)
    planner = LocalPlanner(cfg, None, "r0")
    path = _line(0.0, 20.0)
    plan = planner.step(0.0, np.array([5.0, 0.0, 1.0, 1.0, 0.0]), path)
    first = planner._lane[1]
    planner.step(0.05, plan.states[1], path)
    assert planner._lane[1] is first
    assert plan.states[-1, 1] < -0.2  # steering onto the line 0.4 m to its right
